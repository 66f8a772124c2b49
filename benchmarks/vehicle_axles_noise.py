"""Issue 24, noisy data: the 4-DOF model on 4-DOF crossings (sensors on the axles) against the
paper's 2-DOF model on 2-DOF crossings of the same bridges, speeds and noise draws, through the
default calibrated chain, on honest data (Newmark, mesh twice as fine). Prints each run and a
table of the mean absolute error, its ratio and the 90 % interval's coverage per SNR.

Run: ``.venv/bin/python benchmarks/vehicle_axles_noise.py [--seeds 4] [--speeds 20] [--fixed position]``
(``--fixed``: calibration names held at the configured values, e.g. ``position``: the entrance
known, no position search).
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
from vehicle_axles import ISSUE_VEHICLE

from vbi_core import HalfCar
from vbi_core.config.scenario import Scenario
from vbi_core.identification.calibration.chain import identify_calibrated
from vbi_core.identification.calibration.options import CalibrationOptions
from vbi_core.identification.record import AxleRecord
from vbi_core.models.bridge import Bridge
from vbi_core.simulation.interaction import simulate_crossing


def run(
    vehicle: object, bridge: Bridge, speed: float, snr: float, seed: int, fixed: tuple[str, ...] = ()
) -> tuple[float, bool, str]:
    truth = dataclasses.replace(bridge, n_elements=2 * bridge.n_elements)
    sc = Scenario(
        bridge=truth, vehicle=vehicle, speed=speed, approach=70.0, run_out=5.0,  # type: ignore[arg-type]
        integrator="newmark", snr=snr, noise_seed=seed,
    )  # fmt: skip
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=50.0, run_out=4.0)
    est = identify_calibrated(rec, vehicle, bridge, calibration=CalibrationOptions(fixed=fixed))  # type: ignore[arg-type]
    lo, hi = est.interval
    xi = bridge.damping_ratio
    return 100 * abs(est.damping_refined / xi - 1), bool(lo <= xi <= hi), est.status


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spans", nargs="+", default=["15m", "25m", "35m"])
    ap.add_argument("--speeds", nargs="+", type=float, default=[20.0])
    ap.add_argument("--snrs", nargs="+", type=float, default=[50.0, 20.0])
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--fixed", nargs="*", default=[], help="calibration names held, e.g. position")
    args = ap.parse_args()
    models = {"4-DOF on 4-DOF": ISSUE_VEHICLE, "2-DOF on 2-DOF": HalfCar.paper()}
    res: dict[tuple[str, float], list[tuple[float, bool, str]]] = {}
    for snr in args.snrs:
        for span in args.spans:
            for v in args.speeds:
                for seed in range(args.seeds):
                    for name, veh in models.items():
                        r = run(veh, Bridge.preset(span), v, snr, 100 + seed, tuple(args.fixed))
                        res.setdefault((name, snr), []).append(r)
                        print(
                            f"SNR {snr:g} {span} {v:g} m/s seed {seed} {name}: {r[0]:.2f} % {r[2]} cover {r[1]}",
                            flush=True,
                        )
    print("\n| SNR | model | runs | mean abs error | ratio to 2-DOF | coverage | wrong ok (> 10 %) |")
    print("|---|---|---|---|---|---|---|")
    for snr in args.snrs:
        base = np.mean([r[0] for r in res[("2-DOF on 2-DOF", snr)]])
        for name in models:
            rows = res[(name, snr)]
            err = np.mean([r[0] for r in rows])
            cover = np.mean([r[1] for r in rows])
            wrong = sum(1 for r in rows if r[2] == "ok" and r[0] > 10)
            print(
                f"| {snr:g} | {name} | {len(rows)} | {err:.2f} % | {err / base:.2f} | {100 * cover:.0f} % | {wrong} |"
            )


if __name__ == "__main__":
    main()

"""Issue 24: 4-DOF crossings (axles with masses on tyres) identified through the default
calibrated chain with the 4-DOF model configured with the true vehicle, and with the equivalent
2-DOF half-car (the model-form check), on honest data (Newmark's rule simulates, the FE mesh is
twice as fine; the identifier knows neither).

Run: ``.venv/bin/python benchmarks/vehicle_axles.py [--speeds 10 20 30] [--snr 0]``. Prints one
row per crossing and a summary table (share within 3 %, wrong ``ok`` > 10 % off).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from vbi_core import HalfCarAxles
from vbi_core.config.scenario import Scenario
from vbi_core.identification.calibration.chain import identify_calibrated
from vbi_core.identification.record import AxleRecord
from vbi_core.models.bridge import Bridge
from vbi_core.simulation.interaction import simulate_crossing
from vbi_core.studies.vehicle_form import ISSUE_TRUCK

#: The issue's test vehicle (one definition, the vehicle-form study's).
ISSUE_VEHICLE = ISSUE_TRUCK


def scaled_vehicle(axle_scale: float, tyre_scale: float) -> HalfCarAxles:
    """The issue's vehicle with lighter axles and stiffer tyres, each axle's series stiffness kept
    (``1/K = 1/K_eq − 1/Kt``) and the body carrying the rest of the 18 t."""
    v = ISSUE_VEHICLE
    kt = (v.kt1 * tyre_scale, v.kt2 * tyre_scale)
    series = (2e6, 5e6)
    m = (v.axle_mass1 * axle_scale, v.axle_mass2 * axle_scale)
    return dataclasses.replace(
        v,
        axle_mass1=m[0],
        axle_mass2=m[1],
        body_mass=18000.0 - m[0] - m[1],
        kt1=kt[0],
        kt2=kt[1],
        k1=1.0 / (1.0 / series[0] - 1.0 / kt[0]),
        k2=1.0 / (1.0 / series[1] - 1.0 / kt[1]),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spans", nargs="+", default=["15m", "25m", "35m"])
    ap.add_argument("--speeds", nargs="+", type=float, default=[10.0, 15.0, 20.0, 25.0, 30.0])
    ap.add_argument("--sensors", nargs="+", default=["axle", "body"])
    ap.add_argument("--snr", type=float, default=0.0)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument(
        "--axle-scale", type=float, default=1.0, help="multiplies both axle masses (model-form study)"
    )
    ap.add_argument(
        "--tyre-scale",
        type=float,
        default=1.0,
        help="multiplies both tyre stiffnesses; the suspension keeps each axle's series stiffness",
    )
    ap.add_argument("--footprint", type=float, default=0.0, help="simulated tyre contact length [m]")
    args = ap.parse_args()
    base = scaled_vehicle(args.axle_scale, args.tyre_scale)
    print(
        f"axles {base.axle_mass1:.0f} / {base.axle_mass2:.0f} kg, tyres {base.kt1:.3g} / {base.kt2:.3g} N/m, "
        f"simulated tyre footprint {args.footprint:g} m (identified as a point contact)"
    )
    rows: list[tuple[str, float, str, float, str]] = []
    print("| span | speed | sensors | 4-DOF model | status | 2-DOF model | status | s |")
    print("|---|---|---|---|---|---|---|---|")
    for span in args.spans:
        bridge = Bridge.preset(span)
        for v in args.speeds:
            for sensors in args.sensors:
                car = dataclasses.replace(base, sensors=sensors)
                truth = dataclasses.replace(bridge, n_elements=2 * bridge.n_elements)
                sc = Scenario(
                    bridge=truth,
                    vehicle=car,
                    speed=v,
                    approach=70.0,
                    run_out=5.0,
                    integrator="newmark",
                    tyre_footprint=args.footprint,
                    snr=args.snr,
                    noise_seed=args.seed,
                )
                rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=50.0, run_out=4.0)
                t = time.perf_counter()
                e4 = identify_calibrated(rec, car, bridge)
                dt4 = time.perf_counter() - t
                e2 = identify_calibrated(rec, car.equivalent_half_car(), bridge)
                err4 = 100 * (e4.damping_refined / bridge.damping_ratio - 1)
                err2 = 100 * (e2.damping_refined / bridge.damping_ratio - 1)
                rows.append((sensors, err4, e4.status, err2, e2.status))
                print(
                    f"| {span} | {v:g} | {sensors} | {err4:+.2f} % | {e4.status} | {err2:+.1f} % | "
                    f"{e2.status} | {dt4:.2f} |",
                    flush=True,
                )
    print()
    print("| sensors | model | within 3 % | wrong ok (> 10 % off) | mean abs error |")
    print("|---|---|---|---|---|")
    for sensors in args.sensors:
        sel = [r for r in rows if r[0] == sensors]
        for name, ei, si in (("half_car_axles", 1, 2), ("half_car (2-DOF)", 3, 4)):
            errs = np.array([float(r[ei]) for r in sel])
            stats = [str(r[si]) for r in sel]
            wrong = int(np.sum((np.array(stats) == "ok") & (np.abs(errs) > 10)))
            print(
                f"| {sensors} | {name} | {np.sum(np.abs(errs) <= 3)}/{len(sel)} | {wrong} | "
                f"{np.mean(np.abs(errs)):.2f} % |"
            )


if __name__ == "__main__":
    main()

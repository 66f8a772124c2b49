"""Benchmark: the bridge-position search over an SNR × span × damping sweep.

    .venv/bin/python benchmarks/position_search.py [--drives 2] [--seed 22]

Issue 22, item 2: the search of the offset δ of the wheels against the bridge must find δ ≈ 0
when the entrance is where configured, whatever the true ξ (the scan held ξ at 3 % and picked
a wrong δ far from it). Three bridges of their own (17, 26, 33 m; no preset), true ξ 0.5, 1.3,
5 and 8 %, SNR ∞ / 50 / 20, ``--drives`` drives per cell at speeds drawn from U(10, 30) m/s
(seeded), ISO class A road, the record the pipeline keeps (45 m before the entrance, 3.5 m after
the rear axle leaves), ``identify_calibrated`` with the pipeline's options (100 Hz low-pass, the
default whittle objective). Goals: no |δ| > 0.5 m at SNR ≥ 20; noise-free ξ within 0.1 %.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from threadpoolctl import threadpool_limits

from vbi_core import AxleRecord, Bridge, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import IdentificationOptions, identify_calibrated

#: span [m] → (E [N/m²], J [m⁴], μ [kg/m]): first frequencies 4.3, 3.6 and 3.2 Hz.
BRIDGES = {17.0: (3.5e10, 0.75, 26000.0), 26.0: (3.5e10, 1.9, 24000.0), 33.0: (3.5e10, 3.0, 20000.0)}
DAMPING = (0.005, 0.013, 0.05, 0.08)
SNRS = (0.0, 50.0, 20.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--drives", type=int, default=2, help="drives per (SNR, bridge, ξ) cell")
    ap.add_argument("--seed", type=int, default=22)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    opts = IdentificationOptions(lowpass=100.0)
    print("| SNR | span [m] | ξ [%] | v [m/s] | δ [m] | ξ̂ [%] | error [%] | status | misfit | time [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    summary: dict[tuple[float, float], list[tuple[float, float]]] = {}
    t_all = time.perf_counter()
    with threadpool_limits(limits=1, user_api="blas"):
        for snr in SNRS:
            for span, (e, j, mu) in BRIDGES.items():
                for xi in DAMPING:
                    for _ in range(args.drives):
                        v = float(rng.uniform(10.0, 30.0))
                        seed = int(rng.integers(1, 10_000))
                        sc = Scenario(
                            bridge=Bridge(
                                span=span,
                                youngs_modulus=e,
                                second_moment=j,
                                mass_per_length=mu,
                                damping_ratio=xi,
                            ),
                            road=RoadSpec(road_class="A", seed=seed),
                            speed=v,
                            approach=50.0,
                            run_out=4.0,
                            snr=snr,
                            noise_seed=seed,
                        )
                        rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
                        t0 = time.perf_counter()
                        est = identify_calibrated(rec, sc.vehicle, sc.bridge, options=opts)
                        dt = time.perf_counter() - t0
                        delta = est.calibration.position_offset
                        err = 100.0 * (est.damping_refined / xi - 1.0)
                        summary.setdefault((snr, span), []).append((delta, err))
                        print(
                            f"| {snr:g} | {span:g} | {100 * xi:g} | {v:.1f} | {delta:+.3f} | "
                            f"{100 * est.damping_refined:.3f} | {err:+.2f} | {est.status} | "
                            f"{est.calibration.misfit_ratio:.3g} | {dt:.2f} |",
                            flush=True,
                        )
    print(
        "\n| SNR | span [m] | drives | max abs δ [m] | abs δ > 0.5 m | max abs ξ error [%] | median abs ξ error [%] |"
    )
    print("|---|---|---|---|---|---|---|")
    for (snr, span), rows in summary.items():
        d = np.abs([r[0] for r in rows])
        er = np.abs([r[1] for r in rows])
        print(
            f"| {snr:g} | {span:g} | {len(rows)} | {d.max():.3f} | {int(np.sum(d > 0.5))} | "
            f"{er.max():.2f} | {float(np.median(er)):.2f} |"
        )
    print(f"\n({time.perf_counter() - t_all:.0f} s)")


if __name__ == "__main__":
    main()

"""Benchmark: time to identify the damping of one crossing.

    .venv/bin/python benchmarks/bench_identify.py [--repeat N] [--snr 20]

Columns: the default objective (``whittle``: estimate with its 90 % interval, noise level and a
16-draw bootstrap), the paper's ``r_error`` (56-point grid + refinement), and ``r_error`` with
every beam mode integrated dynamically (``n_modes=0``). Goals: issue 3, ``r_error`` ≤ 0.1 s
for 15 m at 20 m/s; issue 12, the estimate with its uncertainty ≤ 0.5 s (the paper: 1.5 min).
One BLAS thread, as the study workers and the live identifier run.

Then (issue 11) the calibrated chain, ``identify_calibrated`` (approach-road calibration on 40 m,
bridge-position search, drift-projected ξ search, misfit check) on the record the pipeline keeps
(45 m before the entrance, 3.5 m after the rear axle leaves); goal ≤ 0.3 s for 15 m at 20 m/s.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from vbi_core import (
    AxleRecord,
    Bridge,
    DampingEstimate,
    IdentificationOptions,
    Scenario,
    identify_damping,
    simulate_crossing,
)
from vbi_core.identification import identify_calibrated


def _median_time(
    rec: AxleRecord, sc: Scenario, x0: NDArray[np.float64], opts: IdentificationOptions, repeat: int
) -> float:
    identify_damping(rec, sc.vehicle, sc.bridge, initial_state=x0, options=opts)  # warm caches
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        identify_damping(rec, sc.vehicle, sc.bridge, initial_state=x0, options=opts)
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--snr", type=float, default=20.0, help="measurement SNR (0 = noise-free)")
    args = ap.parse_args()
    print(
        f"median of {args.repeat}; record = 0.25 s before the bridge to the rear axle leaving it; SNR {args.snr:g}"
    )
    print(
        "| span | speed | samples | whittle + interval [s] | r_error [s] | r_error, all modes [s] | estimate |"
    )
    print("|---|---|---|---|---|---|---|")
    lp = 100.0 if args.snr > 0 else 0.0
    with threadpool_limits(limits=1, user_api="blas"):
        for span in ("15m", "25m", "35m"):
            for speed in (10.0, 20.0, 30.0):
                sc = Scenario(bridge=Bridge.preset(span, damping_ratio=0.03), speed=speed, snr=args.snr)
                rec, x0 = AxleRecord.from_crossing(simulate_crossing(sc))
                t_w = _median_time(rec, sc, x0, IdentificationOptions(lowpass=lp), args.repeat)
                paper = IdentificationOptions(lowpass=lp, objective="r_error")
                t_r = _median_time(rec, sc, x0, paper, args.repeat)
                t_all = _median_time(
                    rec, sc, x0, IdentificationOptions(lowpass=lp, objective="r_error", n_modes=0), 1
                )
                est = identify_damping(
                    rec, sc.vehicle, sc.bridge, initial_state=x0, options=IdentificationOptions(lowpass=lp)
                )
                lo, hi = est.interval
                print(
                    f"| {span} | {speed:g} | {rec.n_samples} | {t_w:.3f} | {t_r:.3f} | {t_all:.3f} | "
                    f"{100 * est.damping_refined:.3f} % [{100 * lo:.2f}, {100 * hi:.2f}] |"
                )
    print("\nGoals: 15 m, 20 m/s: r_error <= 0.1 s, whittle with its interval <= 0.5 s (paper: 90 s).")
    print("\nCalibrated chain (issue 11), median of", args.repeat)
    print("| span | speed | samples | identify_damping [s] | identify_calibrated [s] | ratio | estimate |")
    print("|---|---|---|---|---|---|---|")
    for span in ("15m", "25m", "35m"):
        for speed in (10.0, 20.0, 30.0):
            sc = Scenario(
                bridge=Bridge.preset(span, damping_ratio=0.03), speed=speed, approach=50.0, run_out=4.0
            )
            cr = simulate_crossing(sc)
            short, _ = AxleRecord.from_crossing(cr)
            long, _ = AxleRecord.from_crossing(cr, approach=45.0, run_out=3.5)
            med = {}
            calibrated: DampingEstimate | None = None
            for name, fn, rec in (
                ("plain", identify_damping, short),
                ("calibrated", identify_calibrated, long),
            ):
                fn(rec, sc.vehicle, sc.bridge)
                ts = []
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    e = fn(rec, sc.vehicle, sc.bridge)
                    ts.append(time.perf_counter() - t0)
                med[name] = statistics.median(ts)
                calibrated = e
            assert calibrated is not None
            est = calibrated
            print(
                f"| {span} | {speed:g} | {long.n_samples} | {med['plain']:.3f} | {med['calibrated']:.3f} | "
                f"{med['calibrated'] / med['plain']:.1f}x | {100 * est.damping_refined:.3f} % |"
            )
    print("\nGoal (issue 11): calibration + identification, 15 m at 20 m/s, <= 0.3 s.")


if __name__ == "__main__":
    main()

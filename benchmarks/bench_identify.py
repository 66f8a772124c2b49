"""Benchmark: time to identify the damping of one crossing (56-point grid + refinement).

    .venv/bin/python benchmarks/bench_identify.py [--repeat N]

Goal (issue 3): ≤ 0.1 s per crossing on this machine (the paper: 1.5 min). The baseline in the
same run is the identification with every beam mode integrated dynamically (``n_modes=0``).

Then (issue 11) the calibrated chain, ``identify_calibrated`` (approach-road calibration on 40 m,
bridge-position search, drift-projected ξ search, misfit check) on the record the pipeline keeps
(45 m before the entrance, 3.5 m after the rear axle leaves); goal ≤ 0.3 s for 15 m at 20 m/s.
"""

from __future__ import annotations

import argparse
import statistics
import time

from vbi_core import AxleRecord, Bridge, IdentificationOptions, Scenario, identify_damping, simulate_crossing
from vbi_core.identification import identify_calibrated


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"median of {args.repeat}; record = 0.25 s before the bridge to the rear axle leaving it")
    print("| span | speed | samples | default [s] | all modes dynamic [s] | ratio | estimate |")
    print("|---|---|---|---|---|---|---|")
    for span in ("15m", "25m", "35m"):
        for speed in (10.0, 20.0, 30.0):
            sc = Scenario(bridge=Bridge.preset(span, damping_ratio=0.03), speed=speed)
            rec, x0 = AxleRecord.from_crossing(simulate_crossing(sc))
            times: dict[int, float] = {}
            est = None
            for n_modes in (6, 0):
                opts = IdentificationOptions(n_modes=n_modes)
                identify_damping(rec, sc.vehicle, sc.bridge, initial_state=x0, options=opts)
                ts = []
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    e = identify_damping(rec, sc.vehicle, sc.bridge, initial_state=x0, options=opts)
                    ts.append(time.perf_counter() - t0)
                times[n_modes] = statistics.median(ts)
                est = est or e
            assert est is not None
            print(
                f"| {span} | {speed:g} | {rec.n_samples} | {times[6]:.3f} | {times[0]:.3f} | "
                f"{times[0] / times[6]:.1f}x | {100 * est.damping_refined:.3f} % |"
            )
    print("\nGoal: 15 m, 20 m/s in <= 0.1 s (paper: 90 s).")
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
            est = None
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
                est = e
            assert est is not None
            print(
                f"| {span} | {speed:g} | {long.n_samples} | {med['plain']:.3f} | {med['calibrated']:.3f} | "
                f"{med['calibrated'] / med['plain']:.1f}x | {100 * est.damping_refined:.3f} % |"
            )
    print("\nGoal (issue 11): calibration + identification, 15 m at 20 m/s, <= 0.3 s.")


if __name__ == "__main__":
    main()

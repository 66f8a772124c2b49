"""Benchmark: time to identify the damping of one crossing.

    .venv/bin/python benchmarks/bench_identify.py [--repeat N] [--snr 20]

Columns: the default objective (``whittle``: estimate with its 90 % interval, noise level and a
16-draw bootstrap), the paper's ``r_error`` (56-point grid + refinement), and ``r_error`` with
every beam mode integrated dynamically (``n_modes=0``). Goals: issue 3, ``r_error`` ≤ 0.1 s
for 15 m at 20 m/s; issue 12, the estimate with its uncertainty ≤ 0.5 s (the paper: 1.5 min).
One BLAS thread, as the study workers and the live identifier run.

Then (issue 11) the calibrated chain, ``identify_calibrated`` (approach-road calibration on 40 m,
bridge-position search, drift-projected ξ search, misfit check) on the record the pipeline keeps
(45 m before the entrance, 3.5 m after the rear axle leaves); goal ≤ 0.3 s for 15 m at 20 m/s;
issue 25 (item 6): ≤ 0.5 s of CPU for every crossing of 15-35 m at 10-30 m/s. Its columns are
process CPU times, the minimum of ``--repeat`` (other processes on the machine inflate wall
times); ``--calibrated-only`` skips the first table.

Then (issue 24) the same chain with the 4-DOF ``half_car_axles`` (the truck of
``benchmarks/vehicle_axles.py``, configured as it drives, its sensors on the axles, then on the
body) on honest data (Newmark's rule, twice the FE elements); goal ≤ 0.5 s for 15 m at 20 m/s.
``--axles-only`` runs that table alone, ``--speeds`` and ``--spans`` narrow it.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import statistics
import time
from collections.abc import Callable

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
from vbi_core.studies.vehicle_form import ISSUE_TRUCK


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
    ap.add_argument("--calibrated-only", action="store_true", help="only the calibrated chains' tables")
    ap.add_argument("--axles-only", action="store_true", help="only the 4-DOF half_car_axles table")
    ap.add_argument("--spans", nargs="+", default=["15m", "25m", "35m"], help="calibrated tables' spans")
    ap.add_argument("--speeds", nargs="+", type=float, default=[10.0, 15.0, 20.0, 25.0, 30.0], help="[m/s]")
    args = ap.parse_args()
    if not (args.calibrated_only or args.axles_only):
        _plain(args)
    if not args.axles_only:
        _calibrated(args.repeat, args.spans, args.speeds)
    _axles(args.repeat, args.spans, args.speeds)


def _plain(args: argparse.Namespace) -> None:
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


def cpu_min(fn: Callable[[], object], repeat: int) -> float:
    """The minimum process CPU time [s] of ``repeat`` calls (after one to warm the caches)."""
    fn()
    ts = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        ts.append(time.process_time() - t0)
    return min(ts)


def _calibrated(repeat: int, spans: list[str], speeds: list[float]) -> None:
    print(f"\nCalibrated chain (issues 11, 25), noise-free, CPU time [s], min of {repeat}")
    print("| span | speed | samples | identify_damping [s] | identify_calibrated [s] | ratio | estimate |")
    print("|---|---|---|---|---|---|---|")
    for span in spans:
        for speed in speeds:
            sc = Scenario(
                bridge=Bridge.preset(span, damping_ratio=0.03), speed=speed, approach=50.0, run_out=4.0
            )
            cr = simulate_crossing(sc)
            short, _ = AxleRecord.from_crossing(cr)
            long, _ = AxleRecord.from_crossing(cr, approach=45.0, run_out=3.5)
            t_plain = cpu_min(functools.partial(identify_damping, short, sc.vehicle, sc.bridge), repeat)
            t_cal = cpu_min(functools.partial(identify_calibrated, long, sc.vehicle, sc.bridge), repeat)
            est: DampingEstimate = identify_calibrated(long, sc.vehicle, sc.bridge)
            print(
                f"| {span} | {speed:g} | {long.n_samples} | {t_plain:.3f} | {t_cal:.3f} | "
                f"{t_cal / t_plain:.1f}x | {100 * est.damping_refined:.3f} % |"
            )
    print("\nGoals: calibration + identification, 15 m at 20 m/s, <= 0.3 s (issue 11); every crossing")
    print("<= 0.5 s of CPU (issue 25).")


def _axles(repeat: int, spans: list[str], speeds: list[float]) -> None:
    """The calibrated chain with the 4-DOF ``half_car_axles`` on honest 4-DOF data (issue 24)."""
    print(f"\nCalibrated chain, 4-DOF half_car_axles (issue 24), noise-free, CPU time [s], min of {repeat}")
    print("| span | speed | sensors | samples | identify_calibrated [s] | estimate | status |")
    print("|---|---|---|---|---|---|---|")
    with threadpool_limits(limits=1, user_api="blas"):
        for span in spans:
            bridge = Bridge.preset(span)
            truth = dataclasses.replace(bridge, n_elements=2 * bridge.n_elements)
            for speed in speeds:
                for sensors in ("axle", "body"):
                    car = dataclasses.replace(ISSUE_TRUCK, sensors=sensors)
                    sc = Scenario(
                        bridge=truth,
                        vehicle=car,
                        speed=speed,
                        approach=70.0,
                        run_out=5.0,
                        integrator="newmark",
                    )
                    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=50.0, run_out=4.0)
                    t_cal = cpu_min(functools.partial(identify_calibrated, rec, car, bridge), repeat)
                    est = identify_calibrated(rec, car, bridge)
                    print(
                        f"| {span} | {speed:g} | {sensors} | {rec.n_samples} | {t_cal:.3f} | "
                        f"{100 * est.damping_refined:.3f} % | {est.status} |"
                    )
    print("\nGoal: 15 m at 20 m/s <= 0.5 s of CPU (issue 24).")


if __name__ == "__main__":
    main()

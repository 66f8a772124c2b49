"""Validation of the default, calibrated chain under noise: coverage of its 90 % interval and ``ok``.

    .venv/bin/python benchmarks/validate_calibrated.py [--snr 20] [--spans 15m 25m 35m] [--workers 1] [--no-calibrate]

Honest data: each span × speed (10, 15, 20, 25, 30 m/s; class A, road seed 1, 50 m approach) is
simulated once with 2× the elements and Δt/2 and decimated; noise σ = std(true on-bridge
acceleration)/SNR per axle, seeds 1001-1006. ``identify_calibrated`` (100 Hz low-pass) on the
record the pipeline keeps (45 m before the entrance, 3.5 m after). Prints per span: mean absolute
error, coverage of the 90 % interval, ``ok`` count, ``ok`` more than 10 % off, and the scatter of
the calibrated C1, C2 (docs/calibration.md, "Uncertainty of the calibrated estimate").
``--no-calibrate``: the same chain with the configured vehicle (issue 11: on the true vehicle,
calibration should not make the estimates worse by more than 10 %).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from vbi_core import AxleRecord, Bridge, IdentificationOptions, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import CalibrationOptions, identify_calibrated
from vbi_core.models.vehicle import HalfCar

XI = 0.03
SPEEDS = (10.0, 15.0, 20.0, 25.0, 30.0)
SEEDS = range(1001, 1007)


def _runs(job: tuple[str, float, float, bool]) -> list[dict[str, Any]]:
    span, speed, snr, calibrate = job
    sc = Scenario(
        bridge=Bridge.preset(span, damping_ratio=XI),
        road=RoadSpec(road_class="A", seed=1),
        speed=speed,
        approach=50.0,
        run_out=4.0,
    )
    fine = sc.replace(
        bridge=dataclasses.replace(sc.bridge, n_elements=2 * sc.bridge.n_elements),
        sampling_rate=2 * sc.sampling_rate,
    )
    cr = simulate_crossing(fine)
    rec, _ = AxleRecord.from_crossing(cr, approach=45.0, run_out=3.5, decimate=2)
    sigma = np.std(cr.acceleration[cr.window][::2], axis=0) / snr
    out = []
    for seed in SEEDS:
        noise = np.random.default_rng(seed).standard_normal(rec.acceleration.shape) * sigma
        noisy = dataclasses.replace(rec, acceleration=rec.acceleration + noise)
        e = identify_calibrated(
            noisy,
            HalfCar(),
            sc.bridge,
            options=IdentificationOptions(lowpass=100.0),
            calibration=CalibrationOptions(calibrate=calibrate),
        )
        c = e.calibration
        out.append(
            {
                "xi": e.damping_refined,
                "interval": e.interval,
                "status": e.status,
                "c": (c.c1_factor, c.c2_factor),
            }
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--snr", type=float, default=20.0)
    ap.add_argument("--spans", nargs="+", default=["15m", "25m", "35m"])
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--no-calibrate", action="store_true", help="the configured vehicle, not calibrated")
    args = ap.parse_args()
    t0 = time.perf_counter()
    jobs = [(s, v, args.snr, not args.no_calibrate) for s in args.spans for v in SPEEDS]
    with ProcessPoolExecutor(args.workers) as ex:
        results = list(ex.map(_runs, jobs))
    what = "configured vehicle (--no-calibrate)" if args.no_calibrate else "calibrated"
    print(f"SNR {args.snr:g}, {len(SEEDS)} noise seeds × {len(SPEEDS)} speeds per span, {what}")
    print("| span | runs | MAE % | coverage % | ok | ok and > 10 % off | C1 sd % | C2 sd % |")
    print("|---|---|---|---|---|---|---|---|")
    for span in args.spans:
        rs = [r for (s, *_), runs in zip(jobs, results, strict=True) if s == span for r in runs]
        err = np.array([abs(r["xi"] / XI - 1.0) for r in rs])
        cov = np.mean([r["interval"][0] <= XI <= r["interval"][1] for r in rs])
        ok = [e for r, e in zip(rs, err, strict=True) if r["status"] == "ok"]
        c = np.array([r["c"] for r in rs])
        print(
            f"| {span} | {len(rs)} | {100 * err.mean():.2f} | {100 * cov:.0f} | {len(ok)} | "
            f"{sum(e > 0.1 for e in ok)} | {100 * c[:, 0].std():.2f} | {100 * c[:, 1].std():.2f} |"
        )
    print(f"\n{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()

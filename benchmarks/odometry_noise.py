"""The odometry-noise table of docs/field-guide.md (issue 14): estimate error and status against odometry
noise and rate, with the odometry smoothed (the default) and interpolated as it comes (before).

    .venv/bin/python benchmarks/odometry_noise.py [--seeds 5]

25 m bridge, 25 m/s, ξ = 3 %, noise-free accelerations (``tests/test_sensitivities.py``); the
odometry is the true position at 10 or 100 Hz plus N(0, σ), made monotone and interpolated
linearly onto the Imu stamps. About 1 s per identification.
"""

from __future__ import annotations

import argparse
from collections import Counter

from vbi_core import AxleRecord, Bridge, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import CalibrationOptions, DampingEstimate, identify_calibrated
from vbi_core.identification.calibration.odometry import noisy_odometry
from vbi_core.models.vehicle import HalfCar

SC = Scenario(
    bridge=Bridge.preset("25m", damping_ratio=0.03),
    road=RoadSpec(seed=1),
    speed=25.0,
    approach=50.0,
    run_out=4.0,
)


def cells(results: list[DampingEstimate], seeds: int) -> tuple[str, str]:
    err = [100.0 * (e.damping_refined / 0.03 - 1.0) for e in results]
    oks = [abs(a) for a, e in zip(err, results, strict=True) if e.status == "ok"]
    others = Counter(e.status for e in results if e.status != "ok")
    summary = f"{max(map(abs, err)):.2f} %, {len(oks)}/{seeds} ok" + (f" (≤ {max(oks):.2f} %)" if oks else "")
    if others:
        summary += "; " + ", ".join(f"{v} {k}" for k, v in others.items())
    return f"{err[0]:+.2f} % {results[0].status}", summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args()
    rec = AxleRecord.from_crossing(simulate_crossing(SC), approach=45.0, run_out=3.5)[0]
    print("| odometry | σ | before, seed 1 | before, seeds | after, seed 1 | after, seeds |")
    print("|---|---|---|---|---|---|")
    for rate in (100.0, 10.0):
        for sigma in (0.0, 0.005, 0.01, 0.02, 0.05):
            row: list[str] = []
            for knots in (0.0, CalibrationOptions().odometry_knot_spacing):
                copts = CalibrationOptions(odometry_knot_spacing=knots)
                results = [
                    identify_calibrated(
                        noisy_odometry(rec, sigma=sigma, rate=rate, seed=s) if sigma else rec,
                        HalfCar(),
                        SC.bridge,
                        calibration=copts,
                    )
                    for s in range(1, args.seeds + 1)
                ]
                row += cells(results, args.seeds)
            print(f"| {rate:g} Hz | {100 * sigma:g} cm | " + " | ".join(row) + " |", flush=True)


if __name__ == "__main__":
    main()

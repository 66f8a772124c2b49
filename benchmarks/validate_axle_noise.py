"""Issue 24, noisy 4-DOF data through the pipeline's defaults: statuses, the misfit test, the 90 %
interval's coverage and the CPU per crossing, the true vehicle configured.

    .venv/bin/python benchmarks/validate_axle_noise.py [--seeds 3] [--sensors axle body]
        [--snrs 50 20] [--workers 2] [--out runs.jsonl] [--load runs.jsonl]

The issue's truck (``vehicle_form.ISSUE_TRUCK``) over the 15/25/35 m bridges (ξ 3 %) at 12/20/28
m/s, honest data (Newmark, mesh × 2), noise seeds 300 on, identified by ``identify_calibrated``
with the pipeline's options (100 Hz low-pass, calibration on). One line per run to ``--out``;
a table per sensor placement and SNR (``--load`` prints it for earlier runs).
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any


def run(case: tuple[str, float, str, float, int]) -> dict[str, Any]:
    from threadpoolctl import threadpool_limits

    from vbi_core import AxleRecord, Bridge, Scenario, simulate_crossing
    from vbi_core.identification import identify_calibrated
    from vbi_core.pipeline.config import PipelineConfig
    from vbi_core.studies.vehicle_form import ISSUE_TRUCK

    span, speed, sensors, snr, seed = case
    cfg = PipelineConfig()
    bridge = Bridge.preset(span, damping_ratio=0.03)
    truth = dataclasses.replace(bridge, n_elements=2 * bridge.n_elements)
    car = dataclasses.replace(ISSUE_TRUCK, sensors=sensors)
    sc = Scenario(
        bridge=truth, vehicle=car, speed=speed, approach=70.0, run_out=5.0, integrator="newmark",
        snr=snr, noise_seed=seed,
    )  # fmt: skip
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=50.0, run_out=4.0)
    with threadpool_limits(limits=1, user_api="blas"):
        t = time.process_time()
        e = identify_calibrated(
            rec, car, bridge, options=cfg.identification_options(), calibration=cfg.calibration_options()
        )
        cpu = time.process_time() - t
    lo, hi = e.interval
    return {
        "span": span, "speed": speed, "sensors": sensors, "snr": snr, "seed": seed, "xi": 0.03,
        "est": e.damping_refined, "lo": lo, "hi": hi, "status": e.status,
        "ratio": e.calibration.misfit_ratio, "ej": e.calibration.bridge_stiffness_factor,
        "cpu": cpu,
    }  # fmt: skip


def table(rows: list[dict[str, Any]]) -> None:
    groups: dict[tuple[str, float], list[dict[str, Any]]] = collections.defaultdict(list)
    for r in rows:
        groups[(r["sensors"], r["snr"])].append(r)
    print(
        "| sensors | SNR | runs | 90 % interval covers | mean abs. error | statuses | EJ kept | "
        "`ok` > 10 % off | CPU median [s] |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for (sensors, snr), v in sorted(groups.items()):
        cover = sum(r["lo"] <= r["xi"] <= r["hi"] for r in v)
        err = statistics.mean(abs(r["est"] / r["xi"] - 1.0) * 100 for r in v)
        statuses = dict(collections.Counter(r["status"] for r in v))
        wrong = sum(r["status"] == "ok" and abs(r["est"] / r["xi"] - 1.0) > 0.1 for r in v)
        print(
            f"| {sensors} | {snr:g} | {len(v)} | {cover}/{len(v)} | {err:.1f} % | {statuses} | "
            f"{sum(r['ej'] != 1.0 for r in v)} | {wrong} | "
            f"{statistics.median(r['cpu'] for r in v):.2f} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--sensors", nargs="+", default=["axle", "body"])
    ap.add_argument("--snrs", nargs="+", type=float, default=[50.0, 20.0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="validate_axle_noise.jsonl")
    ap.add_argument("--load", help="print the table of earlier runs")
    args = ap.parse_args()
    if args.load:
        with open(args.load) as fh:
            table([json.loads(line) for line in fh])
        return
    cases = [
        (span, speed, sensors, snr, 300 + k)
        for k in range(args.seeds)
        for snr in args.snrs
        for span in ("15m", "25m", "35m")
        for speed in (12.0, 20.0, 28.0)
        for sensors in args.sensors
    ]
    rows = []
    with ProcessPoolExecutor(args.workers) as ex, open(args.out, "w") as fh:
        for r in ex.map(run, cases):
            rows.append(r)
            fh.write(json.dumps(r) + "\n")
            fh.flush()
    table(rows)


if __name__ == "__main__":
    main()

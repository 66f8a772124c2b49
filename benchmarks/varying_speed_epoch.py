"""Benchmark: braking and accelerating crossings through bags with absolute epoch stamps.

    .venv/bin/python benchmarks/varying_speed_epoch.py [--compare-zero] [--damping 0.028]

Issue 22, item 1: bags from real vehicles carry epoch stamps (~1.8e9 s). Each drive (noise-free,
ISO class A road) is written to an MCAP bag with stamps from 1.8e9 s (odometry at 200 Hz) and
identified by ``identify_bag`` with the default chain (approach-road calibration, bridge-position
search, misfit check) on three bridges: the 15 m and 35 m presets and a 20 m bridge of its own
(EJ 3.3e10 N m², 31 t/m). Accelerations ±0.5, ±1, ±2 m/s² at 12, 20, 28 m/s (the speed at the
entrance). The approach road is 100 m, or less when the speed at its start would fall below
0.55 of the bridge speed (accelerating slowly: then the record has less than the calibration's
30 m and the configured vehicle is used, status ``nominal``); drives on which the vehicle would
fall below half its bridge speed after the bridge are skipped. Goal: within 1 % and ``ok``.
``--compare-zero`` also identifies the drive stamped from 0 and prints the difference;
``--lowpass 0`` identifies without the pipeline's 100 Hz low-pass (noise-free data need none).
Until session 32 that low-pass filtered in time, which at a varying speed cut the two wheels' road
content at different wavenumbers (their speeds differ by ``a × wheelbase / v``): +2 m/s² on 15 m
gave misfits of 1.57 and 0.81 at 20 and 28 m/s; it now filters along the distance travelled.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

from threadpoolctl import threadpool_limits

from vbi_core import ConfigError, simulate_crossing
from vbi_core.identification import DampingEstimate
from vbi_core.io.bag_writer import write_drive_bag
from vbi_core.io.drive import drive_messages
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_bag

EPOCH_NS = 1_800_000_000_123_456_789
BRIDGES: dict[str, dict[str, Any]] = {
    "15m": {"bridge.preset": "15m"},
    "20m (own)": {
        "bridge.span": 20.0,
        "bridge.youngs_modulus": 3.5e10,
        "bridge.second_moment": 0.95,
        "bridge.mass_per_length": 31000.0,
    },
    "35m": {"bridge.preset": "35m"},
}


def _approach(speed: float, acceleration: float) -> float:
    """100 m, or what keeps the speed at the start of the drive ≥ 0.55 of the bridge speed [m]."""
    if acceleration <= 0.0:
        return 100.0
    return min(100.0, speed**2 * (1.0 - 0.55**2) / (2.0 * acceleration))


def _identify(cfg: PipelineConfig, t0_ns: int, tmp: Path) -> DampingEstimate:
    d = drive_messages(
        simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start, t0_ns=t0_ns, odom_rate=200.0
    )
    bag = Path(tempfile.mkdtemp(dir=tmp)) / "drive"
    write_drive_bag(bag, [d], namespace=cfg.namespace, storage=cfg.storage)
    ((_, est),) = identify_bag(bag, cfg)
    return est


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--damping", type=float, default=0.028)
    ap.add_argument("--compare-zero", action="store_true", help="also identify the drive stamped from 0")
    ap.add_argument("--lowpass", type=float, default=None, help="low-pass [Hz] (default the pipeline's)")
    args = ap.parse_args()
    xi = args.damping
    lp = "the pipeline's low-pass" if args.lowpass is None else f"low-pass {args.lowpass:g} Hz"
    print(f"noise-free, ξ {100 * xi:g} %, bags stamped from {EPOCH_NS * 1e-9:.4g} s, default chain, {lp}")
    cols = "| bridge | v [m/s] | a [m/s²] | approach [m] | ξ̂ [%] | error [%] | status | misfit | δ [m] | calibration |"
    if args.compare_zero:
        cols += " ξ̂ from 0 s − ξ̂ [%] |"
    print(cols)
    print("|" + "---|" * (cols.count("|") - 1))
    worst, n_bad, n = 0.0, 0, 0
    t_start = time.perf_counter()
    with threadpool_limits(limits=1, user_api="blas"), tempfile.TemporaryDirectory() as tmp_s:
        tmp = Path(tmp_s)
        for name, bridge in BRIDGES.items():
            for speed in (12.0, 20.0, 28.0):
                for acc in (-2.0, -1.0, -0.5, 0.5, 1.0, 2.0):
                    approach = _approach(speed, acc)
                    params = {**bridge, "bridge.damping_ratio": xi, "speed": speed, "acceleration": acc}
                    if args.lowpass is not None:
                        params["lowpass"] = args.lowpass
                    try:
                        cfg = PipelineConfig.from_params({**params, "approach": approach})
                    except ConfigError:
                        print(
                            f"| {name} | {speed:g} | {acc:+g} | {approach:.0f} | skipped: below half speed after the bridge |"
                        )
                        continue
                    est = _identify(cfg, EPOCH_NS, tmp)
                    err = 100.0 * (est.damping_refined / xi - 1.0)
                    n += 1
                    worst = max(worst, abs(err))
                    n_bad += int(abs(err) > 1.0 or est.status != "ok")
                    cal = est.calibration
                    row = (
                        f"| {name} | {speed:g} | {acc:+g} | {approach:.0f} | {100 * est.damping_refined:.4f} | "
                        f"{err:+.3f} | {est.status} | {cal.misfit_ratio:.3g} | {cal.position_offset:+.4f} | "
                        f"{cal.status} |"
                    )
                    if args.compare_zero:
                        zero = _identify(cfg, 0, tmp)
                        row += f" {100 * (zero.damping_refined - est.damping_refined):+.2e} |"
                    print(row, flush=True)
    print(
        f"\n{n} drives: largest error {worst:.3f} %, {n_bad} off by more than 1 % or not ok "
        f"({time.perf_counter() - t_start:.0f} s)"
    )


if __name__ == "__main__":
    main()

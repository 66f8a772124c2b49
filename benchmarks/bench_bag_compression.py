"""MCAP chunk compression of the recorder: bag size and write throughput for none, zstd, lz4.

Writes the streams of simulated drives (both axle Imu streams at 8192 Hz and odometry, as the
recorder does, message by message) into a bag per compression and prints a table.

    .venv/bin/python benchmarks/bench_bag_compression.py [--seconds 6]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from vbi_core import simulate_crossing
from vbi_core.io.bag_writer import COMPRESSIONS, BagRecorder
from vbi_core.io.drive import drive_messages
from vbi_core.io.messages import TOPICS
from vbi_core.pipeline.config import PipelineConfig


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=6.0, help="drive length [s] (default 6)")
    args = ap.parse_args()
    speed = 20.0
    cfg = PipelineConfig.from_file(None, {"speed": speed, "approach": max(1.0, args.seconds * speed - 20.0)})
    d = drive_messages(simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start)
    n = d.stamps_ns.size
    print(f"{n} samples per axle ({n / 8192:.1f} s), {2 * n + len(d.odom)} messages")
    print("| compression | bag size [MB] | ratio | write [s] | messages/s |")
    print("|---|---|---|---|---|")
    base = None
    with tempfile.TemporaryDirectory() as tmp:
        for c in COMPRESSIONS:
            t0 = time.perf_counter()
            with BagRecorder(Path(tmp) / c, compression=c) as rec:
                for name in ("axle_front/imu", "axle_rear/imu", "odom"):
                    rec.add_topic(f"/vbi/{name}", TOPICS[name])
                j = 0
                for i in range(n):
                    s = int(d.stamps_ns[i])
                    rec.write("/vbi/axle_front/imu", s, d.front[i])
                    rec.write("/vbi/axle_rear/imu", s, d.rear[i])
                    if j < d.odom_index.size and d.odom_index[j] == i:
                        rec.write("/vbi/odom", s, d.odom[j])
                        j += 1
            dt = time.perf_counter() - t0
            size = sum(p.stat().st_size for p in (Path(tmp) / c).iterdir()) / 1e6
            base = base or size
            msgs = 2 * n + len(d.odom)
            print(f"| {c} | {size:.2f} | {base / size:.1f}x | {dt:.2f} | {msgs / dt:,.0f} |")


if __name__ == "__main__":
    main()

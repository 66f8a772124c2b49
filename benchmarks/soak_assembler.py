"""Soak of the crossing assembler: one crossing, then driving on (x increasing) for 10 minutes.

    .venv/bin/python benchmarks/soak_assembler.py [--minutes 10] [--crossings 3]

The assembler is fed as the identifier node feeds it (serialised Imu and odometry in 50 ms
batches, 8192 Hz, odometry at 100 Hz): 25 m bridge, 25 m/s, 15 m approach, then ``--minutes`` of
driving after the bridge, the odometry distance still increasing (distance from the start of the
drive), then the same again ``--crossings`` times with the clock going on. The table gives the
samples held in the buffers (``CrossingAssembler.held``) and the memory allocated by Python
(tracemalloc) every simulated minute: both must stay flat (issue 14, item 7: before, 9.8 M
samples were held after 10 minutes, ~1 GB per hour).
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

from vbi_core import simulate_crossing
from vbi_core.io.drive import drive_messages
from vbi_core.io.messages import decode_imu, decode_odometry, encode_imu, encode_odometry
from vbi_core.pipeline.config import PipelineConfig

G = 9.806


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0, help="driving after each crossing [min]")
    ap.add_argument("--crossings", type=int, default=1)
    args = ap.parse_args()
    cfg = PipelineConfig.from_file(None, {"approach": 15.0, "bridge.preset": "25m", "speed": 25.0})
    drive = drive_messages(simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start)
    fs = cfg.scenario.sampling_rate
    n = round(0.05 * fs)
    stamps, acc = decode_imu(drive.front)
    _, acc_r = decode_imu(drive.rear)
    odometry = decode_odometry(drive.odom)
    asm = cfg.assembler()
    tracemalloc.start()
    print("| crossing | driven after the bridge [s] | samples held | Python memory [MB] | crossings out |")
    print("|---|---|---|---|---|")
    out: list[str] = []
    t0 = time.perf_counter()
    offset = 0
    for c in range(args.crossings):
        # the crossing: its messages with the clock going on (x restarts: a new pass)
        sf = stamps + offset
        front = encode_imu(sf, acc[:, 2], "axle_front")
        rear = encode_imu(sf, acc_r[:, 2], "axle_rear")
        odom_all = [encode_odometry(int(t) + offset, x, v) for t, x, v in zip(*odometry, strict=True)]
        for a in range(0, sf.size, n):
            sel = np.flatnonzero((drive.odom_index >= a) & (drive.odom_index < a + n))
            asm.add_serialized(front[a : a + n], rear[a : a + n], [odom_all[k] for k in sel])
            out += ["rejected" if e.problems else "ok" for e in asm.poll()]
        t_end = int(sf[-1])
        x_end = cfg.bridge_start + cfg.scenario.bridge.span + cfg.scenario.vehicle.wheelbase + 1.0
        batches = round(args.minutes * 60.0 / 0.05)
        for k in range(batches):
            t = t_end + np.round((k * n + 1 + np.arange(n)) * 1e9 / fs).astype(np.int64)
            z = G + 0.05 * np.sin(t * 1e-8)
            to = t[:: round(fs / 100)]
            odom = [encode_odometry(int(s), x_end + 25.0 * (s - t_end) * 1e-9, 25.0) for s in to]
            asm.add_serialized(encode_imu(t, z, "axle_front"), encode_imu(t, z, "axle_rear"), odom)
            out += ["rejected" if e.problems else "ok" for e in asm.poll()]
            if (k + 1) % round(60.0 / 0.05) == 0:
                mb = tracemalloc.get_traced_memory()[0] / 1e6
                print(
                    f"| {c} | {(k + 1) * 0.05:.0f} | {asm.held()} | {mb:.1f} | {', '.join(out)} |", flush=True
                )
        offset = int(t[-1]) + 1_000_000_000 - int(stamps[0])
    out += ["rejected" if e.problems else "ok" for e in asm.finish()]
    print(f"\n{len(out)} crossing(s): {', '.join(out)}; {time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    main()

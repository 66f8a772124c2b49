"""Soak: many crossings through the live pipeline (separate processes); memory must stay bounded.

    .venv/bin/python benchmarks/soak_pipeline.py [--crossings 50] [--rtf 0]

Simulator, identifier and recorder run as in ``bench_pipeline.py`` (15 m bridge, 30 m/s, 20 m
approach: 1.3 s of data per crossing). The resident memory (VmRSS) of each node is sampled every
0.5 s; the table gives it after the first tenth, at half time and at the end, and the growth over
the second half in MB per 10 crossings. Losses: samples published vs received by the identifier
vs in the bag.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from bench_pipeline import spawn
from rosbags.highlevel import AnyReader

from vbi_core.io.messages import typestore

SETTINGS: dict[str, Any] = {"approach": 20.0, "bridge.preset": "15m", "speed": 30.0}


def rss_mb(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--crossings", type=int, default=50)
    ap.add_argument("--rtf", type=float, default=0.0, help="real-time factor (0 = as fast as possible)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        env = {
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
            "ROS_DOMAIN_ID": str(120 + os.getpid() % 80),
            "ROS_LOG_DIR": str(work / "log"),
        }
        params = {**SETTINGS, "crossings": args.crossings}
        bag = work / "bag"
        procs = {
            "identifier": spawn("vbi_identify_node.node", params, env, work / "ident.log"),
            "recorder": spawn("vbi_tools.recorder", {"bag": str(bag)}, env, work / "rec.log"),
        }
        t0 = time.monotonic()
        procs["sim"] = spawn(
            "vbi_sim_node.node",
            {
                **params,
                "real_time_factor": args.rtf,
                "exit_when_done": True,
                "startup_wait": 20.0,
                "subscribers": 2,
            },
            env,
            work / "sim.log",
        )
        samples: list[tuple[float, dict[str, float]]] = []
        try:
            while procs["sim"].poll() is None:
                samples.append((time.monotonic() - t0, {k: rss_mb(p.pid) for k, p in procs.items()}))
                time.sleep(0.5)
            time.sleep(3.0)
            samples.append(
                (time.monotonic() - t0, {k: rss_mb(p.pid) for k, p in procs.items() if k != "sim"})
            )
        finally:
            for k in ("recorder", "identifier"):
                procs[k].send_signal(signal.SIGINT)
            for p in procs.values():
                try:
                    p.wait(timeout=30)
                except Exception:
                    p.kill()
        wall = samples[-1][0]
        sim_log = (work / "sim.log").read_text()
        published = int(re.findall(r"published (\d+) samples", sim_log)[-1])
        with AnyReader([bag], default_typestore=typestore()) as r:
            counts = {c.topic: c.msgcount for c in r.connections}
            conns = [c for c in r.connections if c.topic == "/vbi/damping_estimate"]
            ests: list[Any] = [r.deserialize(d, c.msgtype) for c, _, d in r.messages(connections=conns)]
            dconns = [c for c in r.connections if c.topic == "/vbi/diagnostics"]
            diags: list[Any] = [r.deserialize(d, c.msgtype) for c, _, d in r.messages(connections=dconns)]
        received = [
            kv.value
            for d in diags
            for st in d.status
            for kv in st.values
            if kv.key == "received_front_rear_odom"
        ]
        recv = int(received[-1].split(",")[0]) if received else 0
        xi = np.array([e.damping_refined for e in ests if e.status == 0])

    print(f"{args.crossings} crossings, rtf {args.rtf:g}, wall {wall:.1f} s")
    print(
        "| node | RSS after 10 % [MB] | at 50 % [MB] | at end [MB] | max [MB] | growth, 2nd half [MB / 10 crossings] |"
    )
    print("|---|---|---|---|---|---|")
    for k in ("sim", "identifier", "recorder"):
        pts = [(t, m[k]) for t, m in samples if k in m and np.isfinite(m[k])]
        ts = np.array([t for t, _ in pts])
        ms = np.array([m for _, m in pts])
        half = ts >= 0.5 * ts[-1]
        slope = np.polyfit(ts[half], ms[half], 1)[0] if half.sum() > 2 else float("nan")
        per10 = slope * ts[-1] / args.crossings * 10
        i10, i50 = (int(np.searchsorted(ts, f * ts[-1])) for f in (0.1, 0.5))
        print(f"| {k} | {ms[i10]:.0f} | {ms[i50]:.0f} | {ms[-1]:.0f} | {ms.max():.0f} | {per10:+.2f} |")
    print()
    print(
        "| published / axle | received by identifier | in bag | lost | estimates (ok) | ξ ok: mean / max |ξ−3 %| |"
    )
    print("|---|---|---|---|---|---|")
    bag_front = counts.get("/vbi/axle_front/imu", 0)
    dev = np.abs(xi - 0.03).max() * 100 if xi.size else float("nan")
    print(
        f"| {published} | {recv} | {bag_front} | {published - min(recv, bag_front)} | {len(ests)} ({xi.size}) | "
        f"{100 * xi.mean():.3f} % / {dev:.3f} |"
    )


if __name__ == "__main__":
    main()

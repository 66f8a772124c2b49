"""Benchmark: the live pipeline as separate processes (simulator, identifier, recorder).

    .venv/bin/python benchmarks/bench_pipeline.py [--crossings 10] [--rtf 1 3 0] [--nice -10 0]
        [--approach 60] [--load] [--fastdds-profiles] [--discovery-range LOCALHOST]
        [--paths batched python]

For each real-time factor and identification-thread nice value (``identification_nice``):
samples published vs received by the identifier and in the bag (lost), wall time vs simulated
time, latency from a crossing being complete to its estimate and the identification's CPU time
(the identifier's diagnostics), the cores each node used while publishing (its CPU time over
the wall time), its cores per real-time second (its CPU time over the seconds of data published:
what a vehicle computer must give it at real time) and its peak RSS. ``--paths`` runs each case
on the batched path (the C extension ``_vbi_batch``, :mod:`vbi_ros.batch`) and/or rclpy's
per-message path (``VBI_BATCH=python``), A/B in the same run. Scenario: 25 m bridge, 25 m/s, 60 m approach (3.56 s of data
per crossing: the 45 m the identifier keeps before the entrance, so the approach calibration
runs, as in the default chain), ξ = 3 %, class A. ``--load`` runs a busy loop in another
process meanwhile (one core kept busy, as another job on the machine would).
``--discovery-range`` is ``ROS_AUTOMATIC_DISCOVERY_RANGE`` (LOCALHOST, as the tests; SUBNET is
ROS's default, under which the Fast DDS profiles' transports are used as they are).
``--fastdds-profiles`` starts the nodes with the bringup's Fast DDS profiles (what the launch
file and ``vbi_demo`` do: histories up to the QoS depths instead of Fast DDS's 5000 samples,
a larger shared-memory transport and a 0.1 s writer heartbeat).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.highlevel import AnyReader

from vbi_core.io.messages import typestore

SETTINGS: dict[str, Any] = {"approach": 60.0, "bridge.preset": "25m", "speed": 25.0}


def spawn(module: str, params: dict[str, Any], env: dict[str, str], log: Path) -> subprocess.Popen[bytes]:
    args = [sys.executable, "-m", module, "--ros-args"]
    for k, v in params.items():
        args += ["-p", f"{k}:={str(v).lower() if isinstance(v, bool) else v}"]
    return subprocess.Popen(args, env={**os.environ, **env}, stdout=log.open("wb"), stderr=subprocess.STDOUT)


def peak_rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def cpu_s(pid: int) -> float:
    """CPU time (user + system) of process ``pid`` so far [s] (nan once it cannot be read)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return float("nan")
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def run(
    rtf: float,
    crossings: int,
    work: Path,
    domain: int,
    nice: int = -10,
    discovery_range: str = "LOCALHOST",
    path: str = "batched",
    mode: str = "",
) -> dict[str, Any]:
    env = {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": discovery_range,
        "ROS_DOMAIN_ID": str(domain),
        "ROS_LOG_DIR": str(work / "log"),
        "VBI_BATCH": "python" if path == "python" else "",
    }
    bag = work / f"bag_rtf{rtf:g}"
    params = {**SETTINGS, "crossings": crossings}
    ident = spawn("vbi_identify_node.node", {**params, "identification_nice": nice}, env, work / "ident.log")
    rec = spawn("vbi_tools.recorder", {"bag": str(bag)}, env, work / "rec.log")
    t0 = time.monotonic()
    sim = spawn(
        "vbi_sim_node.node",
        {**params, "real_time_factor": rtf, "exit_when_done": True, "startup_wait": 20.0, "subscribers": 2},
        {**env, "RMW_FASTRTPS_PUBLICATION_MODE": mode} if mode else env,
        work / "sim.log",
    )
    rss: dict[str, float] = {}
    load = (
        subprocess.Popen([sys.executable, "-c", "while True: pass"])
        if os.environ.get("VBI_BENCH_LOAD")
        else None
    )
    procs = {"sim": sim, "identifier": ident, "recorder": rec}
    cpu0: dict[str, float] = {}
    cpu1: dict[str, float] = {}
    t_cpu = [0.0, 0.0]
    try:
        while sim.poll() is None:
            rss["sim"] = max(rss.get("sim", 0.0), peak_rss_mb(sim.pid))
            now = {k: cpu_s(p.pid) for k, p in procs.items()}
            readable = all(np.isfinite(v) for v in now.values())
            if not cpu0 and readable and "crossing 1/" in (work / "sim.log").read_text(errors="replace"):
                cpu0, t_cpu[0] = now, time.monotonic()  # publishing has started
            elif cpu0 and readable:
                cpu1, t_cpu[1] = now, time.monotonic()
            time.sleep(0.2)
        wall = time.monotonic() - t0
        time.sleep(2.0)
        rss["identifier"] = peak_rss_mb(ident.pid)
        rss["recorder"] = peak_rss_mb(rec.pid)
    finally:
        rec.send_signal(signal.SIGINT)
        ident.send_signal(signal.SIGINT)
        if load is not None:
            load.kill()
            load.wait()
        for p in (rec, ident, sim):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
    sim_log = (work / "sim.log").read_text()
    published = int(re.findall(r"published (\d+) samples", sim_log)[-1])
    # publishing time: from the first crossing's start to "done" (ROS log stamps)
    stamps = [
        float(m)
        for m in re.findall(r"\[INFO\] \[(\d+\.\d+)\] \[(?:vbi\.)?vbi_sim_node\]: (?:crossing|done)", sim_log)
    ]
    publishing = stamps[-1] - stamps[0] if len(stamps) > 1 else wall
    # the CPU time the simulation of crossings 2.. took (the physics, in the measured window)
    paces = [float(m) for m in re.findall(r"\((\d+\.\d+)x real time, real_time_factor", sim_log)]
    physics = [float(m) for m in re.findall(r"physics (\d+\.\d+) s in all", sim_log)]
    with AnyReader([bag], default_typestore=typestore()) as r:
        counts = {c.topic: c.msgcount for c in r.connections}
        est_conns = [c for c in r.connections if c.topic == "/vbi/damping_estimate"]
        diag_conns = [c for c in r.connections if c.topic == "/diagnostics"]
        ests: list[Any] = [r.deserialize(d, c.msgtype) for c, _, d in r.messages(connections=est_conns)]
        diags: list[Any] = [r.deserialize(d, c.msgtype) for c, _, d in r.messages(connections=diag_conns)]
    status = [
        {kv.key: kv.value for kv in st.values}
        for d in diags
        for st in d.status
        if st.name == "/vbi/vbi_identify_node"
    ]
    # the identifier's status at each crossing carries that crossing's latency
    per_crossing: dict[int, tuple[int, float, float]] = {}
    for s in status:  # the last status naming a crossing has its numbers (the node sets them after)
        if s.get("last_latency_s"):
            key = int(s["last_crossing"])
            per_crossing[key] = (key, float(s["last_latency_s"]), float(s.get("last_cpu_s", "nan")))
    rows = sorted(per_crossing.values())
    lat = [v for _, v, _ in rows]
    cpu = [c for _, _, c in rows]
    recv_front = max((int(s["received_front"]) for s in status), default=0)
    # the seconds of data published: the simulator logs each crossing's (else a 3 m wheelbase's
    # estimate: approach, bridge, wheelbase and 1 m beyond at the speed)
    logged = [float(m) for m in re.findall(r" s for (\d+\.\d+) s of data", sim_log)]
    data_s = (
        sum(logged)
        if len(logged) == crossings
        else crossings * (SETTINGS["approach"] + 29) / SETTINGS["speed"]
    )
    return {
        "rtf": rtf,
        "path": path,
        "mode": mode or "default",
        "physics": physics[-1] if physics else 0.0,
        "paces": paces,
        "nice": nice,
        "applied_nice": max((str(s.get("identification_nice", "")) for s in status), default=""),
        "published": published,
        "received": recv_front,
        "bag": counts.get("/vbi/axle_front/imu", 0),
        "estimates": len(ests),
        "ok": sum(e.status == 0 for e in ests),
        "xi": [round(100 * e.damping_refined, 3) for e in ests],
        "wall": wall,
        "publishing": publishing,
        "data_s": data_s,
        "latency_max": max(lat) if lat else float("nan"),
        "latency_median": float(np.median(lat)) if lat else float("nan"),
        "latencies": lat,
        "cpu_median": float(np.median(cpu)) if cpu else float("nan"),
        "cpus": cpu,
        "rss": rss,
        # cores used while publishing (CPU time over wall time, from the first crossing on)
        "cores": {k: (cpu1[k] - cpu0[k]) / (t_cpu[1] - t_cpu[0]) for k in cpu1} if cpu1 else {},
        # cores per real-time second: CPU time over the seconds of data published meanwhile
        "per_data_s": {k: (cpu1[k] - cpu0[k]) / data_s for k in cpu1} if cpu1 else {},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--crossings", type=int, default=10)
    ap.add_argument("--rtf", type=float, nargs="+", default=[1.0, 3.0, 0.0])
    ap.add_argument("--nice", type=int, nargs="+", default=[-10], help="identification_nice values")
    ap.add_argument("--approach", type=float, default=SETTINGS["approach"], help="road before the bridge [m]")
    ap.add_argument("--load", action="store_true", help="keep one core busy meanwhile")
    ap.add_argument("--fastdds-profiles", action="store_true", help="the bringup's Fast DDS profiles")
    ap.add_argument(
        "--paths",
        nargs="+",
        default=["batched"],
        choices=["batched", "python"],
        help="the batched path (C extension) and/or rclpy's per-message path (VBI_BATCH=python)",
    )
    ap.add_argument(
        "--sim-modes",
        nargs="+",
        default=[""],
        choices=["", "SYNCHRONOUS", "ASYNCHRONOUS"],
        help="the simulator's RMW_FASTRTPS_PUBLICATION_MODE ('' = the environment's, else rmw_fastrtps's SYNCHRONOUS)",
    )
    ap.add_argument(
        "--discovery-range",
        default="LOCALHOST",
        choices=["LOCALHOST", "SUBNET"],
        help="ROS_AUTOMATIC_DISCOVERY_RANGE",
    )
    args = ap.parse_args()
    SETTINGS["approach"] = args.approach
    if args.load:
        os.environ["VBI_BENCH_LOAD"] = "1"
    if args.fastdds_profiles:
        from vbi_bringup.fastdds import use_profiles

        print(f"Fast DDS profiles: {use_profiles()}")
    rows = []
    keep = os.environ.get("VBI_BENCH_WORK")  # a directory to keep the runs' logs and bags in
    with contextlib.nullcontext(keep) if keep else tempfile.TemporaryDirectory() as tmp:
        runs = [
            (rtf, nice, path, mode)
            for rtf in args.rtf
            for nice in args.nice
            for path in args.paths
            for mode in args.sim_modes
        ]
        for i, (rtf, nice, path, mode) in enumerate(runs):
            work = Path(tmp) / f"run{i}"
            work.mkdir()
            domain = 150 + (os.getpid() + i) % 80
            rows.append(run(rtf, args.crossings, work, domain, nice, args.discovery_range, path, mode))
    print(f"{args.crossings} crossings; 'received' = front-axle samples the identifier got (rear alike)")
    print(
        "| rtf | path | sim publication mode | nice (applied) | published/axle | received | in bag | lost | estimates (ok) | publishing [s] | data [s] | x real time | latency median / max [s] | CPU median [s] | cores sim / ident / rec | cores per real-time s sim / ident / rec | sim without the physics | peak RSS sim / ident / rec [MB] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        rss, cores, per = r["rss"], r["cores"], r["per_data_s"]
        used = " / ".join(f"{cores.get(k, float('nan')):.2f}" for k in ("sim", "identifier", "recorder"))
        sized = " / ".join(f"{per.get(k, float('nan')):.3f}" for k in ("sim", "identifier", "recorder"))
        bare = per.get("sim", float("nan")) - r["physics"] / r["data_s"]
        print(
            f"| {r['rtf']:g} | {r['path']} | {r['mode']} | {r['nice']} ({r['applied_nice'] or '-'}) | {r['published']} | {r['received']} | {r['bag']} | {r['published'] - r['received']} | "
            f"{r['estimates']} ({r['ok']}) | {r['publishing']:.1f} | {r['data_s']:.1f} | {r['data_s'] / r['publishing']:.2f} | "
            f"{r['latency_median']:.3f} / {r['latency_max']:.3f} | {r['cpu_median']:.3f} | {used} | {sized} | {bare:.3f} | {rss.get('sim', 0):.0f} / {rss.get('identifier', 0):.0f} / {rss.get('recorder', 0):.0f} |"
        )
    for r in rows:
        tag = f"rtf {r['rtf']:g}, {r['path']}, {r['mode']}, nice {r['nice']}"
        print(f"{tag}: estimates [%] {r['xi']}")
        print(f"{tag}: the simulator's pace per crossing [x real time] {r['paces']}")
        print(f"{tag}: latency per crossing [s] {[round(v, 3) for v in r['latencies']]}")
        print(f"{tag}: identification CPU per crossing [s] {[round(v, 3) for v in r['cpus']]}")


if __name__ == "__main__":
    main()

"""Benchmark: what each reliable reader of the axle streams costs the simulator (issue 25).

    .venv/bin/python benchmarks/stream_readers.py [--readers 0 1 2 3] [--batched-readers]

One drive of the 35 m bridge at 10 m/s (5.7 s of data) at real time per row, the simulator a
process of its own with the bringup's Fast DDS profiles and LOCALHOST discovery, and N reliable
subscribers of both axle streams, each a process: rclpy per-message subscribers (the ``ECHO`` of
``tests/test_faults.py``, as ``ros2 topic echo`` would be), or with ``--batched-readers`` ones that
take by batch (``vbi_ros.batch.BatchSubscription``, as the identifier and the recorder do). The
table gives the simulator's pace and CPU time per second of data (its log), the readers' (from
``/proc``), and the simulator's CPU per sample and reader beyond what it costs with none: the
synchronous UDPv4 datagram each reader gets per sample.
"""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from readers import cpu_s, graph_env, simulator_cpu_s
from rosutil import reap, reserved_domain, spawn, spawn_script, wait_for_line
from test_faults import ECHO, SLOW, _paced

#: A reliable reader of both axle streams that takes them by batch on a 20 Hz timer.
BATCHED = """
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from sensor_msgs.msg import Imu
from vbi_ros.batch import BatchSubscription
from vbi_ros.qos import SENSOR_QOS
rclpy.init()
node = rclpy.create_node("batched_reader", namespace="/vbi")
subs = [BatchSubscription(node, Imu, t, SENSOR_QOS) for t in ("axle_front/imu", "axle_rear/imu")]
got = [0, 0]
def take():
    for i, s in enumerate(subs):
        data, offsets = s.take()
        got[i] += len(offsets) - 1
node.create_timer(0.05, take)
print("listening", flush=True)
ex = EventsExecutor()
ex.add_node(node)
try:
    while True:
        ex.spin_once(timeout_sec=0.5)
        print("received", *got, flush=True)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
finally:
    for s in subs:
        s.destroy()
    node.destroy_node()
    rclpy.try_shutdown()
"""


def drive(
    n: int, script: str, env: dict[str, str], work: Path
) -> tuple[float, float, float, int, list[float]]:
    """(data [s], wall [s], simulator CPU [s], samples per axle, each reader's CPU [s])."""
    subs = [spawn_script(script, env, work / f"r{n}_{k}.log") for k in range(n)]
    sim = None
    try:
        for k in range(n):
            if wait_for_line(work / f"r{n}_{k}.log", "listening", 60) is None:
                raise RuntimeError((work / f"r{n}_{k}.log").read_text())
        cpu0 = [cpu_s(p.pid) for p in subs]
        params = {**SLOW, "crossings": 1, "real_time_factor": 1.0, "exit_when_done": True}
        params.update(startup_wait=60.0, subscribers=n)
        log = work / f"sim{n}.log"
        sim = spawn("vbi_sim_node.node", params, env, log)
        if sim.wait(timeout=300) != 0:
            raise RuntimeError(log.read_text())
        used = [cpu_s(p.pid) - c for p, c in zip(subs, cpu0, strict=True)]
        samples, wall, data, _, _ = _paced(log)
        for p in subs:
            p.send_signal(signal.SIGINT)
        for p in subs:
            p.wait(timeout=30)
        return data, wall, simulator_cpu_s(log), samples, used
    finally:
        reap(sim, *subs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--readers", nargs="+", type=int, default=[0, 1, 2, 3])
    ap.add_argument("--batched-readers", action="store_true", help="readers that take by batch")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp, reserved_domain() as domain:
        env = graph_env(domain, Path(tmp))
        script = BATCHED if args.batched_readers else ECHO
        for n in args.readers:
            rows.append((n, *drive(n, script, env, Path(tmp))))
    kind = "batched" if args.batched_readers else "rclpy per-message"
    print(f"\n35 m bridge at 10 m/s, real time; {kind} readers\n")
    print(
        "| reliable readers | × real time | simulator cores per real-time s | each reader's | simulator µs per sample and reader beyond none |"
    )
    print("|---|---|---|---|---|")
    base = next(((cpu / data) for n, data, _, cpu, _, _ in rows if n == 0), None)
    for n, data, wall, cpu, samples, used in rows:
        extra = f"{1e6 * (cpu - base * data) / (2 * samples * n):.1f}" if base is not None and n else "—"
        each = ", ".join(f"{u / data:.3f}" for u in used) or "—"
        print(f"| {n} | {data / wall:.2f} | {cpu / data:.3f} | {each} | {extra} |")


if __name__ == "__main__":
    main()

"""Soak: real-time driving through the live pipeline while each reader is SIGKILLed and restarted.

    .venv/bin/python benchmarks/soak_pipeline.py [--minutes 30] [--period 5] [--load]

The simulator drives crossings of the 35 m bridge at 10 m/s (5.7 s of data each, the next one
1 s later in its stamps, from the epoch stamp 1.8e9 s) at real time for ``--minutes``; the
identifier, the recorder and a reliable echo subscriber of both axle streams run in their own
processes, with the bringup's Fast DDS profiles and LOCALHOST discovery (as
``fault_pipeline.py``). Every ``--period`` minutes each of the three is SIGKILLed once, in turn
(a third of a period apart, at the next front axle on the bridge), and started again at once.
The simulator is never killed: it is the reference (what it published, from its log).

It reports:

- per kill: the victim's down time (kill to its ready line), the samples published meanwhile
  (what it could not receive, as the other stream saw it: the echo's ticks or the recorder's
  log times) and what it lost: the samples missing from its stream (as holes, maximal runs of
  missing samples, per axle) and by how much the hole exceeds what was published while it was
  down (the time to match the writers after its ready line; for the recorder the last chunk a
  SIGKILL loses unwritten; for the echo up to its last 0.1 s print); for the echo also the time
  from the kill until its new subscription matched a writer (its ``matched`` event: before it,
  no reader can receive) and its loss beyond what was published until then. A hole beyond one per kill,
  or a loss of a reader that was not killed, is a defect. The recorder's stream is what its
  bags hold (each incarnation's, salvaged), the echo's what it printed (the runs of consecutive
  stamps it took);
- per crossing the identifier's estimate (from this process, a subscriber of
  ``damping_estimate`` that is never killed): every crossing is ``ok`` except the one each
  identifier kill cut (rejected or never reported);
- the simulator's pace per crossing (wall time over data time) and publish calls stalled over
  1.5 s;
- resident memory (VmRSS) of each process and the Fast DDS files in ``/dev/shm`` (files, MB) over
  time; the files the killed processes held that are still there at the end. ``/dev/shm`` is
  the machine's: other processes' files count in its totals.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from readers import Readers, graph_env
from rosutil import reap, reserved_domain, spawn
from test_faults import SLOW

from vbi_core.io.messages import header_stamp_ns

VICTIMS = ("identifier", "recorder", "echo")
RATE = 8192.0
DT_NS = 1e9 / RATE
START_STAMP = 1.8e9
#: A reliable reader of both axle streams that prints the runs of consecutive stamps it took
#: (``run AXLE FIRST LAST COUNT``; every 0.1 s the open run of each axle and ``tick WALL LAST``,
#: the wall time [s] and the last front-axle stamp taken).
ECHO = """
import time
import rclpy
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from sensor_msgs.msg import Imu
from vbi_core.io.messages import header_stamp_ns
from vbi_ros.qos import SENSOR_QOS
rclpy.init()
node = rclpy.create_node("echo", namespace="/vbi")
runs = [[0, -10**18, 0], [0, -10**18, 0]]  # first, last, count
def counter(i):
    run = runs[i]
    def take(data):
        s = header_stamp_ns(data)
        if not 0 < s - run[1] < 183106:  # 1.5 samples at 8192 Hz: a new run
            if run[2]:
                print("run", i, *run, flush=True)
            run[0], run[2] = s, 0
        run[1] = s
        run[2] += 1
    return take
matched = [False, False]
def on_match(i):
    def seen(info):  # the first writer matched: from here on it can receive
        if info.current_count > 0 and not matched[i]:
            matched[i] = True
            print("matched", i, time.time(), flush=True)
    return SubscriptionEventCallbacks(matched=seen)
node.create_subscription(Imu, "axle_front/imu", counter(0), SENSOR_QOS, raw=True, event_callbacks=on_match(0))
node.create_subscription(Imu, "axle_rear/imu", counter(1), SENSOR_QOS, raw=True, event_callbacks=on_match(1))
print("listening", flush=True)
ex = EventsExecutor()
ex.add_node(node)
try:
    while True:
        end = time.monotonic() + 0.1
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        for i, run in enumerate(runs):
            if run[2]:
                print("open", i, *run, flush=True)
        print("tick", time.time(), runs[0][1], flush=True)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
finally:
    for i, run in enumerate(runs):
        if run[2]:
            print("run", i, *run, flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
"""


def rss_mb(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return float("nan")


def shm_total() -> tuple[int, float]:
    """Fast DDS files in /dev/shm (the machine's): (count, MB)."""
    n, size = 0, 0
    for p in Path("/dev/shm").glob("*fastrtps*"):
        try:
            size += p.stat().st_size
            n += 1
        except OSError:
            pass
    return n, size / 1e6


def shm_held(pid: int) -> set[str]:
    """The Fast DDS files in /dev/shm that process ``pid`` holds open or maps."""
    held: set[str] = set()
    try:
        for fd in Path(f"/proc/{pid}/fd").iterdir():
            target = os.readlink(fd)
            if target.startswith("/dev/shm/") and "fastrtps" in target:
                held.add(target)
        for line in Path(f"/proc/{pid}/maps").read_text().splitlines():
            path = line.split(maxsplit=5)[-1] if line.count(" ") >= 5 else ""
            if path.startswith("/dev/shm/") and "fastrtps" in path:
                held.add(path)
    except OSError:
        pass
    return held


class Estimates:
    """This process's subscriber of ``damping_estimate``: (crossing start [ns], status)."""

    def __init__(self, env: dict[str, str]) -> None:
        os.environ.update(env)
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from vbi_interfaces.msg import DampingEstimate
        from vbi_ros.qos import LATCHED_QOS

        self.got: dict[int, tuple[int, float]] = {}
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("soak_watch", namespace="/vbi", context=self.context)
        self.node.create_subscription(DampingEstimate, "damping_estimate", self._take, LATCHED_QOS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _take(self, msg: Any) -> None:
        start = msg.crossing_start.sec * 1_000_000_000 + msg.crossing_start.nanosec
        self.got[start] = (int(msg.status), float(msg.damping_refined))

    def _spin(self) -> None:
        while self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.2)
            except Exception:  # shut down under it
                return

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self.thread.join(timeout=5)


class Pipeline(Readers):
    """The simulator, and the three readers, each restartable."""

    def __init__(self, env: dict[str, str], work: Path) -> None:
        super().__init__(env, work, identifier=SLOW, subscriber=("echo", ECHO))
        self.dead_held: list[str] = []  # /dev/shm files the killed processes held
        self.sim: subprocess.Popen[bytes] | None = None
        self.sim_log = work / "sim.log"

    def start_simulator(self) -> None:
        params = {**SLOW, "crossings": 100000, "real_time_factor": 1.0, "subscribers": 3}
        params.update(startup_wait=60.0, start_stamp=START_STAMP)
        self.sim = spawn("vbi_sim_node.node", params, self.env, self.sim_log)

    def on_bridge(self) -> int:
        """Front axles on the bridge so far (the simulator's log)."""
        return len(re.findall("front axle on the bridge", self.sim_log.read_text(errors="replace")))

    def kill(self, name: str) -> dict[str, Any]:
        """SIGKILL ``name`` at the next front axle on the bridge and start it again: the crossing
        it was killed in, the wall times [s] of the kill and of its ready line, the down time."""
        seen = self.on_bridge()
        end = time.monotonic() + 60
        while self.on_bridge() == seen and time.monotonic() < end:
            time.sleep(0.02)
        p = self.procs[name]
        held = shm_held(p.pid)
        t_kill, wall_kill = time.monotonic(), time.time()
        p.kill()
        p.wait(timeout=10)
        self.dead_held += sorted(held)
        self.start(name)
        down = time.monotonic() - t_kill
        return {"victim": name, "crossing": seen + 1, "kill": wall_kill, "ready": time.time(), "down": down}

    def stop(self, timeout: float = 60.0) -> None:
        """The simulator first (SIGINT), then, once its last crossing is identified, the readers."""
        if self.sim is not None:
            self.sim.send_signal(signal.SIGINT)
            try:
                self.sim.wait(timeout=30)
            except subprocess.TimeoutExpired:
                reap(self.sim)
        time.sleep(5.0)  # the last crossing's identification
        super().stop(timeout)


def crossings_published(sim_log: Path) -> list[tuple[int, int, float, int]]:
    """The crossings the simulator published whole: (first stamp [ns], samples per axle,
    wall / data time, stalled publish calls), its stamps as :func:`vbi_core.io.drive.drive_messages`
    gives them (the next crossing 1 s after the last sample)."""
    text = sim_log.read_text(errors="replace")
    sizes = [int(n) for n in re.findall(r"crossing \d+/\d+: (\d+) samples", text)]
    outs = re.findall(
        r"out: (\d+) samples in ([\d.]+) s for ([\d.]+) s of data .*held [\d.]+ s, (\d+) stalled", text
    )
    out, t0 = [], round(START_STAMP * 1e9)
    for n, (m, wall, data, stalls) in zip(sizes, outs, strict=False):
        assert int(m) == n, (m, n)
        out.append((t0, n, float(wall) / float(data), int(stalls)))
        t0 += round((n - 1) * DT_NS) + 1_000_000_000
    return out


class Timeline:
    """Global sample numbers of the published crossings (crossing k's first sample is the sum of
    the earlier crossings' sizes)."""

    def __init__(self, crossings: list[tuple[int, int, float, int]]) -> None:
        self.t0 = np.array([c[0] for c in crossings], dtype=np.int64)
        self.n = np.array([c[1] for c in crossings], dtype=np.int64)
        self.offset = np.concatenate([[0], np.cumsum(self.n)])
        self.total = int(self.offset[-1])

    def index(self, stamps: np.ndarray) -> np.ndarray:
        """Global sample numbers of ``stamps`` [ns] (-1 outside the published crossings)."""
        k = np.searchsorted(self.t0, stamps, side="right") - 1
        ok = k >= 0
        i = np.full(stamps.shape, -1, dtype=np.int64)
        local = np.round((stamps[ok] - self.t0[k[ok]]) / DT_NS).astype(np.int64)
        inside = (local >= 0) & (local < self.n[k[ok]])
        i[np.flatnonzero(ok)[inside]] = self.offset[k[ok][inside]] + local[inside]
        return i

    def holes(self, received: np.ndarray) -> list[tuple[int, int]]:
        """Maximal runs ``[first, last]`` of sample numbers missing from ``received``."""
        have = np.zeros(self.total, dtype=bool)
        have[received[received >= 0]] = True
        missing = np.flatnonzero(~have)
        if missing.size == 0:
            return []
        breaks = np.flatnonzero(np.diff(missing) > 1)
        starts = np.concatenate([[missing[0]], missing[breaks + 1]])
        ends = np.concatenate([missing[breaks], [missing[-1]]])
        return list(zip(starts.tolist(), ends.tolist(), strict=True))

    def crossing_of(self, sample: int) -> int:
        return int(np.searchsorted(self.offset, sample, side="right") - 1)


#: Where a reader's stream was at each wall time: (wall times [s], the last sample number taken).
Progress = tuple[np.ndarray, np.ndarray]


def recorder_samples(bags: list[Path], timeline: Timeline) -> tuple[list[np.ndarray], Progress]:
    """Sample numbers per axle in the recorder's bags (salvaged: a killed one has no footer),
    and its progress (each front-axle message's log time, the system clock at reception)."""
    from vbi_core.io.mcap_salvage import McapSalvage

    stamps: list[list[int]] = [[], []]
    log_ns: list[int] = []
    topics = {"/vbi/axle_front/imu": 0, "/vbi/axle_rear/imu": 1}
    for bag in bags:
        for mcap in bag.glob("*.mcap"):
            for topic, _, log_time, data in McapSalvage(mcap).messages():
                axle = topics.get(topic)
                if axle is not None:
                    stamps[axle].append(header_stamp_ns(data))
                    if axle == 0:
                        log_ns.append(log_time)
    idx = [timeline.index(np.array(s, dtype=np.int64)) for s in stamps]
    return idx, (np.array(log_ns, dtype=np.int64) * 1e-9, idx[0])


def echo_progress(logs: list[Path], timeline: Timeline) -> Progress:
    """The echo's progress: its ticks (wall time, last front-axle stamp taken)."""
    ticks = [
        (float(w), int(s))
        for log in logs
        for w, s in re.findall(r"^tick ([\d.]+) (\d+)$", log.read_text(), re.M)
    ]
    walls = np.array([w for w, _ in ticks])
    return walls, timeline.index(np.array([s for _, s in ticks], dtype=np.int64))


def published_between(progress: Progress, t0: float, t1: float) -> int | None:
    """Samples published between wall times ``t0`` and ``t1`` [s], as a reader alive meanwhile
    took them (None: its progress does not cover the interval)."""
    walls, idx = progress
    order = np.argsort(walls, kind="stable")
    walls, idx = walls[order], np.maximum.accumulate(np.where(idx >= 0, idx, -1)[order])
    before, after = np.searchsorted(walls, t0, side="right") - 1, np.searchsorted(walls, t1, side="right") - 1
    if before < 0 or after >= walls.size - 1 or walls[before] < t0 - 1.0:
        return None
    return int(idx[after] - idx[before])


def first_matched(log: Path | None) -> float | None:
    """The wall time [s] the echo's front-axle subscription matched its first writer (its log's
    ``matched 0`` line; None without one)."""
    found = re.search(r"^matched 0 ([\d.]+)$", log.read_text(errors="replace"), re.M) if log else None
    return float(found.group(1)) if found else None


def echo_samples(logs: list[Path], timeline: Timeline) -> list[np.ndarray]:
    """Sample numbers per axle the echo took (its runs; a killed one's last open run)."""
    out: list[list[np.ndarray]] = [[], []]
    for log in logs:
        open_runs: dict[int, tuple[int, int, int]] = {}
        lines = re.findall(r"^(run|open) (\d) (\d+) (\d+) (\d+)$", log.read_text(), re.M)
        for kind, axle, first, last, count in lines:
            run = (int(first), int(last), int(count))
            if kind == "open":
                open_runs[int(axle)] = run
                continue
            if open_runs.get(int(axle), (None,))[0] == run[0]:
                del open_runs[int(axle)]  # closed: this line has it whole
            out[int(axle)].append(_run_samples(run, timeline))
        for axle, run in open_runs.items():  # killed: the run it was taking, as of its last print
            out[axle].append(_run_samples(run, timeline))
    return [np.concatenate(a) if a else np.zeros(0, dtype=np.int64) for a in out]


def _run_samples(run: tuple[int, int, int], timeline: Timeline) -> np.ndarray:
    first, last, count = run
    a, b = timeline.index(np.array([first, last], dtype=np.int64))
    if a < 0 or b < 0 or b - a + 1 != count:  # a run reaching past the published crossings
        return np.zeros(0, dtype=np.int64)
    return np.arange(a, b + 1)


def sample_memory(
    pipe: Pipeline, t0: float, mem: list[tuple[float, dict[str, tuple[int, float]], tuple[int, float]]]
) -> None:
    """Every 5 s: each process's (pid, RSS [MB]) and the Fast DDS files in /dev/shm."""
    while True:
        pids = {n: p.pid for n, p in list(pipe.procs.items())}
        if pipe.sim is not None:
            pids["simulator"] = pipe.sim.pid
        mem.append((time.monotonic() - t0, {n: (pid, rss_mb(pid)) for n, pid in pids.items()}, shm_total()))
        time.sleep(5.0)


def _lost_per_crossing(timeline: Timeline, received: np.ndarray) -> np.ndarray:
    """Samples of each published crossing missing from ``received`` (sample numbers)."""
    have = np.zeros(timeline.total, dtype=bool)
    have[received[received >= 0]] = True
    return np.add.reduceat(~have, timeline.offset[:-1]) if timeline.total else np.zeros(0, dtype=np.int64)


def _busy() -> None:
    while True:
        pass


def report_kept(args: argparse.Namespace) -> None:
    """The report of a run kept with ``--keep`` (its ``run.json``, logs and bags)."""
    run = json.loads((args.report / "run.json").read_text())
    pipe = Pipeline({}, args.report)
    pipe.logs = {k: [Path(p) for p in v] for k, v in run["logs"].items()}
    pipe.bags, pipe.dead_held = [Path(b) for b in run["bags"]], run["dead_held"]
    for k, v in run["args"].items():
        setattr(args, k, v)
    mem = [
        (t, {n: (int(p), r) for n, (p, r) in rss.items()}, (int(sh[0]), sh[1])) for t, rss, sh in run["mem"]
    ]
    (f0, b0), (f1, b1), left = run["shm"]
    estimates = {int(k): (int(v[0]), float(v[1])) for k, v in run["estimates"].items()}
    report(args, pipe, run["kills"], mem, estimates, run["wall"], ((f0, b0), (f1, b1), left))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=30.0, help="driving time [min]")
    ap.add_argument("--period", type=float, default=5.0, help="each reader is killed once per period [min]")
    ap.add_argument("--load", action="store_true", help="keep one core busy meanwhile")
    ap.add_argument("--keep", type=Path, help="work in this directory and keep it (logs, bags, run.json)")
    ap.add_argument("--report", type=Path, metavar="DIR", help="only report the run kept in DIR")
    args = ap.parse_args()
    if args.report is not None:
        report_kept(args)
        return
    import multiprocessing

    busy = multiprocessing.Process(target=_busy, daemon=True) if args.load else None
    if busy is not None:
        busy.start()
    with tempfile.TemporaryDirectory() as tmp, reserved_domain() as domain:
        work = Path(tmp) if args.keep is None else args.keep
        work.mkdir(parents=True, exist_ok=True)
        env = graph_env(domain, work)
        shm0 = shm_total()
        watch = Estimates(env)
        pipe = Pipeline(env, work)
        kills: list[dict[str, Any]] = []
        mem: list[tuple[float, dict[str, tuple[int, float]], tuple[int, float]]] = []
        try:
            for name in VICTIMS:
                pipe.start(name)
            pipe.start_simulator()
            t0 = time.monotonic()
            sampler = threading.Thread(target=sample_memory, args=(pipe, t0, mem), daemon=True)
            sampler.start()
            step = args.period * 60.0 / len(VICTIMS)
            next_kill, k = t0 + step, 0
            while time.monotonic() - t0 < args.minutes * 60.0 - 20.0:
                if time.monotonic() >= next_kill:
                    kill = pipe.kill(VICTIMS[k % len(VICTIMS)])
                    kills.append({**kill, "at": kill["kill"] - time.time() + time.monotonic() - t0})
                    k += 1
                    next_kill += step
                time.sleep(0.2)
            while time.monotonic() - t0 < args.minutes * 60.0:
                time.sleep(0.2)
        finally:
            pipe.stop()
            watch.close()
            if busy is not None:
                busy.terminate()
        wall = time.monotonic() - t0
        left = [p for p in pipe.dead_held if Path(p).exists()]
        shm1 = shm_total()
        if args.keep is not None:
            run = {
                "args": {"minutes": args.minutes, "period": args.period, "load": args.load},
                "logs": {k: [str(p) for p in v] for k, v in pipe.logs.items()},
                "bags": [str(b) for b in pipe.bags],
                "dead_held": pipe.dead_held,
                "kills": kills,
                "mem": list(mem),
                "estimates": dict(watch.got),
                "wall": wall,
                "shm": [shm0, shm1, left],
            }
            (work / "run.json").write_text(json.dumps(run))
        report(args, pipe, kills, list(mem), dict(watch.got), wall, (shm0, shm1, left))


def report(
    args: argparse.Namespace,
    pipe: Pipeline,
    kills: list[dict[str, Any]],
    mem: list[tuple[float, dict[str, tuple[int, float]], tuple[int, float]]],
    estimates: dict[int, tuple[int, float]],
    wall: float,
    shm: tuple[tuple[int, float], tuple[int, float], list[str]],
) -> None:
    crossings = crossings_published(pipe.sim_log)
    timeline = Timeline(crossings)
    recorded, recorder_progress = recorder_samples(pipe.bags, timeline)
    streams = {"recorder": recorded, "echo": echo_samples(pipe.logs["echo"], timeline)}
    # what a victim could not receive, as the other stream saw it
    witness = {"recorder": echo_progress(pipe.logs["echo"], timeline), "echo": recorder_progress}
    witness["identifier"] = recorder_progress
    print(
        f"\n{args.minutes:g} min at real time ({wall:.0f} s), a kill every {args.period * 60 / 3:.0f} s "
        f"({'one core busy' if args.load else 'no load of its own'}); {len(crossings)} crossings published "
        f"whole, {timeline.total} samples per axle\n"
    )
    # per crossing: the samples each reader lost (front / rear), and the kill in it
    lost = {name: [_lost_per_crossing(timeline, axle) for axle in axles] for name, axles in streams.items()}
    holes = {name: max(len(timeline.holes(axle)) for axle in axles) for name, axles in streams.items()}
    print(
        "| # | victim | at [s] | in crossing | its publish calls stalled | down [s] | published while down "
        "(kill to ready) | its loss in that crossing and the next (front / rear) | loss − published while down "
        "[s of data] | echo: kill to its writers matched [s] | loss − published until matched [s of data] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    echo_logs = iter(pipe.logs["echo"][1:])  # the incarnation each echo kill started
    for i, kill in enumerate(kills):
        victim, k = kill["victim"], kill["crossing"] - 1
        own, extra, until, past = "identified: below", "", "", ""
        missed = published_between(witness[victim], kill["kill"], kill["ready"])
        matched = first_matched(next(echo_logs, None)) if victim == "echo" else None
        if victim in lost and k < len(crossings):
            got = [int(axle[k : k + 2].sum()) for axle in lost[victim]]
            own = " / ".join(map(str, got))
            extra = "" if missed is None else f"{(max(got) - missed) / RATE:+.2f}"
            if matched is not None:
                until = f"{matched - kill['kill']:.2f}"
                unmatched = published_between(witness[victim], kill["kill"], matched)
                past = "" if unmatched is None else f"{(max(got) - unmatched) / RATE:+.2f}"
        stalled = crossings[k][3] if k < len(crossings) else "—"
        print(
            f"| {i + 1} | {victim} | {kill['at']:.0f} | {k + 1} | {stalled} | {kill['down']:.2f} | "
            f"{'?' if missed is None else missed} | {own} | {extra} | {until} | {past} |"
        )
    print()
    killed = {(k["victim"], c) for k in kills for c in (k["crossing"], k["crossing"] + 1)}
    print(
        "| reader | kills | holes | samples lost front / rear | of them in crossings without its kill (crossings) |"
    )
    print("|---|---|---|---|---|")
    for name, by_axle in lost.items():
        n_kills = sum(k["victim"] == name for k in kills)
        other = [
            i + 1
            for i in range(len(crossings))
            if by_axle[0][i] + by_axle[1][i] and (name, i + 1) not in killed
        ]
        beyond = [int(sum(p[i - 1] for i in other)) for p in by_axle]
        print(
            f"| {name} | {n_kills} | {holes[name]} | {int(by_axle[0].sum())} / {int(by_axle[1].sum())} | "
            f"{beyond[0]} / {beyond[1]} ({', '.join(map(str, other)) or 'none'}) |"
        )
    print()
    # the identifier: every crossing ok but the ones its kills cut
    ident_kills = [k for k in kills if k["victim"] == "identifier"]
    # each estimate is the crossing's whose data hold its start (a crossing split by the
    # identifier, e.g. closed when the streams stopped for 3 s, has several): ok if one is
    per: list[list[int]] = [[] for _ in crossings]
    for start, (status, _) in estimates.items():
        k = int(np.searchsorted(timeline.t0, start + 1_000_000, side="right")) - 1  # float stamps: ±240 ns
        if 0 <= k < len(crossings) and start <= timeline.t0[k] + round(timeline.n[k] * DT_NS):
            per[k].append(status)
    statuses = [min(got) if got else None for got in per]  # 0 (ok) is the least
    split = [i + 1 for i, got in enumerate(per) if len(got) > 1]
    names = {0: "ok", 1: "low_confidence", 2: "rejected", 3: "model_mismatch", None: "none"}
    counts = {names[s]: statuses.count(s) for s in set(statuses)}
    xi = np.array([v for s, v in estimates.values() if s == 0])
    not_ok = [i + 1 for i, st in enumerate(statuses) if st != 0]
    cut = sorted({k["crossing"] for k in ident_kills})
    print(
        f"identifier: killed in crossings {cut}; crossings {counts}; not ok: {not_ok} "
        f"({'exactly the ones its kills cut' if not_ok == cut else 'NOT only the ones its kills cut'}); "
        f"with more than one estimate: {split}"
    )
    if xi.size:
        print(
            f"  ξ of the ok ones: mean {100 * xi.mean():.3f} %, max |ξ − 3 %| {100 * np.abs(xi - 0.03).max():.3f} %"
        )
    paces = np.array([c[2] for c in crossings])
    killed_in = {k["crossing"] for k in kills}
    for label, sel in (("with a kill", True), ("without", False)):
        pick = np.array([(i + 1 in killed_in) == sel for i in range(len(crossings))], dtype=bool)
        if pick.any():
            stalls = sum(c[3] for c, p in zip(crossings, pick, strict=True) if p)
            print(
                f"simulator, {int(pick.sum())} crossings {label}: publish time / data median "
                f"{np.median(paces[pick]):.3f}, max {paces[pick].max():.3f}, over 1.1: "
                f"{int((paces[pick] > 1.1).sum())}; publish calls stalled over 1.5 s: {stalls}"
            )
    print()
    nodes = (*VICTIMS, "simulator")
    print("| t [s] | " + " | ".join(f"{node} RSS [MB]" for node in nodes) + " | /dev/shm files, MB |")
    print("|---|---|---|---|---|---|")
    every = max(1, len(mem) // 12)
    for t, rss, (files, mb) in mem[::every] + mem[-1:]:
        cells = " | ".join(f"{rss[node][1]:.0f}" if node in rss else "" for node in nodes)
        print(f"| {t:.0f} | {cells} | {files}, {mb:.1f} |")
    for node in nodes:  # each process's RSS: its first and last sample, the slope over its second half
        lives: dict[int, list[tuple[float, float]]] = {}
        for t, rss, _ in mem:
            if node in rss and np.isfinite(rss[node][1]):
                lives.setdefault(rss[node][0], []).append((t, rss[node][1]))
        parts = []
        for pts in lives.values():
            ts, ms = np.array(pts).T
            half = ts >= ts[0] + 0.5 * (ts[-1] - ts[0])
            slope = np.polyfit(ts[half], ms[half], 1)[0] * 600 if half.sum() > 2 else float("nan")
            parts.append(f"{ms[0]:.0f} → {ms[-1]:.0f} ({slope:+.1f} MB / 10 min)")
        print(f"{node} RSS per process, first → last sample (slope over its second half): {'; '.join(parts)}")
    (f0, b0), (f1, b1), left = shm
    print(
        f"/dev/shm (machine-wide): {f0} files {b0:.1f} MB before → {f1} files {b1:.1f} MB after; "
        f"of the {len(pipe.dead_held)} files the killed processes held, {len(left)} are left"
    )


if __name__ == "__main__":
    main()

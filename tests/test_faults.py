"""Faults of the live pipeline: nodes killed, stopped or fed bad data keep the record whole and
never identify an incomplete crossing as if it were complete."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rclpy  # a hard dependency: a broken install fails here, never skips
from corpus.bags import dropped_samples, nan_values, shifted, write_bag
from rosutil import reap, spawn, spawn_script, wait_for_line

from vbi_core import simulate_crossing
from vbi_core.io.drive import drive_messages
from vbi_core.io.messages import decode_imu, typestore
from vbi_core.pipeline.config import PipelineConfig
from vbi_ros.qos import SENSOR_QOS

SETTINGS: dict[str, Any] = {"approach": 15.0, "bridge.preset": "25m", "speed": 25.0}
DT_NS = 1e9 / 8192
#: How long a test waits for an event (a node listening, a drive reaching the bridge or its
#: end) before it fails [s]: a safety net, never a pace; at a load of 30 on 2 cores a drive's
#: start and crossing took over 60 s.
WAIT_S = 180.0


def _bag(path: Path) -> dict[str, list[bytes]]:
    from rosbags.highlevel import AnyReader

    out: dict[str, list[bytes]] = {}
    with AnyReader([path], default_typestore=typestore()) as r:
        for c, _, d in r.messages():
            out.setdefault(c.topic, []).append(bytes(d))
    return out


def _estimates(path: Path) -> list[Any]:
    from rosbags.highlevel import AnyReader

    with AnyReader([path], default_typestore=typestore()) as r:
        conns = [c for c in r.connections if c.topic == "/vbi/damping_estimate"]
        return [r.deserialize(d, c.msgtype) for c, _, d in r.messages(connections=conns)]


def _stop_recorder_mid_stream(
    ros_env: dict[str, str], tmp_path: Path, stop: Callable[[subprocess.Popen[bytes]], int | None]
) -> tuple[Path, int | None]:
    """Record a 3.7 s drive, stop the recorder with ``stop`` once the front axle is on the bridge
    (2.4 s into it); (bag, its exit code). The drive starts once the recorder listens and has
    matched (the simulator waits for it, however long its start takes)."""
    bag = tmp_path / "bag"
    rec = spawn("vbi_tools.recorder", {"bag": str(bag)}, ros_env, tmp_path / "rec.log")
    sim = None
    try:
        assert wait_for_line(tmp_path / "rec.log", "recording", WAIT_S), (tmp_path / "rec.log").read_text()
        params = {**SETTINGS, "approach": 60.0, "real_time_factor": 1.0, "exit_when_done": True}
        sim = spawn(
            "vbi_sim_node.node",
            {**params, "subscribers": 1, "startup_wait": 60.0},
            ros_env,
            tmp_path / "sim.log",
        )
        assert wait_for_line(tmp_path / "sim.log", r"front axle on the bridge", timeout=WAIT_S)
        rc = stop(rec)  # mid-stream: 2.4 s of the drive's 3.7 s are out
    finally:
        reap(rec, sim)
    return bag, rc


def _kill(p: subprocess.Popen[bytes]) -> int | None:
    p.kill()
    return p.wait(timeout=10)


def _interrupt(sig: signal.Signals) -> Callable[[subprocess.Popen[bytes]], int | None]:
    def stop(p: subprocess.Popen[bytes]) -> int | None:
        p.send_signal(sig)
        return p.wait(timeout=30)

    return stop


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_recorder_stopped_mid_stream_leaves_a_valid_bag_with_every_message_received(
    ros_env: dict[str, str], tmp_path: Path, sig: signal.Signals
) -> None:
    rec_log = tmp_path / "rec.log"
    bag, rc = _stop_recorder_mid_stream(ros_env, tmp_path, _interrupt(sig))
    assert rc == 0, rec_log.read_text()
    written = int(wait_for_line(rec_log, r"bag closed: .* \((\d+) messages\)", timeout=1).group(1))  # type: ignore[union-attr]
    topics = _bag(bag)  # opens: the bag was closed properly
    assert sum(len(v) for v in topics.values()) == written
    front = decode_imu(topics["/vbi/axle_front/imu"])[0]
    rear = decode_imu(topics["/vbi/axle_rear/imu"])[0]
    assert front.size > 4000  # half a second or more was streamed
    # a gap-free run of samples from the first published one: nothing received was dropped
    assert front[0] == 0
    assert np.all(np.abs(np.diff(front) - DT_NS) <= 1)
    assert np.all(np.abs(np.diff(rear) - DT_NS) <= 1)
    # the recorder drained what its readers held up to the point both axles had reached
    assert front.size == rear.size


def test_recorder_killed_mid_stream_leaves_a_bag_readable_up_to_its_last_chunk(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    """SIGKILL: no footer, no metadata.yaml; the chunks written so far are salvaged."""
    from vbi_core.io.mcap_salvage import McapSalvage
    from vbi_core.pipeline.offline import identify_bag

    bag, _ = _stop_recorder_mid_stream(ros_env, tmp_path, _kill)
    (mcap,) = bag.glob("*.mcap")
    salvage = McapSalvage(mcap)
    front = decode_imu([d for t, _, _, d in salvage.messages() if t == "/vbi/axle_front/imu"])[0]
    assert salvage.truncated
    assert front.size > 4000  # 1 MB chunks: all but the last ~0.1 s of data
    assert front[0] == 0
    assert np.all(np.abs(np.diff(front) - DT_NS) <= 1)  # gap-free up to the damage
    results = identify_bag(bag, PipelineConfig.from_file(None, {**SETTINGS, "approach": 60.0}))
    assert "was not closed (its recorder was killed?)" in results[-1][1].reason
    assert all(e.status == "rejected" for _, e in results)  # the crossing itself was cut short


#: The benchmarks' crossing (benchmarks/fault_pipeline.py, soak_pipeline.py): the 35 m bridge at
#: 10 m/s, 5.7 s of data (15 m approach, 3 m wheelbase, 4 m run-out).
SLOW: dict[str, Any] = {**SETTINGS, "bridge.preset": "35m", "speed": 10.0}
#: The fault tests' crossing: every step waits for an event, none for the crossing's length, so
#: a short drive that has a bridge to kill on: the 25 m bridge at 25 m/s, 1.9 s of data.
DRIVE: dict[str, Any] = SETTINGS
#: A reliable reader of both axle streams besides the pipeline's: it says when it listens and
#: how many samples of each axle it has taken, twice a second.
ECHO = """
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from sensor_msgs.msg import Imu
from vbi_ros.qos import SENSOR_QOS
rclpy.init()
node = rclpy.create_node("echo", namespace="/vbi")
got = [0, 0]
def counter(i):
    def count(_):
        got[i] += 1
    return count
node.create_subscription(Imu, "axle_front/imu", counter(0), SENSOR_QOS, raw=True)
node.create_subscription(Imu, "axle_rear/imu", counter(1), SENSOR_QOS, raw=True)
print("listening", flush=True)
ex = EventsExecutor()
ex.add_node(node)
try:
    while True:
        ex.spin_once(timeout_sec=0.5)
        print("received", *got, flush=True)
except (KeyboardInterrupt, ExternalShutdownException):  # SIGINT: leave nothing behind
    pass
finally:
    node.destroy_node()
    rclpy.try_shutdown()
"""


def _text(log: Path) -> str:
    return log.read_text(errors="replace")


def _drive(ros_env: dict[str, str], log: Path, *, subscribers: int, start_stamp: float = 0.0) -> Any:
    """One crossing of :data:`DRIVE` at real time, once ``subscribers`` readers of each axle
    stream have matched (the simulator waits for them)."""
    params = {**DRIVE, "crossings": 1, "real_time_factor": 1.0, "exit_when_done": True}
    params.update(startup_wait=60.0, subscribers=subscribers, start_stamp=start_stamp)
    return spawn("vbi_sim_node.node", params, ros_env, log)


def _paced(log: Path) -> tuple[int, float, float, float, int]:
    """(samples per axle, wall time [s], data time [s], time held in publish calls over 0.1 s
    [s], publish calls that stalled over 1.5 s) of the simulator's crossing, from its log."""
    out = r"out: (\d+) samples in ([\d.]+) s for ([\d.]+) s of data .*held ([\d.]+) s, (\d+) stalled"
    m = wait_for_line(log, out, 1)
    assert m is not None, log.read_text()
    pub = wait_for_line(log, r"published (\d+) samples per axle", 1)
    assert pub is not None, log.read_text()
    assert int(pub.group(1)) == int(m.group(1)), log.read_text()
    return int(m.group(1)), float(m.group(2)), float(m.group(3)), float(m.group(4)), int(m.group(5))


#: The most publish calls of a crossing that may stall over 1.5 s. A reader killed holding its
#: Fast DDS shared-memory port's mutex stalled every call (2 x 1 s, the mutex's timeout) until
#: its lease ran out: 12 or more, 25-130 s. On UDPv4, at loads of 18-34 on 2 cores, at most 2
#: calls of a crossing stalled (1.6-6.2 s each; 63 crossings of benchmarks/soak_pipeline.py, 17
#: with a kill: 10 stalls there, 17 in the 46 without).
STALLS_MAX = 4


def _kept_pace(log: Path) -> int:
    """The simulator's crossing went out, never held by a dead reader (:data:`STALLS_MAX`), in
    less than ten times the data's duration (a busy machine slows the whole pace: 0.14x here with
    30 jobs on 2 cores); the pace itself is measured by ``benchmarks/fault_pipeline.py``.
    Returns the samples per axle it published."""
    n, wall, data, _, stalls = _paced(log)
    assert stalls <= STALLS_MAX, log.read_text()
    assert wall < 10.0 * data, log.read_text()
    return n


def _shm_owned(pid: int) -> list[Path]:
    """The shared-memory segments (and their lock files) that process ``pid`` owns: it holds
    their ``_el`` lock file open."""
    from vbi_ros.shm import SHM_DIR

    locks = {os.readlink(fd) for fd in Path(f"/proc/{pid}/fd").iterdir() if str(SHM_DIR) in os.readlink(fd)}
    owned = [Path(lock) for lock in sorted(locks) if lock.endswith("_el")]
    return [p for lock in owned for p in (lock, lock.with_name(lock.name.removesuffix("_el")))]


def test_a_killed_identifier_neither_stalls_the_streams_nor_leaves_shared_memory_and_its_restart_hears(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    """The identifier is SIGKILLed with the front axle on the bridge and restarted at once. The
    simulator keeps its pace, the recorder keeps every sample, the restart removes the shared
    memory the dead process left, and the restarted identifier identifies the next complete
    crossing (a second drive, started once it listens); what it got of the first is rejected."""
    bag = tmp_path / "bag"
    rec = spawn("vbi_tools.recorder", {"bag": str(bag)}, ros_env, tmp_path / "rec.log")
    first = spawn("vbi_identify_node.node", DRIVE, ros_env, tmp_path / "ident1.log")
    second = sim1 = sim2 = None
    try:
        assert wait_for_line(tmp_path / "rec.log", "recording", WAIT_S)
        assert wait_for_line(tmp_path / "ident1.log", "watching", WAIT_S)
        sim1 = _drive(ros_env, tmp_path / "sim1.log", subscribers=2)
        assert wait_for_line(tmp_path / "sim1.log", "front axle on the bridge", WAIT_S), (
            tmp_path / "sim1.log"
        ).read_text()
        left = _shm_owned(first.pid)
        assert left  # with LOCALHOST discovery rmw_fastrtps gives every participant a segment
        first.kill()
        first.wait(timeout=10)
        second = spawn("vbi_identify_node.node", DRIVE, ros_env, tmp_path / "ident2.log")
        assert sim1.wait(timeout=WAIT_S) == 0, (tmp_path / "sim1.log").read_text()
        published = _kept_pace(tmp_path / "sim1.log")
        assert wait_for_line(tmp_path / "ident2.log", "watching", WAIT_S), _text(tmp_path / "ident2.log")
        assert not [p for p in left if p.exists()]  # removed before the restarted one's participant
        # the next drive starts once the recorder and the restarted identifier have matched
        sim2 = _drive(ros_env, tmp_path / "sim2.log", subscribers=2, start_stamp=100.0)
        assert sim2.wait(timeout=WAIT_S) == 0, (tmp_path / "sim2.log").read_text()
        published += _kept_pace(tmp_path / "sim2.log")
        ok = r"crossing \d+: ok, xi = ([\d.]+) %"
        found = wait_for_line(tmp_path / "ident2.log", ok, WAIT_S)
        assert found is not None, (tmp_path / "ident2.log").read_text()
        rec.send_signal(signal.SIGINT)
        second.send_signal(signal.SIGINT)
        assert rec.wait(timeout=30) == 0
        assert second.wait(timeout=30) == 0
    finally:
        reap(rec, first, second, sim1, sim2)
    results = re.findall(r"crossing \S+: (\w+), xi = ([\d.na]+) %(.*)", (tmp_path / "ident2.log").read_text())
    # what the restarted identifier got of the first drive (if anything) is rejected, never `ok`
    assert [status for status, _, _ in results[:-1]] == ["rejected"] * (len(results) - 1), results
    assert results[-1][0] == "ok"
    assert float(results[-1][1]) == pytest.approx(3.0, abs=0.05)
    # the recorder kept recording through the identifier's crash: every published sample
    topics = _bag(bag)
    assert len(topics["/vbi/axle_front/imu"]) == len(topics["/vbi/axle_rear/imu"]) == published


@pytest.mark.parametrize("victim", ["recorder", "subscriber"])
def test_a_reader_killed_mid_crossing_neither_stalls_the_streams_nor_costs_the_others_a_sample(
    ros_env: dict[str, str], tmp_path: Path, victim: str
) -> None:
    """The recorder or a third reliable subscriber of the axle streams is SIGKILLed with the
    front axle on the bridge: the simulator keeps its pace, the identifier identifies the
    crossing `ok` and the surviving reader has every sample."""
    bag = tmp_path / "bag"
    rec = spawn("vbi_tools.recorder", {"bag": str(bag)}, ros_env, tmp_path / "rec.log")
    ident = spawn("vbi_identify_node.node", DRIVE, ros_env, tmp_path / "ident.log")
    echo = spawn_script(ECHO, ros_env, tmp_path / "echo.log")
    sim = None
    try:
        for log, line in (("rec.log", "recording"), ("ident.log", "watching"), ("echo.log", "listening")):
            assert wait_for_line(tmp_path / log, line, WAIT_S), (tmp_path / log).read_text()
        sim = _drive(ros_env, tmp_path / "sim.log", subscribers=3)
        assert wait_for_line(tmp_path / "sim.log", "front axle on the bridge", WAIT_S), (
            tmp_path / "sim.log"
        ).read_text()
        killed = rec if victim == "recorder" else echo
        killed.kill()
        killed.wait(timeout=10)
        assert sim.wait(timeout=WAIT_S) == 0, (tmp_path / "sim.log").read_text()
        published = _kept_pace(tmp_path / "sim.log")
        found = wait_for_line(tmp_path / "ident.log", r"crossing \d+: (\w+), xi = ([\d.na]+) %", WAIT_S)
        assert found is not None, (tmp_path / "ident.log").read_text()
        assert found.group(1) == "ok", (tmp_path / "ident.log").read_text()  # a sample missing: rejected
        assert float(found.group(2)) == pytest.approx(3.0, abs=0.05)
        if victim == "recorder":
            got = wait_for_line(tmp_path / "echo.log", rf"received {published} {published}\n", 30)
            assert got is not None, (tmp_path / "echo.log").read_text()[-300:]
        else:
            rec.send_signal(signal.SIGINT)
            assert rec.wait(timeout=30) == 0
            topics = _bag(bag)
            assert len(topics["/vbi/axle_front/imu"]) == len(topics["/vbi/axle_rear/imu"]) == published
    finally:
        reap(rec, ident, echo, sim)


@pytest.fixture
def full_disk(tmp_path: Path) -> Iterator[Path]:
    """A 3 MB file system (tmpfs): a disk that fills during one drive. Mounting needs root."""
    disk = tmp_path / "disk"
    disk.mkdir()
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(disk)], capture_output=True, text=True
    )
    if mounted.returncode != 0:
        pytest.skip(f"a small file system needs root to mount: {mounted.stderr.strip()}")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


def test_a_stream_stalled_mid_crossing_with_its_publisher_alive_stays_one_crossing(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    """The simulator is stopped (SIGSTOP) with the front axle on the bridge until the identifier
    says the streams are quiet while their publisher is still there, then continued: the crossing
    is identified whole and `ok`. (Closed after 3 s of quiet, as before, a writer held up by a
    busy machine split it into two rejected passes: the fault tests at load 9-12.)"""
    ident = spawn("vbi_identify_node.node", DRIVE, ros_env, tmp_path / "ident.log")
    sim = None
    try:
        assert wait_for_line(tmp_path / "ident.log", "watching", WAIT_S), _text(tmp_path / "ident.log")
        sim = _drive(ros_env, tmp_path / "sim.log", subscribers=1)
        assert wait_for_line(tmp_path / "sim.log", "front axle on the bridge", WAIT_S), _text(
            tmp_path / "sim.log"
        )
        sim.send_signal(signal.SIGSTOP)
        try:
            stalled = wait_for_line(tmp_path / "ident.log", "publisher is still there", WAIT_S)
            assert stalled, _text(tmp_path / "ident.log")
        finally:
            sim.send_signal(signal.SIGCONT)
        assert wait_for_line(tmp_path / "ident.log", "streams resumed", WAIT_S), _text(tmp_path / "ident.log")
        assert sim.wait(timeout=WAIT_S) == 0, _text(tmp_path / "sim.log")
        found = wait_for_line(tmp_path / "ident.log", r"crossing \d+: (\w+), xi = ([\d.na]+) %", WAIT_S)
        assert found is not None, _text(tmp_path / "ident.log")
        assert found.group(1) == "ok", _text(tmp_path / "ident.log")
        assert float(found.group(2)) == pytest.approx(3.0, abs=0.05)
        ident.send_signal(signal.SIGINT)
        assert ident.wait(timeout=30) == 0
    finally:
        reap(ident, sim)


def test_the_recorder_on_a_full_disk_says_so_stops_at_the_first_interrupt_and_keeps_a_salvageable_bag(
    ros_env: dict[str, str], tmp_path: Path, full_disk: Path
) -> None:
    from vbi_core.io.mcap_salvage import McapSalvage

    log = tmp_path / "rec.log"
    rec = spawn("vbi_tools.recorder", {"bag": str(full_disk / "bag"), "compression": "none"}, ros_env, log)
    sim = None
    try:
        assert wait_for_line(log, "recording", 60)
        params = {**SETTINGS, "real_time_factor": 0.0, "exit_when_done": True}
        sim = spawn("vbi_sim_node.node", params, ros_env, tmp_path / "sim.log")
        assert wait_for_line(log, r"failed: the disk is full .*recording stopped", 120), _text(log)
        assert sim.wait(timeout=120) == 0
        rec.send_signal(signal.SIGINT)
        assert rec.wait(timeout=10) == 1, _text(log)  # the first Ctrl-C; 1: the bag is not whole
    finally:
        reap(rec, sim)
    text = _text(log)
    assert "Traceback" not in text
    assert re.search(r"bag .* could not be closed: the disk is full", text), text
    (mcap,) = (full_disk / "bag").glob("*.mcap")
    salvage = McapSalvage(mcap)
    front = decode_imu([d for t, _, _, d in salvage.messages() if t == "/vbi/axle_front/imu"])[0]
    assert salvage.truncated
    assert front.size > 1000  # what was written before the disk filled
    assert np.all(np.abs(np.diff(front) - DT_NS) <= 1)  # gap-free up to the damage


def test_live_identifier_rejects_damaged_crossings_and_goes_on(context: Any, tmp_path: Path) -> None:
    """A burst that lost samples, then NaN values, then an intact crossing, played into the live
    identifier and the recorder: two rejections with reasons, one estimate, the bag holds all."""
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter

    from vbi_identify_node.node import IdentifyNode
    from vbi_tools.player import PlayerNode
    from vbi_tools.recorder import RecorderNode

    cfg = PipelineConfig.from_file(None, SETTINGS)
    good = drive_messages(simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start)
    period = int(good.stamps_ns[-1] - good.stamps_ns[0]) + 1_000_000_000
    drives = [dropped_samples(good, cfg), nan_values(shifted(good, period), cfg), shifted(good, 2 * period)]
    src = write_bag(tmp_path / "src", drives, cfg)
    ident = IdentifyNode(
        context=context, parameter_overrides=[Parameter(k, value=v) for k, v in SETTINGS.items()]
    )
    rec = RecorderNode(context=context, parameter_overrides=[Parameter("bag", value=str(tmp_path / "out"))])
    player = PlayerNode(
        context=context, parameter_overrides=[Parameter("bag", value=str(src)), Parameter("rate", value=0.5)]
    )
    ex = EventsExecutor(context=context)
    for n in (ident, rec, player):
        ex.add_node(n)
    end = time.monotonic() + 90
    while time.monotonic() < end and len(ident.estimates) < 3:
        ex.spin_once(timeout_sec=0.05)
    for _ in range(20):
        ex.spin_once(timeout_sec=0.02)
    rec.close()
    for n in (player, rec, ident):
        n.destroy_node()
    statuses = [(e.status, e.reason) for _, e in ident.estimates]
    assert [s for s, _ in statuses] == ["rejected", "rejected", "ok"], (
        statuses,
        ident.received,
        player.published,
        os.environ.get("ROS_DOMAIN_ID"),
    )
    assert "7 front-axle sample(s) missing" in statuses[0][1]
    assert "3 non-finite front-axle acceleration value(s)" in statuses[1][1]
    assert ident.estimates[2][1].damping_refined == pytest.approx(0.03, abs=3e-4)
    recorded = _bag(tmp_path / "out")
    source = _bag(src)
    for topic in ("/vbi/axle_front/imu", "/vbi/axle_rear/imu", "/vbi/odom"):
        assert len(recorded[topic]) == len(source[topic]), topic


@pytest.mark.parametrize(
    ("module", "param", "message"),
    [
        ("vbi_sim_node.node", "speed:=500.0", "Parameter speed out of range Min: 0.1, Max: 100.0"),
        ("vbi_identify_node.node", "bridge.preset:=20m", "bridge.preset must be one of '15m', '25m', '35m'"),
        ("vbi_identify_node.node", "speed:=fast", "expecting type 'DOUBLE'"),
        ("vbi_sim_node.node", "speed:=0.1 approach:=10000.0", "the simulation needs about"),
        ("vbi_tools.player", "bag:=/nonexistent/bag", "cannot open bag '/nonexistent/bag'"),
    ],
)
def test_a_node_started_with_a_bad_parameter_exits_2_naming_it(
    ros_env: dict[str, str], tmp_path: Path, module: str, param: str, message: str
) -> None:
    _exits_2_naming(module, param.split(), ros_env, message)


def _exits_2_naming(module: str, params: list[str], ros_env: dict[str, str], message: str) -> None:
    """``python -m module --ros-args -p …`` exits 2 at start-up with ``message``, no traceback."""
    import sys

    res = subprocess.run(
        [sys.executable, "-m", module, "--ros-args", *(a for p in params for a in ("-p", p))],
        env={**os.environ, **ros_env},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2, res.stderr
    assert message in res.stderr
    assert "Traceback" not in res.stderr


def _odom_bag(path: Path, *, t0_ns: int, n: int, dt_ns: int) -> None:
    """A small bag: ``n`` odometry messages on /vbi/odom every ``dt_ns`` from ``t0_ns`` on."""
    from vbi_core.io.bag_writer import BagRecorder
    from vbi_core.io.messages import ODOM_TYPE, encode_odometry

    with BagRecorder(path) as rec:
        rec.add_topic("/vbi/odom", ODOM_TYPE)
        for i in range(n):
            rec.write("/vbi/odom", t0_ns + i * dt_ns, encode_odometry(t0_ns + i * dt_ns, 0.1 * i, 20.0))


@pytest.mark.parametrize(
    ("param", "message"),
    [
        # rosbags' messages(connections=[]) means every connection: it once played nothing of
        # the filter and failed in the publishing thread (KeyError, exit 0)
        (
            "topics:=[/vbi/axle_front/imu]",
            "topics ['/vbi/axle_front/imu'] match none of the bag's topics ['/vbi/odom']",
        ),
        # once silently played nothing (exit 0)
        ("start_offset:=2.5", "start_offset 2.5 s is past the end of the bag (it lasts 0.99 s)"),
    ],
    ids=["topic-filter-matching-nothing", "start-offset-past-the-end"],
)
def test_the_player_refuses_to_start_when_it_would_play_nothing(
    ros_env: dict[str, str], tmp_path: Path, param: str, message: str
) -> None:
    bag = tmp_path / "bag"
    _odom_bag(bag, t0_ns=1_800_000_000 * 10**9, n=100, dt_ns=10**7)
    _exits_2_naming("vbi_tools.player", [f"bag:={bag}", param], ros_env, message)


def test_discovery_stays_on_localhost_unless_configured(monkeypatch: pytest.MonkeyPatch) -> None:
    from vbi_ros.entry import localhost_by_default

    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)
    localhost_by_default()
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    localhost_by_default()
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"


def test_a_burst_beyond_the_identifiers_queue_is_detected_and_never_identified(context: Any) -> None:
    """The simulator publishes a 2.75 s crossing as fast as it can while the identifier's executor
    is stalled. Its Imu queues hold the QoS depth of 16384 samples (2 s; the bringup's Fast DDS
    profiles lift the default cap of 5000), the rest never arrives; once the streams stop, the open
    crossing is closed. It must come out rejected, saying what is missing."""
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter

    from vbi_identify_node.node import IdentifyNode
    from vbi_sim_node.node import SimNode

    burst = {**SETTINGS, "speed": 16.0, "crossings": 1, "run_out": 1.0}
    ident = IdentifyNode(
        context=context, parameter_overrides=[Parameter(k, value=v) for k, v in burst.items()]
    )
    sim = SimNode(
        context=context,
        parameter_overrides=[
            Parameter(k, value=v) for k, v in {**burst, "real_time_factor": 0.0, "startup_wait": 10.0}.items()
        ],
    )
    ex_sim, ex_ident = EventsExecutor(context=context), EventsExecutor(context=context)
    ex_sim.add_node(sim)
    ex_ident.add_node(ident)
    end = time.monotonic() + 180  # ends when the simulator is done: seconds on an idle machine
    while time.monotonic() < end and not sim.done.is_set():  # the identifier is not served
        ex_sim.spin_once(timeout_sec=0.05)
    published = sim.published
    sim.stop()
    ex_sim.shutdown()  # the executor let go of the node: its publishers go with it
    sim.destroy_node()  # no publisher of the streams left: the open crossing is closed after 3 s
    end = time.monotonic() + 30
    while time.monotonic() < end and not ident.estimates:
        ex_ident.spin_once(timeout_sec=0.05)
    for _ in range(10):
        ex_ident.spin_once(timeout_sec=0.02)
    received = list(ident.received)
    ident.destroy_node()
    assert published == 22529  # (15 + 25 + 3 + 1) m / 16 m/s × 8192 Hz, + 1
    assert received[0] < published  # the burst overflowed the queue
    assert len(ident.estimates) == 1, received
    crossing, est = ident.estimates[0]
    assert not crossing.complete
    assert est.status == "rejected"
    # the queue kept the first 16384 samples (2 s), the crossing's window runs to 2.75 s
    assert received[0] == SENSOR_QOS.depth
    assert "front axle" in est.reason, est.reason


def test_a_publisher_of_the_wrong_type_on_a_pipeline_topic_is_named(context: Any, tmp_path: Path) -> None:
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile
    from std_msgs.msg import Float64

    from vbi_identify_node.node import IdentifyNode
    from vbi_tools.recorder import RecorderNode

    ident = IdentifyNode(context=context)
    rec = RecorderNode(context=context, parameter_overrides=[Parameter("bag", value=str(tmp_path / "bag"))])
    other = rclpy.context.Context()  # another participant: DDS allows one type per topic in each
    rclpy.init(context=other)
    intruder = rclpy.create_node("intruder", context=other)
    pub = intruder.create_publisher(Float64, "/vbi/odom", QoSProfile(depth=10))
    ex = EventsExecutor(context=context)
    for n in (ident, rec):
        ex.add_node(n)
    end = time.monotonic() + 10
    while time.monotonic() < end and not (ident.type_watch.conflicts and rec.type_watch.conflicts):
        pub.publish(Float64(data=1.0))
        ex.spin_once(timeout_sec=0.1)
    rec.close()
    for n in (rec, ident):
        n.destroy_node()
    intruder.destroy_node()
    rclpy.try_shutdown(context=other)
    want = (
        "topic /vbi/odom has a publisher of std_msgs/msg/Float64 (node intruder), "
        "expected nav_msgs/msg/Odometry"
    )
    assert any(want in c for c in ident.type_watch.conflicts)
    assert any(want in c for c in rec.type_watch.conflicts)
    assert ident.received == [0, 0, 0]  # nothing of it reached the identifier


def test_a_reserved_domain_id_is_never_given_to_another_graph_until_released(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Tests and benchmarks running at once each get a graph of their own (a random id once gave
    a fault test's recorder another test's samples)."""
    import rosutil

    monkeypatch.setattr(rosutil, "DOMAIN_LOCKS", tmp_path / "locks")
    with rosutil.reserved_domain((7, 8)) as first:
        with rosutil.reserved_domain((7, 8)) as second:
            assert {first, second} == {7, 8}
            with (
                pytest.raises(RuntimeError, match="every ROS domain id of 2 is reserved"),
                rosutil.reserved_domain((7, 8)),
            ):
                pass
        with rosutil.reserved_domain((first, second)) as again:  # released at the end of its block
            assert again == second

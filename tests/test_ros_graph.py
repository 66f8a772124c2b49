"""The nodes in a ROS 2 graph as a ROS user meets them (issue 13): namespaces, one time base,
parameters that show and do what runs, /diagnostics, services, the player's options, the
recorder's metadata, clean Ctrl-C."""

from __future__ import annotations

import contextlib
import dataclasses
import math
import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosutil import reap, spawn, spin_until, wait_for_line

from vbi_core import simulate_crossing
from vbi_core.io.bag_writer import write_drive_bag
from vbi_core.io.drive import DriveMessages, drive_messages
from vbi_core.io.messages import header_stamp_ns, typestore
from vbi_core.pipeline.config import PipelineConfig

rclpy = pytest.importorskip("rclpy")

SETTINGS: dict[str, Any] = {"approach": 15.0, "bridge.preset": "25m", "speed": 25.0, "crossings": 1}


def _params(values: dict[str, Any]) -> list[Any]:
    from rclpy.parameter import Parameter

    return [Parameter(k, value=v) for k, v in values.items()]


def _drive(cfg: PipelineConfig) -> DriveMessages:
    return drive_messages(simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start)


def _bag_messages(path: Path) -> dict[str, list[tuple[int, bytes, Any]]]:
    """topic → [(log time, raw, connection)]."""
    from rosbags.highlevel import AnyReader

    out: dict[str, list[tuple[int, bytes, Any]]] = {}
    with AnyReader([path], default_typestore=typestore()) as r:
        for c, t, d in r.messages():
            out.setdefault(c.topic, []).append((t, bytes(d), c))
    return out


def _deserialize(raw: bytes, msgtype: str) -> Any:
    return typestore().deserialize_cdr(raw, msgtype)


class _Listener:
    """Latched subscriptions of a test node: topic → messages received."""

    def __init__(self, node: Any, topics: dict[str, Any], qos: Any = None) -> None:
        from vbi_ros.qos import profile_for

        self.got: dict[str, list[Any]] = {t: [] for t in topics}
        for topic, cls in topics.items():
            node.create_subscription(cls, topic, self.got[topic].append, qos or profile_for(topic))


def test_two_vehicles_in_one_graph_each_identify_their_own_bridge(
    ros_env: dict[str, str], context: Any, tmp_path: Path
) -> None:
    """Two simulator + identifier pairs started with ``-r __ns:=/car1`` and ``/car2``: relative
    topic names, so each pair talks only to itself."""
    from rclpy.experimental import EventsExecutor

    from vbi_interfaces.msg import DampingEstimate

    cars = {
        "/car1": {"bridge.preset": "15m", "bridge.damping_ratio": 0.02},
        "/car2": {"bridge.preset": "25m", "bridge.damping_ratio": 0.04},
    }
    listener = rclpy.create_node("listener", context=context)
    got = _Listener(listener, {f"{ns}/damping_estimate": DampingEstimate for ns in cars}).got
    ex = EventsExecutor(context=context)
    ex.add_node(listener)
    procs: list[Any] = []
    try:
        for ns, p in cars.items():
            log = tmp_path / f"ident{ns[1:]}.log"
            procs.append(
                spawn(
                    "vbi_identify_node.node", {**SETTINGS, **p}, ros_env, log, ros_args=("-r", f"__ns:={ns}")
                )
            )
        sims = []
        for ns, p in cars.items():
            sim_params = {**SETTINGS, **p, "exit_when_done": True, "startup_wait": 30.0, "subscribers": 1}
            log = tmp_path / f"sim{ns[1:]}.log"
            sims.append(spawn("vbi_sim_node.node", sim_params, ros_env, log, ros_args=("-r", f"__ns:={ns}")))
        procs += sims
        assert spin_until(ex, lambda: all(got.values()), timeout=180), {
            p.name: p.read_text() for p in tmp_path.glob("*.log")
        }
        for sim in sims:
            assert sim.wait(timeout=60) == 0
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in procs:
            with contextlib.suppress(Exception):
                p.wait(timeout=30)
        reap(*procs)
        listener.destroy_node()
    for ns, p in cars.items():
        (est,) = got[f"{ns}/damping_estimate"]
        assert est.bridge_id == f"bridge_{p['bridge.preset']}"
        assert est.status == DampingEstimate.STATUS_OK, est.reason
        assert est.damping_refined == pytest.approx(p["bridge.damping_ratio"], abs=5e-4)
    assert "__ns" not in (tmp_path / "identcar1.log").read_text()
    assert (
        "watching 15 m bridge at odom x = 15 m on /car1/axle_front/imu"
        in (tmp_path / "identcar1.log").read_text()
    )


def test_every_stamp_and_the_bags_log_times_share_the_datas_clock(context: Any, tmp_path: Path) -> None:
    """Simulator (the clock source), identifier and recorder with use_sim_time: Imu stamps,
    bag log times, the estimate (stamped with the crossing's end), the fused estimate, the road
    profiles and the diagnostics all on the data's clock; /clock is in the bag."""
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter

    from vbi_identify_node.node import IdentifyNode
    from vbi_sim_node.node import SimNode
    from vbi_tools.recorder import RecorderNode

    bag = tmp_path / "bag"
    sim_time = Parameter("use_sim_time", value=True)
    ident = IdentifyNode(context=context, parameter_overrides=[*_params(SETTINGS), sim_time])
    rec = RecorderNode(context=context, parameter_overrides=[sim_time, Parameter("bag", value=str(bag))])
    sim = SimNode(
        context=context,
        parameter_overrides=_params({**SETTINGS, "real_time_factor": 1.0, "startup_wait": 10.0}),
    )
    ex = EventsExecutor(context=context)
    for n in (ident, rec, sim):
        ex.add_node(n)
    try:
        assert spin_until(ex, lambda: sim.done.is_set() and len(ident.estimates) >= 1, timeout=120)
        spin_until(ex, lambda: False, timeout=1.5)  # profiles, fused estimate, one more heartbeat
        # the recorder shares the executor: let it take its backlog before the bag is closed
        front_topic = "/vbi/axle_front/imu"
        spin_until(ex, lambda: rec.bag.counts.get(front_topic, 0) >= sim.published, timeout=60)
        rec.close()
        published = sim.published
    finally:
        for n in (sim, rec, ident):
            n.destroy_node()
    msgs = _bag_messages(bag)
    front = msgs["/vbi/axle_front/imu"]
    assert len(front) == published
    stamps = np.array([header_stamp_ns(d) for _, d, _ in front])
    logs = np.array([t for t, _, _ in front])
    assert stamps[0] == 0  # the data's clock starts at the first sample
    # one time base: logged on the data's clock when received (later by the recorder's backlog)
    lag = (logs - stamps) * 1e-9
    assert lag.min() > -0.1, lag.min()
    assert lag.max() < 5.0, lag.max()
    end_ns = int(stamps[-1])
    assert msgs["/clock"], "the clock is recorded"
    clocks = [header_stamp_ns(d) for _, d, _ in msgs["/clock"]]
    assert min(clocks) >= 0
    assert max(clocks) == end_ns
    ((t_est, raw, conn),) = msgs["/vbi/damping_estimate"]
    est = _deserialize(raw, conn.msgtype)
    assert est.header.stamp == est.crossing_end
    end = est.crossing_end.sec * 10**9 + est.crossing_end.nanosec
    assert 0 < end <= end_ns
    assert end - 1e8 <= t_est <= end_ns + 5e9  # logged once the data's clock had passed the end
    assert est.header.frame_id == "bridge"
    assert (est.bridge_id, est.crossing_index, est.status) == ("bridge_25m", 0, 0)
    assert 0.0 <= est.std < 0.01
    assert est.interval_low <= est.damping_refined <= est.interval_high
    assert est.calibration_status in {"off", "nominal", "calibrated"}
    ((_, raw, conn),) = msgs["/vbi/bridge_estimate"]
    fused = _deserialize(raw, conn.msgtype)
    assert (fused.n_used, fused.damping) == (1, pytest.approx(est.damping_refined))
    assert fused.header.stamp == est.header.stamp
    for axle in ("front", "rear"):
        ((_, raw, conn),) = msgs[f"/vbi/road_profile/{axle}"]
        path = _deserialize(raw, conn.msgtype)
        x = np.array([p.pose.position.x for p in path.poses])
        z = np.array([p.pose.position.z for p in path.poses])
        assert path.header.frame_id == "bridge"
        assert path.poses[0].header.frame_id == "bridge"
        assert len(x) > 500
        assert x.min() < 0.0
        assert x.max() >= 25.0 - (axle == "rear") * 10
        assert 0 < np.std(z) < 0.05  # a road of class A: millimetres
    diags = [_deserialize(d, c.msgtype) for _, d, c in msgs["/diagnostics"]]
    stamps_diag = [d.header.stamp.sec + d.header.stamp.nanosec * 1e-9 for d in diags]
    assert diags
    assert all(0 <= s <= end_ns * 1e-9 + 5 for s in stamps_diag), stamps_diag


def test_parameters_show_what_runs_runtime_ones_take_effect_others_are_refused(
    context: Any, tmp_path: Path
) -> None:
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    from vbi_identify_node.node import IdentifyNode
    from vbi_sim_node.node import SimNode

    cfg = tmp_path / "scenario.yaml"
    cfg.write_text("/**:\n  ros__parameters:\n    lowpass: 50.0\n    speed: 15.0\n    crossings: 3\n")
    ident = IdentifyNode(context=context, parameter_overrides=[Parameter("config_file", value=str(cfg))])
    sim = SimNode(
        context=context,
        parameter_overrides=[
            Parameter("config_file", value=str(cfg)),
            Parameter("startup_wait", value=600.0),
        ],
    )
    client_node = rclpy.create_node("param_client", context=context)
    ex = EventsExecutor(context=context)
    for n in (ident, sim, client_node):
        ex.add_node(n)

    def call(future: Any) -> Any:
        assert spin_until(ex, future.done, timeout=20)
        return future.result()

    try:
        ic = AsyncParameterClient(client_node, "/vbi/vbi_identify_node")
        sc = AsyncParameterClient(client_node, "/vbi/vbi_sim_node")
        assert ic.wait_for_services(timeout_sec=20)
        assert sc.wait_for_services(timeout_sec=20)
        got = call(ic.get_parameters(["lowpass", "speed", "crossings", "namespace"])).values
        assert [got[0].double_value, got[1].double_value, got[2].integer_value, got[3].string_value] == [
            50.0,
            15.0,
            3,
            "/vbi",
        ]
        (res,) = call(ic.set_parameters([Parameter("lowpass", value=80.0)])).results
        assert res.successful, res.reason
        assert ident.cfg.lowpass == 80.0
        assert ident.cfg.identification_options().lowpass == 80.0
        (res,) = call(ic.set_parameters([Parameter("lowpass", value=-5.0)])).results
        assert not res.successful
        assert ident.cfg.lowpass == 80.0
        (res,) = call(ic.set_parameters([Parameter("speed", value=10.0)])).results
        assert not res.successful
        assert "read-only" in res.reason
        assert ident.cfg.scenario.speed == 15.0
        (res,) = call(sc.set_parameters([Parameter("real_time_factor", value=3.0)])).results
        assert res.successful, res.reason
        assert sim.cfg.real_time_factor == 3.0
        (res,) = call(sc.set_parameters([Parameter("lowpass", value=10.0)])).results
        assert not res.successful
        assert "read-only" in res.reason
    finally:
        sim.stop()
        for n in (client_node, sim, ident):
            n.destroy_node()


def test_identifier_services_flush_and_reset_and_a_1_hz_status_on_diagnostics(
    context: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A crossing whose streams stop just after the rear axle left the bridge, before the run-out
    that closes it, stays open; ``~/flush`` closes and identifies it now (the rear axle has left:
    the data suffice), ``~/reset`` clears the fused estimate. The identifier reports
    on /diagnostics once a second."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter
    from std_srvs.srv import Trigger

    import vbi_identify_node.idle as idle_module
    from vbi_identify_node.node import IdentifyNode
    from vbi_interfaces.msg import BridgeEstimate
    from vbi_tools.player import PlayerNode

    monkeypatch.setattr(idle_module, "IDLE_CLOSE_S", 600.0)  # only the flush may close it
    monkeypatch.setattr(idle_module, "IDLE_STALLED_S", 600.0)
    cfg = PipelineConfig.from_file(None, SETTINGS)
    crossing = simulate_crossing(cfg.scenario)
    full = drive_messages(crossing, bridge_start=cfg.bridge_start)
    sc = cfg.scenario
    cut = int(np.searchsorted(crossing.position, sc.bridge.span + sc.vehicle.wheelbase + 0.4))
    keep = full.odom_index < cut
    part = dataclasses.replace(
        full,
        stamps_ns=full.stamps_ns[:cut],
        front=full.front[:cut],
        rear=full.rear[:cut],
        odom_index=full.odom_index[keep],
        odom=[m for m, k in zip(full.odom, keep, strict=True) if k],
        midspan=[m for m, k in zip(full.midspan, keep, strict=True) if k],
    )
    write_drive_bag(tmp_path / "bag", [part], namespace="/vbi")
    ident = IdentifyNode(context=context, parameter_overrides=_params(SETTINGS))
    player = PlayerNode(
        context=context,
        # real time: as fast as possible, the shared executor overflows the identifier's queues
        parameter_overrides=[Parameter("bag", value=str(tmp_path / "bag")), Parameter("rate", value=1.0)],
    )
    helper = rclpy.create_node("helper", context=context)
    got = _Listener(helper, {"/diagnostics": DiagnosticArray, "/vbi/bridge_estimate": BridgeEstimate}).got
    flush = helper.create_client(Trigger, "/vbi/vbi_identify_node/flush")
    reset = helper.create_client(Trigger, "/vbi/vbi_identify_node/reset")
    ex = EventsExecutor(context=context)
    for n in (ident, player, helper):
        ex.add_node(n)
    try:
        assert spin_until(ex, lambda: player.done.is_set() and ident.received[0] == cut, timeout=60)
        spin_until(ex, lambda: False, timeout=0.5)
        assert not ident.estimates  # still open: the run-out after the bridge never came
        assert flush.wait_for_service(timeout_sec=10)
        fut = flush.call_async(Trigger.Request())
        assert spin_until(ex, fut.done, timeout=20)
        assert fut.result().success, fut.result().message
        assert fut.result().message == "identifying crossing(s) 0"
        assert spin_until(ex, lambda: bool(ident.estimates) and bool(got["/vbi/bridge_estimate"]), timeout=60)
        (_, est), *_ = ident.estimates
        assert est.status != "rejected", est.reason  # the rear axle had left: enough to identify
        assert got["/vbi/bridge_estimate"][-1].n_used == 1
        fut = reset.call_async(Trigger.Request())
        assert spin_until(ex, fut.done, timeout=20)
        assert fut.result().success
        assert spin_until(ex, lambda: got["/vbi/bridge_estimate"][-1].n_used == 0, timeout=10)
        assert math.isnan(got["/vbi/bridge_estimate"][-1].damping)
        assert len(ident.fusion) == 0
        fut = flush.call_async(Trigger.Request())
        assert spin_until(ex, fut.done, timeout=20)
        assert not fut.result().success
        assert fut.result().message == "no open crossing"
        spin_until(ex, lambda: False, timeout=2.2)
    finally:
        for n in (player, helper, ident):
            n.destroy_node()
    mine = [s for arr in got["/diagnostics"] for s in arr.status if s.name == "/vbi/vbi_identify_node"]
    assert len(mine) >= 3  # 1 Hz, and one at the crossing
    values = {kv.key: kv.value for kv in mine[-1].values}
    assert {"received_front", "queue_front_rear_odom", "samples_missing", "largest_drain"} <= set(values)
    assert values["received_front"] == str(cut)
    crossing_status = [s for s in mine if any(kv.key == "last_crossing" for kv in s.values)]
    assert crossing_status
    assert crossing_status[0].message.startswith(f"crossing 0: {est.status}")
    assert crossing_status[0].hardware_id == "/vbi"


def test_player_rate_offset_topic_filter_loop_and_clock(context: Any, tmp_path: Path) -> None:
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu

    from vbi_tools.player import PlayerNode

    cfg = PipelineConfig.from_file(None, SETTINGS)
    drive = _drive(cfg)
    write_drive_bag(tmp_path / "bag", [drive], namespace="/vbi")
    helper = rclpy.create_node("helper", context=context)
    front: list[bytes] = []
    rear: list[bytes] = []
    clock: list[Any] = []
    from vbi_ros.qos import CLOCK_QOS, SENSOR_QOS

    helper.create_subscription(Imu, "/vbi/axle_front/imu", front.append, SENSOR_QOS, raw=True)
    helper.create_subscription(Imu, "/vbi/axle_rear/imu", rear.append, SENSOR_QOS, raw=True)
    helper.create_subscription(Clock, "/clock", clock.append, CLOCK_QOS)
    # the publishing thread starts in the constructor: a clock started after it misses part of
    # the replay (under load the test measured 0.2-0.5 s of a 0.63 s replay)
    t0 = time.monotonic()
    player = PlayerNode(
        context=context,
        parameter_overrides=[
            Parameter("bag", value=str(tmp_path / "bag")),
            Parameter("rate", value=2.0),
            Parameter("start_offset", value=0.5),
            Parameter("topics", value=["/vbi/axle_front/imu", "/vbi/odom"]),
            Parameter("clock", value=50.0),
        ],
    )
    ex = EventsExecutor(context=context)
    for n in (helper, player):
        ex.add_node(n)
    try:
        assert spin_until(ex, player.done.is_set, timeout=60)
        wall = time.monotonic() - t0
        spin_until(ex, lambda: False, timeout=0.5)
    finally:
        player.destroy_node()
    want = drive.stamps_ns[drive.stamps_ns >= 500_000_000]
    assert len(front) == want.size
    assert not rear
    assert header_stamp_ns(front[0]) == want[0]
    span_s = (want[-1] - want[0]) * 1e-9
    assert wall >= 0.9 * span_s / 2.0  # rate 2: half the recorded time
    ticks = [c.clock.sec * 10**9 + c.clock.nanosec for c in clock]
    assert len(ticks) >= 0.9 * span_s * 50
    assert ticks == sorted(ticks)
    assert ticks[0] >= want[0]
    assert ticks[-1] <= want[-1]
    looped = PlayerNode(
        context=context,
        parameter_overrides=[
            Parameter("bag", value=str(tmp_path / "bag")),
            Parameter("rate", value=0.0),
            Parameter("loop", value=True),
            Parameter("topics", value=["/vbi/odom"]),
        ],
    )
    ex.add_node(looped)
    try:
        assert spin_until(ex, lambda: looped.loops >= 2, timeout=60)
    finally:
        looped.destroy_node()
        helper.destroy_node()


def test_recorder_reads_the_config_file_writes_qos_and_records_clock_and_diagnostics(
    context: Any, tmp_path: Path
) -> None:
    from rclpy.parameter import Parameter
    from rosbags.interfaces import QosDurability
    from rosbags.rosbag2 import Reader

    from vbi_tools.recorder import RecorderNode

    cfg = tmp_path / "scenario.yaml"
    cfg.write_text("/**:\n  ros__parameters:\n    storage: sqlite3\n")
    rec = RecorderNode(
        context=context,
        parameter_overrides=[
            Parameter("config_file", value=str(cfg)),
            Parameter("bag", value=str(tmp_path / "a")),
        ],
    )
    rec.destroy_node()
    assert list((tmp_path / "a").glob("*.db3")), "storage from the config file"
    rec = RecorderNode(context=context, parameter_overrides=[Parameter("bag", value=str(tmp_path / "b"))])
    rec.destroy_node()
    with Reader(tmp_path / "b") as r:
        conns = {c.topic: c for c in r.connections}
    assert {"/clock", "/diagnostics", "/vbi/bridge_estimate", "/vbi/road_profile/front"} <= set(conns)
    ext: Any = conns["/vbi/damping_estimate"].ext
    (latched,) = ext.offered_qos_profiles
    assert latched.durability == QosDurability.TRANSIENT_LOCAL
    ext = conns["/vbi/axle_front/imu"].ext
    (stream,) = ext.offered_qos_profiles
    assert (stream.durability, stream.depth) == (QosDurability.VOLATILE, 16384)
    meta = (tmp_path / "b" / "metadata.yaml").read_text()
    assert "offered_qos_profiles: ''" not in meta


@pytest.mark.parametrize("compression", ["zstd", "lz4"])
def test_mcap_chunks_compressed_hold_the_same_messages_in_less_space(
    tmp_path: Path, compression: str
) -> None:
    from vbi_core.io.bag_writer import BagRecorder

    cfg = PipelineConfig.from_file(None, SETTINGS)
    drive = _drive(cfg)
    sizes = {}
    for c in ("none", compression):
        with BagRecorder(tmp_path / c, compression=c) as rec:
            rec.add_topic("/vbi/axle_front/imu", "sensor_msgs/msg/Imu")
            for s, m in zip(drive.stamps_ns, drive.front, strict=True):
                rec.write("/vbi/axle_front/imu", int(s), m)
        (mcap,) = (tmp_path / c).glob("*.mcap")
        sizes[c] = mcap.stat().st_size
        assert [d for _, d, _ in _bag_messages(tmp_path / c)["/vbi/axle_front/imu"]] == drive.front
    assert sizes[compression] < 0.6 * sizes["none"], sizes
    assert compression.encode() in (tmp_path / compression / f"{compression}.mcap").read_bytes()[:20_000_000]


@pytest.mark.parametrize(
    ("module", "params"),
    [
        ("vbi_sim_node.node", {**SETTINGS, "approach": 60.0, "subscribers": 0}),
        ("vbi_identify_node.node", SETTINGS),
        ("vbi_tools.recorder", {}),
        ("vbi_tools.player", {"rate": 0.2}),
    ],
)
def test_ctrl_c_mid_stream_ends_every_node_cleanly(
    ros_env: dict[str, str], tmp_path: Path, module: str, params: dict[str, Any]
) -> None:
    """SIGINT while the simulator (or the player) streams: exit code 0, no traceback."""
    cfg = PipelineConfig.from_file(None, SETTINGS)
    if module == "vbi_tools.player":
        write_drive_bag(tmp_path / "src", [_drive(cfg)], namespace="/vbi")
        params = {**params, "bag": str(tmp_path / "src")}
    if module == "vbi_tools.recorder":
        params = {**params, "bag": str(tmp_path / "out")}
    log = tmp_path / "node.log"
    node = spawn(module, params, ros_env, log)
    source = None
    try:
        if module != "vbi_sim_node.node" and module != "vbi_tools.player":
            source = spawn(
                "vbi_sim_node.node", {**SETTINGS, "approach": 60.0}, ros_env, tmp_path / "source.log"
            )
            assert wait_for_line(tmp_path / "source.log", r"crossing 1/1", timeout=60)
        elif module == "vbi_sim_node.node":
            assert wait_for_line(log, r"crossing 1/1", timeout=60)
        else:
            assert wait_for_line(log, r"playing ", timeout=60)
        time.sleep(1.0)  # mid-stream
        node.send_signal(signal.SIGINT)
        rc = node.wait(timeout=30)
    finally:
        reap(node, source)
    text = log.read_text()
    assert rc == 0, text
    for bad in ("Traceback", "RCLError", "context is invalid"):
        assert bad not in text, text


def test_nodes_follow_the_ros_discovery_defaults(monkeypatch: pytest.MonkeyPatch) -> None:
    """run_node leaves ROS_AUTOMATIC_DISCOVERY_RANGE alone (the demo and the tests set LOCALHOST)."""
    from vbi_core import VbiError
    from vbi_ros.entry import run_node

    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)

    def make() -> Any:
        raise VbiError("bad")

    with pytest.raises(SystemExit):
        run_node("x", make, lambda e, n: None, args=[])
    assert "ROS_AUTOMATIC_DISCOVERY_RANGE" not in __import__("os").environ
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)

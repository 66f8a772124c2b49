"""Integration: the simulator, identifier and recorder nodes over rclpy, in one process and as
separate processes; the bag holds every sample and replays to the same estimate."""

from __future__ import annotations

import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rclpy  # a hard dependency: a broken install fails here, never skips  # noqa: F401
from rosutil import reap, spawn

from vbi_core.io.messages import decode_imu, typestore
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_bag

SETTINGS = {"approach": 15.0, "bridge.preset": "25m", "speed": 25.0, "crossings": 2}


def _params(extra: dict[str, Any]) -> list[Any]:
    from rclpy.parameter import Parameter

    return [Parameter(k, value=v) for k, v in {**SETTINGS, **extra}.items()]


def _bag_imu(path: Path, topic: str) -> np.ndarray:
    from rosbags.highlevel import AnyReader

    with AnyReader([path], default_typestore=typestore()) as r:
        conns = [c for c in r.connections if c.topic == topic]
        raw = [bytes(d) for _, _, d in r.messages(connections=conns)]
    return decode_imu(raw)[0]


def test_nodes_in_one_process_identify_every_crossing_and_record_everything(
    context: Any, tmp_path: Path
) -> None:
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter

    from vbi_identify_node.node import IdentifyNode
    from vbi_sim_node.node import SimNode
    from vbi_tools.recorder import RecorderNode

    bag = tmp_path / "bag"
    ident = IdentifyNode(context=context, parameter_overrides=_params({}))
    rec = RecorderNode(context=context, parameter_overrides=[Parameter("bag", value=str(bag))])
    sim = SimNode(
        context=context, parameter_overrides=_params({"real_time_factor": 0.5, "startup_wait": 10.0})
    )
    ex = EventsExecutor(context=context)
    for n in (ident, rec, sim):
        ex.add_node(n)
    end = time.monotonic() + 120
    while time.monotonic() < end and not (sim.done.is_set() and len(ident.estimates) >= 2):
        ex.spin_once(timeout_sec=0.05)
    for _ in range(20):
        ex.spin_once(timeout_sec=0.02)
    rec.close()
    live = [(c.index, e) for c, e in ident.estimates]
    published = sim.published
    for n in (sim, rec, ident):
        if n is sim:
            sim.stop()
        n.destroy_node()

    assert [i for i, _ in live] == [0, 1]
    for _, est in live:
        assert est.status == "ok"
        assert est.damping_refined == pytest.approx(0.03, abs=5e-4)
    # every published sample is in the bag, stamps contiguous within each crossing
    cfg = PipelineConfig.from_file(None, {k: v for k, v in SETTINGS.items()})
    for topic in ("axle_front/imu", "axle_rear/imu"):
        stamps = _bag_imu(bag, cfg.topic(topic))
        assert stamps.size == published
        steps = np.diff(stamps)
        assert np.sum(steps > 1.5e9 / 8192) == 1  # the one pause between the two crossings
    assert ident.received[0] == ident.received[1] == published
    # offline identification of the recorded bag gives the live estimates
    offline = identify_bag(bag, cfg)
    assert [c.index for c, _ in offline] == [0, 1]
    for (_, e_live), (_, e_off) in zip(live, offline, strict=True):
        assert e_off.damping_refined == pytest.approx(e_live.damping_refined, abs=1e-12)


def test_nodes_as_separate_processes_and_bag_replay_give_the_same_estimate(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    bag = tmp_path / "bag"
    one = {**SETTINGS, "crossings": 1}
    ident = spawn("vbi_identify_node.node", one, ros_env, tmp_path / "ident.log")
    rec = spawn("vbi_tools.recorder", {"bag": str(bag)}, ros_env, tmp_path / "rec.log")
    try:
        sim = spawn(
            "vbi_sim_node.node",
            {**one, "real_time_factor": 2.0, "exit_when_done": True, "startup_wait": 20.0, "subscribers": 2},
            ros_env,
            tmp_path / "sim.log",
        )
        assert sim.wait(timeout=120) == 0, (tmp_path / "sim.log").read_text()
        time.sleep(2.0)
    finally:
        for p in (rec, ident):
            p.send_signal(signal.SIGINT if p is rec else signal.SIGTERM)
        try:
            rec_rc = rec.wait(timeout=30)
            ident.wait(timeout=30)
        finally:
            reap(locals().get("sim"), rec, ident)
    assert rec_rc == 0, (tmp_path / "rec.log").read_text()
    from rosbags.highlevel import AnyReader

    with AnyReader([bag], default_typestore=typestore()) as r:
        conns = [c for c in r.connections if c.topic == "/vbi/damping_estimate"]
        live: list[Any] = [r.deserialize(d, c.msgtype) for c, _, d in r.messages(connections=conns)]
    assert len(live) == 1, (tmp_path / "ident.log").read_text()
    assert live[0].status == 0
    cfg = PipelineConfig.from_file(None, one)
    ((_, offline),) = identify_bag(bag, cfg)
    assert offline.damping_refined == pytest.approx(live[0].damping_refined, abs=1e-12)
    assert offline.damping_refined == pytest.approx(0.03, abs=5e-4)


def test_bag_played_back_into_the_identifier_gives_the_offline_estimate(context: Any, tmp_path: Path) -> None:
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter

    from vbi_core import simulate_crossing
    from vbi_core.io.bag_writer import write_drive_bag
    from vbi_core.io.drive import drive_messages
    from vbi_identify_node.node import IdentifyNode
    from vbi_tools.player import PlayerNode

    cfg = PipelineConfig.from_file(None, {**SETTINGS, "crossings": 1})
    write_drive_bag(
        tmp_path / "bag",
        [drive_messages(simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start)],
        namespace=cfg.namespace,
        storage=cfg.storage,
    )
    ((_, offline),) = identify_bag(tmp_path / "bag", cfg)
    ident = IdentifyNode(context=context, parameter_overrides=_params({"crossings": 1}))
    player = PlayerNode(
        context=context,
        parameter_overrides=[Parameter("bag", value=str(tmp_path / "bag")), Parameter("rate", value=0.5)],
    )
    ex = EventsExecutor(context=context)
    for n in (ident, player):
        ex.add_node(n)
    end = time.monotonic() + 60
    while time.monotonic() < end and not ident.estimates:
        ex.spin_once(timeout_sec=0.05)
    received = list(ident.received)
    for n in (player, ident):
        n.destroy_node()
    assert len(ident.estimates) == 1, received
    crossing, live = ident.estimates[0]
    assert crossing.complete
    assert live.damping_refined == pytest.approx(offline.damping_refined, abs=1e-12)

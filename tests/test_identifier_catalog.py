"""The identifier node with a bridge catalog and a store (issue 26, item 1-2), in-process: the
drive over two catalogued bridges gives two estimates, each message with its ``bridge_id``, one
fused estimate per bridge, one store row per crossing."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from rosutil import spin_until
from test_catalog import SPEED, _catalog_yaml, _drives

from vbi_core.io.assembler import AssembledCrossing
from vbi_core.monitoring.store import EstimateStore
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import rejected

rclpy = pytest.importorskip("rclpy")


def _feed(node: Any, drive: Any, after_odom: Callable[[int, int], None] | None = None) -> None:
    """Hand ``drive``'s messages to the identifier ``node`` one second (8192 samples) at a time,
    as its subscriptions would, processing after each; ``after_odom(j, k)`` after odometry
    message ``j`` (at sample ``k``)."""
    step = 8192
    for i in range(0, drive.stamps_ns.size, step):
        for raw in drive.front[i : i + step]:
            node._on_front(raw)
        for raw in drive.rear[i : i + step]:
            node._on_rear(raw)
        for j, k in enumerate(drive.odom_index):
            if i <= k < i + step:
                node._on_odom(drive.odom[j])
                if after_odom is not None:
                    after_odom(j, k)
        node._process()


def test_the_identifier_cuts_every_catalogued_bridge_and_names_it(
    context: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    import vbi_identify_node.node as ident_module
    from vbi_identify_node.node import IdentifyNode
    from vbi_interfaces.msg import BridgeEstimate, DampingEstimate
    from vbi_ros.qos import LATCHED_QOS

    drives, entrances, _ = _drives()
    catalog = tmp_path / "route.yaml"
    catalog.write_text(_catalog_yaml(entrances))
    store = tmp_path / "s.sqlite"
    seen: list[tuple[str, float]] = []

    def fake_identify(crossing: AssembledCrossing, cfg: PipelineConfig) -> Any:
        # which model the crossing is identified with (the identification itself: test_catalog)
        seen.append((crossing.bridge_id, cfg.bridge_for(crossing.bridge_id).span))
        est = rejected("stand-in", crossing)
        assert crossing.record is not None
        return est

    monkeypatch.setattr(ident_module, "identify_crossing", fake_identify)
    monkeypatch.setattr(ident_module, "warm_up", lambda cfg: None)
    node = IdentifyNode(
        context=context,
        parameter_overrides=[
            Parameter("bridge_catalog", value=str(catalog)),
            Parameter("speed", value=SPEED),
            Parameter("store", value=str(store)),
            Parameter("publish_profiles", value=False),
        ],
    )
    probe = rclpy.create_node("probe", context=context)
    msgs: list[Any] = []
    fused: dict[str, Any] = {}
    probe.create_subscription(DampingEstimate, "/vbi/damping_estimate", msgs.append, LATCHED_QOS)
    probe.create_subscription(
        BridgeEstimate, "/vbi/bridge_estimate", lambda m: fused.__setitem__(m.bridge_id, m), LATCHED_QOS
    )
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(probe)
    try:
        assert set(node.fusions.by_bridge) == {"north_18m", "south_27m"}
        for d in drives:
            _feed(node, d)
        node.flush()
        assert spin_until(ex, lambda: len(msgs) == 2 and len(fused) == 2, 10.0)
    finally:
        ex.remove_node(node)
        ex.remove_node(probe)
        node.destroy_node()
        probe.destroy_node()
        ex.shutdown()
    assert seen == [("north_18m", 18.0), ("south_27m", 27.0)]
    assert [(m.bridge_id, m.crossing_index) for m in msgs] == [("north_18m", 0), ("south_27m", 1)]
    assert {b: m.n_rejected for b, m in fused.items()} == {"north_18m": 1, "south_27m": 1}
    with EstimateStore(store) as s:
        assert [(r.bridge_id, r.vehicle, r.source) for r in s.records()] == [
            ("north_18m", "/vbi", "/vbi/damping_estimate"),
            ("south_27m", "/vbi", "/vbi/damping_estimate"),
        ]


def test_the_identifier_finds_the_bridges_by_gps_fix(
    context: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import numpy as np
    from rclpy.parameter import Parameter
    from test_gnss import START, _catalog, _latlon

    import vbi_identify_node.node as ident_module
    from vbi_core.io.gnss import encode_navsatfix
    from vbi_core.io.messages import decode_odometry
    from vbi_identify_node.node import IdentifyNode

    drives, entrances, _ = _drives()
    (tmp_path / "route.yaml").write_text(_catalog(entrances))
    cut: list[tuple[str, float]] = []

    def fake_identify(crossing: AssembledCrossing, cfg: PipelineConfig) -> Any:
        assert crossing.record is not None
        cut.append((crossing.bridge_id, float(crossing.record.position[0])))
        return rejected("stand-in", crossing)

    monkeypatch.setattr(ident_module, "identify_crossing", fake_identify)
    monkeypatch.setattr(ident_module, "warm_up", lambda cfg: None)
    node = IdentifyNode(
        context=context,
        parameter_overrides=[
            Parameter("bridge_catalog", value=str(tmp_path / "route.yaml")),
            Parameter("gnss_radius", value=10.0),
            Parameter("speed", value=SPEED),
            Parameter("publish_profiles", value=False),
        ],
    )
    try:
        assert node.gnss.active
        for d in drives:
            x = np.array([float(decode_odometry([m])[1][0]) for m in d.odom])
            lat, lon = _latlon(START + x, np.zeros(x.size))

            def fix(j: int, k: int, d: Any = d, lat: Any = lat, lon: Any = lon) -> None:
                if j % 10 == 0:  # 10 Hz fixes
                    node.gnss._on_fix(encode_navsatfix(int(d.stamps_ns[k]), float(lat[j]), float(lon[j])))

            _feed(node, d, fix)
        node.flush()
    finally:
        node.destroy_node()
    assert [c[0] for c in cut] == ["north_18m", "south_27m"]
    assert all(pos < -40.0 for _, pos in cut)  # each with its approach road: placed before it was cut
    assert node.gnss.received > 100


def test_a_relative_catalog_in_the_config_file_is_taken_relative_to_that_file(
    context: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from rclpy.parameter import Parameter

    import vbi_identify_node.node as ident_module
    from vbi_identify_node.node import IdentifyNode

    (tmp_path / "route.yaml").write_text(_catalog_yaml({"north_18m": 60.0, "south_27m": 200.0}))
    (tmp_path / "car1.yaml").write_text("/**:\n  ros__parameters:\n    bridge_catalog: route.yaml\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # as `vbi identify --config` does, not the working directory
    monkeypatch.setattr(ident_module, "warm_up", lambda cfg: None)
    node = IdentifyNode(
        context=context, parameter_overrides=[Parameter("config_file", value=str(tmp_path / "car1.yaml"))]
    )
    try:
        assert set(node.fusions.by_bridge) == {"north_18m", "south_27m"}
        assert node.get_parameter("bridge_catalog").value == str(tmp_path / "route.yaml")
    finally:
        node.destroy_node()

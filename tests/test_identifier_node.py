"""The identifier node in-process, without a graph (issue 13): run-time quality thresholds, the
cached fused estimate, ``~/flush`` of a crossing without its run-out."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from vbi_core.io.assembler import AssembledCrossing
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import rejected

rclpy = pytest.importorskip("rclpy")


@pytest.fixture
def ident(context: Any) -> Iterator[Any]:
    from vbi_identify_node.node import IdentifyNode

    node = IdentifyNode(context=context)
    yield node
    node.destroy_node()


def _set(node: Any, name: str, value: Any) -> Any:
    from rclpy.parameter import Parameter

    (result,) = node.set_parameters([Parameter(name, value=value)])
    return result


def test_quality_thresholds_change_at_run_time_and_the_next_crossing_uses_them(
    ident: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    import vbi_identify_node.node as ident_module

    seen: list[PipelineConfig] = []

    def fake_identify(crossing: AssembledCrossing, cfg: PipelineConfig) -> Any:
        seen.append(cfg)
        return rejected("fake", crossing)

    monkeypatch.setattr(ident_module, "identify_crossing", fake_identify)
    for name, value in (("ok_width", 0.5), ("mismatch_threshold", 3.0), ("lowpass", 80.0)):
        result = _set(ident, name, value)
        assert result.successful, result.reason
        assert ident.get_parameter(name).value == value
    ident._submit([AssembledCrossing(0, None, ("cut short",), 0, 0, 0)], 0.0)
    ident.wait_idle()
    (cfg,) = seen
    assert cfg.identification_options().ok_width == 0.5
    assert cfg.calibration_options().mismatch_threshold == 3.0
    assert cfg.identification_options().lowpass == 80.0


@pytest.mark.parametrize(
    ("name", "value", "why"),
    [
        ("ok_width", 0.0, "ok_width must be in (0, 10]"),  # the table's exclusive minimum
        ("ok_width", 20.0, "out of range"),  # the descriptor's range
        ("mismatch_threshold", -1.0, "out of range"),
        ("speed", 10.0, "read-only"),  # start-up only
        ("calibrate", False, "read-only"),
    ],
)
def test_a_refused_run_time_change_says_why_and_changes_nothing(
    ident: Any, name: str, value: Any, why: str
) -> None:
    before = ident.cfg
    result = _set(ident, name, value)
    assert not result.successful
    assert why in result.reason
    assert ident.cfg is before


def test_a_node_may_apply_at_run_time_only_what_the_table_marks_run_time(context: Any) -> None:
    from vbi_ros.parameters import declare_pipeline_parameters

    node = rclpy.create_node("runtime_check", context=context)
    try:
        with pytest.raises(ValueError, match="speed"):
            declare_pipeline_parameters(node, runtime=("speed",))
    finally:
        node.destroy_node()


def test_the_fused_estimate_is_fused_once_per_crossing_not_on_each_heartbeat_and_reset_clears_it(
    ident: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    import vbi_core.identification.fusion as fusion_module
    import vbi_identify_node.messages as messages_module
    import vbi_identify_node.node as ident_module

    calls = []
    real = fusion_module.fuse_estimates

    def counting(*args: Any, **kwargs: Any) -> Any:
        calls.append(1)
        return real(*args, **kwargs)

    for module in (fusion_module, ident_module, messages_module):  # wherever a node might call it
        monkeypatch.setattr(module, "fuse_estimates", counting, raising=False)
    for i in range(2):
        crossing = AssembledCrossing(i, None, ("cut short",), 0, 0, 0)
        ident._publish(rejected("cut short", crossing), crossing, 0.0)
    assert len(ident.fusion) == 2
    assert ident.fusion.current().n_rejected == 2
    fused = len(calls)
    assert fused == 2
    for _ in range(5):
        *_, values = ident._status()  # the 1 Hz heartbeat
        assert values["fused_n_used"] == 0
    assert len(calls) == fused
    assert _set(ident, "ok_width", 0.4).successful
    assert ident.fusion.options.ok_width == 0.4  # the fused estimate's ok follows the threshold
    ident._on_reset(None, _trigger_response())
    assert len(ident.fusion) == 0


def _trigger_response() -> Any:
    from std_srvs.srv import Trigger

    return Trigger.Response()


def _feed(node: Any, drive: Any, start: int, stop: int) -> None:
    """Samples ``start:stop`` of ``drive`` (and their odometry) into the node's subscriptions."""
    for i in range(start, stop):
        node._on_front(drive.front[i])
        node._on_rear(drive.rear[i])
    for j in np.flatnonzero((drive.odom_index >= start) & (drive.odom_index < stop)):
        node._on_odom(drive.odom[j])


def test_flush_identifies_a_crossing_without_its_run_out_and_says_what_is_missing_before(
    context: Any, cfg: PipelineConfig, drive: Any
) -> None:
    """Streams stopping with the rear axle on the bridge: ``~/flush`` answers what is missing and
    the crossing stays open; once the rear axle has left (0.4 m, before the run-out that would
    close it), ``~/flush`` identifies it."""
    from rclpy.parameter import Parameter
    from std_srvs.srv import Trigger

    from vbi_core.io.messages import decode_odometry_lenient
    from vbi_identify_node.node import IdentifyNode

    settings = {"approach": 15.0, "bridge.preset": "25m", "speed": 25.0, "publish_profiles": False}
    overrides = [Parameter(k, value=v) for k, v in settings.items()]
    node = IdentifyNode(context=context, parameter_overrides=overrides)
    _, x, _, _ = decode_odometry_lenient(drive.odom)
    rear = x - cfg.bridge_start - cfg.scenario.vehicle.wheelbase  # rear axle along the bridge [m]
    on_bridge = int(drive.odom_index[np.argmax(rear >= 12.5)])
    left = int(drive.odom_index[np.argmax(rear >= cfg.scenario.bridge.span + 0.4)])
    try:
        _feed(node, drive, 0, on_bridge + 1)
        answer = node._on_flush(Trigger.Request(), Trigger.Response())
        assert not answer.success
        assert "rear axle at 12.5 m, bridge ends at 25 m" in answer.message
        _feed(node, drive, on_bridge + 1, left + 1)
        node._process()
        assert not node.estimates  # open: no run-out yet
        assert not node._jobs
        answer = node._on_flush(Trigger.Request(), Trigger.Response())
        assert answer.success, answer.message
        assert answer.message == "identifying crossing(s) 0"
        node.wait_idle()
        ((crossing, est),) = node.estimates
        assert est.status == "ok", est.reason
        assert crossing.record is not None
        assert crossing.record.position[-1] - cfg.scenario.vehicle.wheelbase >= cfg.scenario.bridge.span
        assert abs(est.damping_refined - cfg.scenario.bridge.damping_ratio) < 1e-3
    finally:
        node.destroy_node()


def _thread_nice(node: Any) -> int:
    """The nice value of the node's identification thread, read on that thread."""
    import os
    import threading

    return int(node._pool.submit(lambda: os.getpriority(os.PRIO_PROCESS, threading.get_native_id())).result())


def test_the_identification_thread_runs_at_the_configured_nice_value(context: Any) -> None:
    import os

    from rclpy.parameter import Parameter

    from vbi_identify_node.node import IdentifyNode

    base = os.getpriority(os.PRIO_PROCESS, 0)
    want = min(base + 5, 19)  # lowering the priority needs no privilege
    node = IdentifyNode(context=context, parameter_overrides=[Parameter("identification_nice", value=want)])
    try:
        assert _thread_nice(node) == want
        assert node.identification_nice == want
        assert os.getpriority(os.PRIO_PROCESS, 0) == base  # the thread only, not the process
        assert node._status()[2]["identification_nice"] == want
        result = _set(node, "identification_nice", 0)
        assert not result.successful
        assert "read-only" in result.reason
    finally:
        node.destroy_node()


def test_a_nice_value_that_is_not_permitted_is_a_warning_and_the_thread_keeps_the_process_priority(
    context: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    import os

    from rclpy.parameter import Parameter

    from vbi_identify_node.node import IdentifyNode

    def refuse(which: int, who: int, value: int) -> None:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(os, "setpriority", refuse)
    base = os.getpriority(os.PRIO_PROCESS, 0)
    node = IdentifyNode(context=context, parameter_overrides=[Parameter("identification_nice", value=-10)])
    try:
        assert _thread_nice(node) == base
        assert node.identification_nice is None
        assert node._status()[2]["identification_nice"] == ""
    finally:
        node.destroy_node()


def test_the_warm_up_runs_at_the_process_priority_then_the_thread_at_its_nice_value(
    context: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """At the identification's nice (-10) a restarted identifier's warm-up took the CPU from the
    streams of its session for up to 18 s (a busy 2-core machine: the simulator's publish calls
    held for up to 5 s): it runs at the process's priority, the identifications at theirs."""
    import os
    import threading

    from rclpy.parameter import Parameter

    import vbi_identify_node.node as node_module

    base = os.getpriority(os.PRIO_PROCESS, 0)
    want = max(base - 5, -20)
    if os.geteuid() != 0:
        pytest.skip("a thread's priority above the process's needs CAP_SYS_NICE")
    seen: list[int] = []

    def warm_up(cfg: Any) -> None:
        seen.append(os.getpriority(os.PRIO_PROCESS, threading.get_native_id()))

    monkeypatch.setattr(node_module, "warm_up", warm_up)
    node = node_module.IdentifyNode(
        context=context, parameter_overrides=[Parameter("identification_nice", value=want)]
    )
    try:
        assert _thread_nice(node) == want  # after the warm-up: one thread, in order
        assert seen == [base]
        assert node.identification_nice == want
    finally:
        node.destroy_node()


def test_a_long_running_identifier_keeps_only_its_last_crossings_records(ident: Any) -> None:
    """The node's history of crossings is bounded: each holds its record (~2 MB at 8192 Hz), and
    a list of all of them grew a 12-minute identifier from 201 to 419 MB. The fusion keeps every
    crossing's estimate (no record)."""
    import gc
    import weakref

    from vbi_identify_node.node import KEPT

    alive = []
    gc.disable()  # released by reference counting, not by a collection
    try:
        for i in range(3 * KEPT):
            crossing = AssembledCrossing(i, None, ("cut short",), 0, 0, 0)
            alive.append(weakref.ref(crossing))
            ident._publish(rejected("cut short", crossing), crossing, 0.0)
        del crossing
        assert [ref() is not None for ref in alive] == [False] * (2 * KEPT) + [True] * KEPT
    finally:
        gc.enable()
    assert [c.index for c, _ in ident.estimates] == list(range(2 * KEPT, 3 * KEPT))
    assert len(ident.latencies) == KEPT
    assert len(ident.fusion) == 3 * KEPT

"""The simulator's streams at real time: the next crossing is simulated beside them, never in
their way (issue 25 item 3: a real vehicle's sensors never pause)."""

from __future__ import annotations

import itertools
import time
from typing import Any

import pytest

rclpy = pytest.importorskip("rclpy")

#: How long the stand-in for the next crossing's physics takes [s]: twice the gaps a stream
#: publishing every 5 ms may see on a loaded machine.
SLOW_PHYSICS_S = 0.6


def _short_drive(context: Any, *, crossings: int) -> Any:
    """A simulator node of ``crossings`` short drives (5 m approach, a coarse mesh, 25 m/s) at
    real time, publishing at once (no subscriber awaited); it starts publishing as created."""
    from rclpy.parameter import Parameter

    from vbi_sim_node.node import SimNode

    overrides = {
        "approach": 5.0,
        "bridge.n_elements": 10,
        "speed": 25.0,
        "crossings": crossings,
        "real_time_factor": 1.0,
        "subscribers": 0,
        "startup_wait": 0.0,
    }
    return SimNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])


def test_the_streams_keep_their_pace_while_the_next_crossing_is_simulated(
    context: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    from vbi_ros.batch import BatchPublisher
    from vbi_sim_node.node import SimNode

    calls: list[float] = []
    publish = BatchPublisher.publish

    def timed_publish(self: Any, data: Any, offsets: Any) -> None:
        calls.append(time.monotonic())
        publish(self, data, offsets)

    prepare = SimNode._prepare

    def slow_prepare(self: Any, k: int, t0_ns: int) -> Any:
        if k > 0:  # the next crossing's (the first is simulated before publishing starts)
            time.sleep(SLOW_PHYSICS_S)
        return prepare(self, k, t0_ns)

    monkeypatch.setattr(BatchPublisher, "publish", timed_publish)
    monkeypatch.setattr(SimNode, "_prepare", slow_prepare)
    node = _short_drive(context, crossings=2)
    try:
        assert node.done.wait(60), node.state
        assert node.state == "done", node.state
        assert node.crossing == 2
        # every crossing went out at real time, and no publish call waited for the physics
        assert [round(data / wall, 1) for data, wall in node.paces] == [1.0, 1.0]
        gaps = [b - a for a, b in itertools.pairwise(calls)]
        assert max(gaps) < SLOW_PHYSICS_S / 2, max(gaps)
        assert node.physics_cpu_s > 0.0
    finally:
        node.shutdown_gracefully(None)
        node.destroy_node()


#: How long the stand-in for a stalled publishing thread (SIGSTOP, a descheduled process) holds
#: one publish call [s]: four times the catch-up the pace allows.
STALL_S = 1.0
#: The axle streams' sample rate [Hz] (the topic contract, SPEC §4).
RATE_HZ = 8192.0


def test_a_stream_stalled_at_real_time_resumes_at_real_time_without_a_catch_up_burst(
    context: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """After a stall of 1 s the samples go on at real time (a burst at 3x real time outran a
    busy reader's socket buffer faster than the writer's history could repair it), and the
    crossing's log says it resumed."""
    from vbi_ros.batch import BatchPublisher
    from vbi_sim_node.node import CATCH_UP_S

    calls: list[tuple[float, int]] = []  # (time after the call, samples), front stream only
    publish = BatchPublisher.publish

    def stalling_publish(self: Any, data: Any, offsets: Any) -> None:
        if self.publisher.topic_name.endswith("front/imu"):
            if len(calls) == 100:
                time.sleep(STALL_S)
            calls.append((time.monotonic(), len(offsets) - 1))
        publish(self, data, offsets)

    monkeypatch.setattr(BatchPublisher, "publish", stalling_publish)
    node = _short_drive(context, crossings=1)
    try:
        assert node.done.wait(60), node.state
        assert node.state == "done", node.state
        ((data_s, wall_s),) = node.paces
        # the stall is not made up for: the crossing took its data's duration and the stall
        assert wall_s > data_s + STALL_S - CATCH_UP_S, (data_s, wall_s)
        after = [(t, n) for t, n in calls[101:] if t <= calls[100][0] + 1.0]  # the second after it
        rate = sum(n for _, n in after) / (after[-1][0] - calls[100][0])
        assert rate < 1.3 * RATE_HZ, rate / RATE_HZ
    finally:
        node.shutdown_gracefully(None)
        node.destroy_node()

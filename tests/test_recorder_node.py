"""The recorder in-process, without a graph (issue 13): its subscription callbacks only queue the
raw bytes; one writer thread writes (and compresses) them, and closing writes everything queued."""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import pytest

from vbi_core.io.drive import DriveMessages
from vbi_core.io.messages import typestore

rclpy = pytest.importorskip("rclpy")


def test_the_callbacks_only_queue_and_closing_writes_every_message_received(
    context: Any, tmp_path: Path, drive: DriveMessages
) -> None:
    from rclpy.parameter import Parameter
    from rosbags.highlevel import AnyReader

    from vbi_tools.recorder import RecorderNode

    rec = RecorderNode(context=context, parameter_overrides=[Parameter("bag", value=str(tmp_path / "bag"))])
    writers: set[str] = set()
    write = rec.bag.write

    def slow_disk(topic: str, stamp_ns: int, data: bytes | memoryview) -> None:
        writers.add(threading.current_thread().name)
        time.sleep(0.001)
        write(topic, stamp_ns, data)

    rec.bag.write = slow_disk  # type: ignore[method-assign]
    callbacks = {s.topic_name: s.callback for s in rec.subscriptions}
    n = 500
    t0 = time.monotonic()
    for i in range(n):  # as the executor would: one raw message after another
        callbacks["/vbi/axle_front/imu"](drive.front[i])
        callbacks["/vbi/axle_rear/imu"](drive.rear[i])
    took = time.monotonic() - t0
    assert took < 0.5 * 2 * n * 0.001, f"{took:.3f} s in the callbacks: they wait for the disk"
    rec.shutdown_gracefully(_NoExecutor())  # Ctrl-C: drain, then close
    assert threading.current_thread().name not in writers
    assert writers == {"vbi_recorder_writer"}
    assert rec.bag.counts["/vbi/axle_front/imu"] == rec.bag.counts["/vbi/axle_rear/imu"] == n
    rec.destroy_node()
    with AnyReader([tmp_path / "bag"], default_typestore=typestore()) as r:
        counts = {c.topic: c.msgcount for c in r.connections}
        first = next(
            iter(r.messages(connections=[c for c in r.connections if c.topic.endswith("front/imu")]))
        )
    assert counts["/vbi/axle_front/imu"] == counts["/vbi/axle_rear/imu"] == n
    assert bytes(first[2]) == drive.front[0]


class _NoExecutor:
    """The executor ``shutdown_gracefully`` spins: nothing is left to take."""

    def spin_until_future_complete(self, future: Any, timeout_sec: float) -> None:
        assert future.done()

    def spin_once(self, timeout_sec: float) -> None:
        return None

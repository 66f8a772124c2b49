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


def test_the_stream_takes_only_queue_and_closing_writes_every_message_received(
    context: Any, tmp_path: Path, drive: DriveMessages
) -> None:
    from rclpy.parameter import Parameter
    from rosbags.highlevel import AnyReader

    from vbi_tools.recorder import RecorderNode

    rec = RecorderNode(context=context, parameter_overrides=[Parameter("bag", value=str(tmp_path / "bag"))])
    writers: set[str] = set()
    write = rec.bag.write_packed

    def slow_disk(topic: str, stamp_ns: Any, data: bytes | memoryview, offsets: Any) -> None:
        writers.add(threading.current_thread().name)
        time.sleep(0.2)
        write(topic, stamp_ns, data, offsets)

    rec.bag.write_packed = slow_disk  # type: ignore[method-assign, assignment]
    n = 500
    for i in range(n):  # as the readers would hold them: one raw message after another
        rec.streams.feed(0, drive.front[i])
        rec.streams.feed(1, drive.rear[i])
    t0 = time.monotonic()
    rec.take_streams()  # the timer: one batch per stream
    took = time.monotonic() - t0
    assert took < 0.2, f"{took:.3f} s in the take: it waits for the disk"
    rec.shutdown_gracefully(_NoExecutor())  # Ctrl-C: drain, then close
    assert threading.current_thread().name not in writers
    assert writers == {"vbi_recorder_writer"}
    assert rec.bag.counts["/vbi/axle_front/imu"] == rec.bag.counts["/vbi/axle_rear/imu"] == n
    rec.destroy_node()
    with AnyReader([tmp_path / "bag"], default_typestore=typestore()) as r:
        counts = {c.topic: c.msgcount for c in r.connections}
        front = [bytes(d) for c, _, d in r.messages() if c.topic.endswith("front/imu")]
    assert counts["/vbi/axle_front/imu"] == counts["/vbi/axle_rear/imu"] == n
    assert front == drive.front[:n]


class _NoExecutor:
    """The executor ``shutdown_gracefully`` spins: nothing is left to take."""

    def spin_until_future_complete(self, future: Any, timeout_sec: float) -> None:
        assert future.done()

    def spin_once(self, timeout_sec: float) -> None:
        return None

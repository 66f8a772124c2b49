"""vbi_player: publishes a recorded bag back into a live graph (raw bytes, original types),
at a chosen rate relative to the recording (0 = as fast as the subscribers acknowledge)."""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import rclpy
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.node import Node
from rosbags.highlevel import AnyReader

from vbi_core.io.messages import typestore
from vbi_ros.entry import run_node, spin_once_until
from vbi_ros.qos import profile_for

from .recorder import message_class


class PlayerNode(Node):
    """Replay a bag."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("vbi_player", **kwargs)
        self.declare_parameter("bag", "", ParameterDescriptor(description="bag directory to play"))
        self.declare_parameter(
            "rate",
            1.0,
            ParameterDescriptor(
                description="playback speed relative to the recording (0 = as fast as acknowledged)",
                floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1000.0, step=0.0)],
            ),
        )
        self.declare_parameter(
            "startup_wait", 5.0, ParameterDescriptor(description="seconds to wait for subscribers [s]")
        )
        self.path = Path(self.get_parameter("bag").value)
        self.rate = float(self.get_parameter("rate").value)
        self.reader = AnyReader([self.path], default_typestore=typestore())
        self.reader.open()
        self.pubs = {
            c.topic: self.create_publisher(message_class(c.msgtype), c.topic, profile_for(c.topic))
            for c in self.reader.connections
        }
        self.done = threading.Event()
        self.published = 0
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            end = time.monotonic() + float(self.get_parameter("startup_wait").value)
            imu = [p for t, p in self.pubs.items() if t.endswith("/imu")]
            while time.monotonic() < end and not all(p.get_subscription_count() for p in imu):
                time.sleep(0.02)
            t_first = None
            wall0 = time.monotonic()
            for n, (conn, stamp, raw) in enumerate(self.reader.messages()):
                if self.rate > 0:
                    t_first = stamp if t_first is None else t_first
                    delay = (stamp - t_first) * 1e-9 / self.rate - (time.monotonic() - wall0)
                    if delay > 0.002:
                        time.sleep(delay)
                self.pubs[conn.topic].publish(bytes(raw))
                self.published += 1
                if self.rate == 0 and n % 2048 == 2047:
                    for p in imu:
                        p.wait_for_all_acked(rclpy.duration.Duration(seconds=2.0))
            for p in self.pubs.values():
                p.wait_for_all_acked(rclpy.duration.Duration(seconds=5.0))
        finally:
            self.reader.close()
            self.done.set()


def main(args: list[str] | None = None) -> None:
    """Entry point (ros2/demos template, :func:`vbi_ros.entry.run_node`)."""
    run_node(
        "vbi_player", PlayerNode, lambda executor, node: spin_once_until(executor, node.done.is_set), args
    )


if __name__ == "__main__":
    main()

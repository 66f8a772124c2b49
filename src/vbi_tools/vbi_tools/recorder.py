"""vbi_recorder: records every pipeline topic into a rosbag2 bag, losslessly and without
re-serialisation (raw subscriptions), with rosbags. MCAP by default, sqlite3 on request. The bag
is closed cleanly on SIGINT and SIGTERM."""

from __future__ import annotations

import importlib
import threading
import time
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from vbi_core.io.bag_writer import BagRecorder
from vbi_core.pipeline.config import PipelineConfig
from vbi_ros.entry import run_node, spin_in_slices
from vbi_ros.qos import profile_for
from vbi_ros.type_watch import TypeWatch


def message_class(msgtype: str) -> Any:
    """``sensor_msgs/msg/Imu`` → the rclpy class."""
    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def default_bag_path() -> Path:
    return Path("bags") / time.strftime("vbi_%Y%m%d_%H%M%S")


class RecorderNode(Node):
    """Subscribe raw to every pipeline topic and write each message as received."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("vbi_recorder", **kwargs)
        self.declare_parameter(
            "bag", "", ParameterDescriptor(description="bag directory to create (empty: bags/vbi_<time>)")
        )
        self.declare_parameter("storage", "mcap", ParameterDescriptor(description="mcap or sqlite3"))
        self.declare_parameter("namespace", "/vbi", ParameterDescriptor(description="topic namespace"))
        path = self.get_parameter("bag").value or str(default_bag_path())
        cfg = PipelineConfig(
            namespace=self.get_parameter("namespace").value, storage=self.get_parameter("storage").value
        )
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.bag = BagRecorder(self.path, storage=cfg.storage)
        self._lock = threading.Lock()
        self.closed = False
        topics = cfg.topics()
        self.type_watch = TypeWatch(self, topics)
        for topic, msgtype in topics.items():
            self.bag.add_topic(topic, msgtype)
            self.create_subscription(
                message_class(msgtype), topic, self._writer(topic), profile_for(topic), raw=True
            )
        self.get_logger().info(f"recording {len(self.bag.counts)} topics to {self.path}")

    def _writer(self, topic: str) -> Any:
        def write(data: bytes) -> None:
            with self._lock:
                if not self.closed:
                    self.bag.write(topic, time.time_ns(), data)

        return write

    def close(self) -> None:
        with self._lock:
            if not self.closed:
                self.bag.close()
                self.closed = True
                self.get_logger().info(f"bag closed: {self.path} ({sum(self.bag.counts.values())} messages)")

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point (ros2/demos template, :func:`vbi_ros.entry.run_node`); SIGINT and SIGTERM
    close the bag."""
    run_node("vbi_recorder", RecorderNode, lambda executor, _: spin_in_slices(executor), args)


if __name__ == "__main__":
    main()

"""vbi_player: publishes a recorded bag back into a live graph (raw bytes, original types), like
``ros2 bag play``:

- ``rate``: playback speed relative to the recording (0 = as fast as the subscribers
  acknowledge);
- ``loop``: start again at the end;
- ``start_offset``: skip the first seconds of the bag [s] (at or past the bag's end: a start-up
  error naming its duration);
- ``topics``: play only these topics (empty: all; a filter matching none of the bag's topics is
  a start-up error naming them, topics not in the bag a warning);
- ``clock``: publish ``/clock`` at this rate [Hz] from the playback position on the bag's
  time line (0: off; the bag's own ``/clock``, if recorded, is then replayed instead), so nodes
  with ``use_sim_time`` follow the replay.

The messages due go out by batch: each Imu topic's in one call
(:class:`vbi_ros.batch.BatchPublisher`, the GIL released; rclpy per message without the C
extension), the other topics' one by one, in each topic's recorded order (topics interleave
within a :data:`WINDOW_NS` window). Publishers take the QoS profile recorded in the bag's
metadata (``offered_qos_profiles``; a latched estimate is replayed latched), else the topic
contract's. The topic names are the bag's;
remap them with ``--ros-args -r /vbi/odom:=/car2/odom``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import rclpy
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader, AnyReaderError
from rosgraph_msgs.msg import Clock

from vbi_core.errors import ConfigError, DataError
from vbi_core.io.messages import IMU_TYPE, typestore
from vbi_ros.batch import BatchPublisher, pack
from vbi_ros.entry import run_node, spin_once_until
from vbi_ros.publishing import PublishingNode
from vbi_ros.qos import CLOCK_QOS, profile_for
from vbi_ros.time import time_from_ns

from .recorder import message_class

#: Messages due within this much of the bag's time line [ns] go out together (one batch per
#: Imu topic): 5 ms, 41 samples of an 8192 Hz stream.
WINDOW_NS = 5_000_000
#: Messages published in one go at most (a burst within a reader's socket buffer, see the
#: simulator's MAX_BATCH); as fast as acknowledged (rate 0) the player waits for the readers'
#: acknowledgements every :data:`ACKED` messages.
BATCH = 256
ACKED = 2048


def recorded_profile(conn: Any) -> QoSProfile:
    """The QoS profile a bag's connection was offered with (its metadata), else the topic
    contract's."""
    profiles = list(getattr(conn.ext, "offered_qos_profiles", None) or [])
    if not profiles or isinstance(profiles, str):
        return profile_for(conn.topic)
    q = profiles[0]
    try:
        return QoSProfile(
            history=HistoryPolicy(q.history.value) if q.history.value in (1, 2) else HistoryPolicy.KEEP_LAST,
            depth=max(1, int(q.depth)),
            reliability=ReliabilityPolicy(q.reliability.value)
            if q.reliability.value in (1, 2)
            else ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy(q.durability.value)
            if q.durability.value in (1, 2)
            else DurabilityPolicy.VOLATILE,
        )
    except (AttributeError, ValueError):
        return profile_for(conn.topic)


class PlayerNode(PublishingNode):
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
        self.declare_parameter("loop", False, ParameterDescriptor(description="start again at the end"))
        self.declare_parameter(
            "start_offset",
            0.0,
            ParameterDescriptor(
                description="skip the bag's first seconds [s]",
                floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1e9, step=0.0)],
            ),
        )
        self.declare_parameter(
            "topics",
            [""],
            ParameterDescriptor(description="topics to play (empty: all)"),
        )
        self.declare_parameter(
            "clock",
            0.0,
            ParameterDescriptor(
                description="publish /clock at this rate from the playback position [Hz] (0 = off)",
                floating_point_range=[FloatingPointRange(from_value=0.0, to_value=10000.0, step=0.0)],
            ),
        )
        self.declare_parameter(
            "startup_wait", 5.0, ParameterDescriptor(description="seconds to wait for subscribers [s]")
        )
        self.path = Path(self.get_parameter("bag").value)
        self.rate = float(self.get_parameter("rate").value)
        self.loop = bool(self.get_parameter("loop").value)
        self.start_offset_ns = int(float(self.get_parameter("start_offset").value) * 1e9)
        self.clock_hz = float(self.get_parameter("clock").value)
        wanted = {t for t in self.get_parameter("topics").value if t}
        if not str(self.get_parameter("bag").value):
            raise ConfigError("bag must name a bag directory to play (-p bag:=DIR)")
        try:
            self.reader = AnyReader([self.path], default_typestore=typestore())
            self.reader.open()
        except (AnyReaderError, OSError) as err:
            raise DataError(f"cannot open bag {str(self.path)!r}: {err}") from err
        try:
            self.connections = self._selected(wanted)
        except ConfigError:
            self.reader.close()
            raise
        self.pubs: dict[str, Any] = {}
        self.batched: dict[str, BatchPublisher] = {}
        for c in self.connections:
            if c.topic in self.pubs:
                continue
            if c.msgtype == IMU_TYPE:
                self.batched[c.topic] = BatchPublisher(
                    self, message_class(c.msgtype), c.topic, recorded_profile(c)
                )
                self.pubs[c.topic] = self.batched[c.topic].publisher
            else:
                self.pubs[c.topic] = self.create_publisher(
                    message_class(c.msgtype), c.topic, recorded_profile(c)
                )
        self.pub_clock = self.create_publisher(Clock, "/clock", CLOCK_QOS) if self.clock_hz > 0 else None
        self.published = 0
        self.loops = 0
        self.start_publishing("vbi_player")
        self.get_logger().info(
            f"playing {self.path} ({len(self.pubs)} topics, rate {self.rate:g}"
            + (", loop" if self.loop else "")
            + (f", /clock at {self.clock_hz:g} Hz" if self.pub_clock is not None else "")
            + ")"
        )

    def _selected(self, wanted: set[str]) -> list[Any]:
        """The bag's connections to play: those of ``topics`` (all when empty) but ``/clock``
        when the player publishes its own. A selection that plays nothing is a
        :class:`~vbi_core.errors.ConfigError` (rosbags' ``messages(connections=[])`` would play
        every connection), and so is a ``start_offset`` at or past the bag's end."""
        topics = sorted({c.topic for c in self.reader.connections})
        selected = [
            c
            for c in self.reader.connections
            if (not wanted or c.topic in wanted) and not (self.clock_hz > 0 and c.topic == "/clock")
        ]
        if not selected and wanted:
            raise ConfigError(
                f"nothing to play in {str(self.path)!r}: topics {sorted(wanted)} match none of the"
                f" bag's topics {topics}"
                + (" (/clock is left out with clock > 0)" if self.clock_hz > 0 and "/clock" in wanted else "")
            )
        if not selected or self.reader.message_count == 0:
            raise ConfigError(
                f"nothing to play in {str(self.path)!r}: the bag holds no messages"
                + (" but /clock's, left out with clock > 0" if topics == ["/clock"] else "")
                + f" (its topics: {topics})"
            )
        if missing := sorted(wanted - set(topics)):
            self.get_logger().warning(f"topics {missing} are not in the bag (its topics: {topics})")
        if self.start_offset_ns >= self.reader.duration:
            raise ConfigError(
                f"nothing to play in {str(self.path)!r}: start_offset {self.start_offset_ns * 1e-9:g} s"
                f" is past the end of the bag (it lasts {self.reader.duration * 1e-9:.3g} s)"
            )
        return selected

    def publish_loop(self) -> None:
        try:
            end = time.monotonic() + float(self.get_parameter("startup_wait").value)
            imu = [p for t, p in self.pubs.items() if t.endswith("/imu")]
            while (
                time.monotonic() < end
                and not self.stopping()
                and not all(p.get_subscription_count() for p in imu)
            ):
                time.sleep(0.02)
            while not self.stopping():
                self._play_once(imu)
                self.loops += 1
                if not self.loop:
                    break
            for p in self.pubs.values():
                if self.stopping():
                    break
                p.wait_for_all_acked(rclpy.duration.Duration(seconds=5.0))
        finally:
            self.reader.close()

    def _play_once(self, imu: list[Any]) -> None:
        start = self.reader.start_time + self.start_offset_ns
        t_first: int | None = None
        last_clock = -(2**62)
        clock_step = int(1e9 / self.clock_hz) if self.clock_hz > 0 else 0
        wall0 = time.monotonic()
        window_end = -(2**62)
        pending: list[tuple[str, bytes]] = []
        unacked = 0
        for conn, stamp, raw in self.reader.messages(connections=self.connections, start=start):
            if self.stopping():
                return
            t_first = stamp if t_first is None else t_first
            clock_due = self.pub_clock is not None and stamp - last_clock >= clock_step
            full = len(pending) >= BATCH
            if pending and (clock_due or full or (self.rate > 0 and stamp > window_end)):
                self._flush(pending)
                unacked += len(pending)
                pending = []
                if self.rate == 0 and unacked >= ACKED:
                    unacked = 0
                    for p in imu:
                        p.wait_for_all_acked(rclpy.duration.Duration(seconds=2.0))
            if self.rate > 0 and stamp > window_end:
                window_end = stamp + WINDOW_NS
                delay = (stamp - t_first) * 1e-9 / self.rate - (time.monotonic() - wall0)
                if delay > 0.002:
                    time.sleep(delay)
            if clock_due and self.pub_clock is not None:
                self.pub_clock.publish(Clock(clock=time_from_ns(stamp)))
                last_clock = stamp
            pending.append((conn.topic, bytes(raw)))
        if pending and not self.stopping():
            self._flush(pending)
        if t_first is None and not self.stopping():
            self.get_logger().warning(
                f"played nothing: {sorted(self.pubs)} have no message after start_offset"
                f" {self.start_offset_ns * 1e-9:g} s (the bag lasts {self.reader.duration * 1e-9:.3g} s)"
            )

    def _flush(self, pending: list[tuple[str, bytes]]) -> None:
        """Publish ``pending`` (topic, message): each Imu topic's as one batch, the others' one
        by one, each topic in its order."""
        by_topic: dict[str, list[bytes]] = {}
        for topic, raw in pending:
            by_topic.setdefault(topic, []).append(raw)
        for topic, msgs in by_topic.items():
            if topic in self.batched:
                self.batched[topic].publish(*pack(msgs))
            else:
                for raw in msgs:
                    self.pubs[topic].publish(raw)
        self.published += len(pending)


def main(args: list[str] | None = None) -> None:
    """Entry point (:func:`vbi_ros.entry.run_node`)."""
    run_node(
        "vbi_player", PlayerNode, lambda executor, node: spin_once_until(executor, node.done.is_set), args
    )


if __name__ == "__main__":
    main()

"""vbi_recorder: records every pipeline topic into a rosbag2 bag, losslessly and without
re-serialisation (raw subscriptions), with rosbags.

It reads the shared ``config_file`` like every node (``storage``: MCAP by default, sqlite3 on
request) and records, in its namespace (``/vbi`` unless ``__ns`` / a launch file's
``namespace=``), every topic of ``vbi_core.io.messages.TOPICS``, plus ``/clock`` and
``/diagnostics``: ``gps/fix`` (sensor_msgs/NavSatFix) too when the drive has it, subscribed
best effort (:data:`vbi_ros.qos.GNSS_QOS`: it matches a GNSS driver's publisher of either
reliability), so that a recorded drive can be identified offline over a catalog whose bridges
are found by position. Each message's log time is the node's clock at reception: the data's clock
under ``use_sim_time`` (what the pipeline's launch file and demo set), the same time base as the
stamps. The metadata holds each topic's offered QoS profile (so a replay restores the latched
estimate); MCAP chunks can be compressed (``compression``: none, zstd, lz4).

The two axle streams are taken by batch on a 20 Hz steady timer
(:class:`vbi_ros.batch.StreamSet`: everything each reader holds in one call, the GIL
released; rclpy's raw callbacks without the C extension), stamped with the node's clock at the
take and their header stamps read vectorised; the other topics' raw callbacks (``raw=True``: no
deserialisation) take each message with its log time. Both queue what they took; one writer
thread appends it to the bag (a batch of an MCAP bag as one block of records,
:mod:`vbi_core.io.mcap_batch`, no Python call per message; compressing the chunks). Closing the
bag first writes everything queued.

SIGINT/SIGTERM: the recorder notes how far each axle stream had come, spins on until both
reached that point (what its readers already held; at most ``drain_timeout`` seconds), writes
nothing newer from the streams, and closes the bag.
"""

from __future__ import annotations

import errno
import importlib
import queue
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.task import Future
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from vbi_core.errors import DataError
from vbi_core.io.bag_writer import COMPRESSIONS, BagRecorder
from vbi_core.io.messages import GLOBAL_TOPICS, IMU_TYPE, TOPICS, header_stamp_ns
from vbi_core.io.packed import header_stamps_ns, split_packed
from vbi_ros.batch import StreamSet, pack
from vbi_ros.diagnostics import ERROR, OK, Heartbeat, Status
from vbi_ros.entry import run_node, spin_in_slices
from vbi_ros.parameters import DEFAULT_NAMESPACE, declare_pipeline_parameters
from vbi_ros.qos import profile_for
from vbi_ros.type_watch import TypeWatch

#: The compression of MCAP chunks unless told otherwise (docs/ros2.md gives the measurement).
DEFAULT_COMPRESSION = "zstd"
#: How often the axle streams are taken by batch [s].
TAKE_PERIOD_S = 0.05


def message_class(msgtype: str) -> Any:
    """``sensor_msgs/msg/Imu`` → the rclpy class."""
    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def default_bag_path() -> Path:
    return Path("bags") / time.strftime("vbi_%Y%m%d_%H%M%S")


def _qos_time(duration: Any) -> QosTime:
    sec, nsec = divmod(int(duration.nanoseconds), 1_000_000_000)
    return QosTime(sec=sec, nsec=nsec)


def offered_qos(profile: QoSProfile) -> Qos:
    """An rclpy profile as rosbag2's ``offered_qos_profiles`` entry."""
    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=_qos_time(profile.deadline),
        lifespan=_qos_time(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


class RecorderNode(Node):
    """Subscribe raw to every pipeline topic and write each message as received."""

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__("vbi_recorder", **kwargs)
        self.declare_parameter(
            "bag", "", ParameterDescriptor(description="bag directory to create (empty: bags/vbi_<time>)")
        )
        self.declare_parameter(
            "compression",
            DEFAULT_COMPRESSION,
            ParameterDescriptor(description=f"MCAP chunk compression: {', '.join(COMPRESSIONS)}"),
        )
        self.declare_parameter(
            "drain_timeout",
            3.0,
            ParameterDescriptor(
                description="at SIGINT/SIGTERM, seconds to take what the readers hold [s]",
                floating_point_range=[FloatingPointRange(from_value=0.0, to_value=60.0, step=0.0)],
            ),
        )
        self.cfg = cfg = declare_pipeline_parameters(self)
        path = self.get_parameter("bag").value or str(default_bag_path())
        compression = str(self.get_parameter("compression").value)
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.bag = BagRecorder(
            self.path, storage=cfg.storage, compression=compression if cfg.storage == "mcap" else "none"
        )
        self._lock = threading.Lock()
        self.closed = False
        #: (topic, log time [ns], raw message) from the callbacks and (topic, log time, data,
        #: offsets) batches from the streams' takes, to the writer thread; None ends it
        self._queue: queue.SimpleQueue[tuple[Any, ...] | None] = queue.SimpleQueue()
        self._bag_open, self._abandon = True, threading.Event()
        #: Why writing stopped (a full disk), else None; messages received after it: ``lost``.
        self.failure: str | None = None
        self.lost = 0
        self._write_thread = threading.Thread(
            target=self._write_queued, name="vbi_recorder_writer", daemon=True
        )
        self._clock = self.get_clock()
        topics = {self.resolve_topic_name(k): v for k, v in TOPICS.items()}
        topics.update(GLOBAL_TOPICS)
        self._streams = [t for t, v in topics.items() if v == IMU_TYPE]
        self._last_stamp: dict[str, int] = {}
        self._cut: int | None = None
        self._caught_up: Future = Future()
        self.after_stop = 0
        self.type_watch = TypeWatch(self, topics)
        #: The axle streams, taken by batch (:meth:`take_streams`)
        self.streams = StreamSet(self, message_class(IMU_TYPE), self._streams, profile_for(self._streams[0]))
        for topic, msgtype in topics.items():
            profile = profile_for(topic)
            self.bag.add_topic(topic, msgtype, offered_qos=[offered_qos(profile)])
            if topic not in self._streams:
                self.create_subscription(
                    message_class(msgtype), topic, self._writer(topic), profile, raw=True
                )
        self.create_timer(TAKE_PERIOD_S, self.take_streams, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._write_thread.start()
        self.heartbeat = Heartbeat(self, self._status)
        self.get_logger().info(
            f"recording {len(self.bag.counts)} topics to {self.path} ({cfg.storage}, {self.bag.compression})"
        )

    def _writer(self, topic: str) -> Any:
        """The raw callback of a topic other than the axle streams (those go by batch)."""

        def write(data: bytes) -> None:
            with self._lock:
                if self.closed:
                    return
                if self.failure is not None:
                    self.lost += 1
                    self._nothing_to_drain()
                    return
                self._queue.put((topic, self._clock.now().nanoseconds, data))

        return write

    def take_streams(self) -> None:
        """The timer: take the axle streams' batches and queue them (their log time the node's
        clock now), nothing newer than a stop's cut."""
        if not self.context.ok():  # shut down under the timer: nothing to take from
            return
        for topic, (data, offsets) in zip(self._streams, self.streams.take(), strict=True):
            if offsets.size > 1:
                self._queue_batch(topic, data, offsets)

    def _queue_batch(self, topic: str, data: bytes, offsets: NDArray[np.int64]) -> None:
        try:
            stamps = header_stamps_ns(data, offsets)
        except DataError:  # a message too short for a stamp: as the per-message path reads it
            stamps = np.array([header_stamp_ns(m) for m in split_packed(data, offsets)], dtype=np.int64)
        with self._lock:
            if self.closed:
                return
            if self.failure is not None:
                self.lost += stamps.size
                self._nothing_to_drain()
                return
            if self._cut is not None and not np.all(keep := stamps <= self._cut):  # past the stop
                self.after_stop += int(np.count_nonzero(~keep))
                if not np.any(keep):
                    return
                msgs = split_packed(data, offsets)
                data, offsets = pack([bytes(m) for m, k in zip(msgs, keep.tolist(), strict=True) if k])
                stamps = stamps[keep]
            self._last_stamp[topic] = int(stamps[-1])
            self._queue.put((topic, self._clock.now().nanoseconds, data, offsets))
            if self._cut is not None and self._drained():
                self._caught_up.set_result(True)

    def _write_queued(self) -> None:
        """The writer thread: append the queued messages to the bag until ``None``. The first
        write that fails (a full disk) ends the writing: what came before stays in the bag, what
        comes after is counted as lost (the node keeps running, its diagnostics say why)."""
        while (item := self._queue.get()) is not None and not self._abandon.is_set():
            n = 1 if len(item) == 3 else len(item[3]) - 1
            if self.failure is not None:
                with self._lock:
                    self.lost += n
                continue
            try:
                if len(item) == 3:
                    self.bag.write(*item)
                else:
                    self.bag.write_packed(*item)
            except Exception as err:  # a full disk (OSError) above all; the node keeps running
                with self._lock:
                    self.failure, self.lost = _failure(err), self.lost + n
                    self._nothing_to_drain()
                written = sum(self.bag.counts.values())
                self.get_logger().error(
                    f"writing to {self.path} failed: {self.failure}; recording stopped, the bag keeps "
                    f"the {written} messages written before (up to its last complete chunk)"
                )
        if self.lost:
            self.get_logger().error(f"{self.lost} message(s) could not be written to {self.path}")

    def _nothing_to_drain(self) -> None:
        """Writing has failed: a stop waits for no more of the streams (with ``_lock`` held)."""
        if self._cut is not None and not self._caught_up.done():
            self._caught_up.set_result(True)

    def _drained(self) -> bool:
        return not self._caught_up.done() and all(
            self._last_stamp.get(t, self._cut or 0) >= (self._cut or 0) for t in self._last_stamp
        )

    def _status(self) -> Status:
        counts = dict(self.bag.counts)
        values: dict[str, object] = {
            "bag": str(self.path),
            "messages": sum(counts.values()),
            "queued": self._queue.qsize(),
            "lost": self.lost,
        }
        values.update({t: n for t, n in counts.items()})
        if self.failure is not None:
            return ERROR, f"not recording: {self.failure}", values
        return OK, "closed" if self.closed else f"recording to {self.path}", values

    def shutdown_gracefully(self, executor: Any) -> None:
        """Take what the readers already hold, up to the point the axle streams had reached
        (both axles alike), then close the bag."""
        self.take_streams()  # what the readers hold now counts as come
        with self._lock:
            self._cut = max(self._last_stamp.values(), default=None)
            if self._cut is None or self.failure is not None or self._drained():
                self._caught_up.set_result(True)
        timeout = float(self.get_parameter("drain_timeout").value)
        executor.spin_until_future_complete(self._caught_up, timeout_sec=timeout)
        executor.spin_once(timeout_sec=0.05)  # the latched and low-rate topics' last messages
        self.close()

    def close(self) -> None:
        """Stop taking messages, write what is queued, close the bag. A second call while the
        queue is still being written (a second Ctrl-C interrupted the first) drops the rest."""
        with self._lock:
            if self.closed:
                self._abandon.set()
            else:
                self.closed = True
                self._queue.put(None)
        if self._write_thread.ident is not None:
            self._write_thread.join()
        with self._lock:
            if not self._bag_open:
                return
            self._bag_open = False
            n = sum(self.bag.counts.values())
            try:
                self.bag.close()
            except OSError as err:  # the footer and metadata.yaml could not be written
                self.failure = self.failure or _failure(err)
                self.get_logger().error(
                    f"bag {self.path} could not be closed: {_failure(err)}; its {n} messages up to the "
                    "last complete chunk stay readable (`vbi identify` salvages an unclosed MCAP bag)"
                )
            else:
                self.get_logger().info(f"bag closed: {self.path} ({n} messages)")

    @property
    def exit_code(self) -> int:
        """1 once the bag could not be written whole (:attr:`failure`), else 0."""
        return 0 if self.failure is None else 1

    def destroy_node(self) -> None:
        self.close()
        self.streams.destroy()
        super().destroy_node()


def _failure(err: Exception) -> str:
    """What a failed write says to the operator."""
    if isinstance(err, OSError) and err.errno == errno.ENOSPC:
        return f"the disk is full ({err.strerror})"
    if isinstance(err, OSError) and err.errno:
        return f"{err.strerror or err} ({errno.errorcode.get(err.errno, err.errno)})"
    return f"{type(err).__name__}: {err}"


def main(args: list[str] | None = None) -> None:
    """Entry point (:func:`vbi_ros.entry.run_node`); SIGINT and SIGTERM drain and close the bag;
    exit code 1 when the bag could not be written whole (a full disk)."""
    run_node("vbi_recorder", RecorderNode, lambda executor, _: spin_in_slices(executor), args)


if __name__ == "__main__":
    main()

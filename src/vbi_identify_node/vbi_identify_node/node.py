"""vbi_identify_node: buffers each bridge crossing and publishes its damping estimate.

Raw (undeserialised) subscriptions take both axle Imu streams and the odometry; a 20 Hz timer
decodes what arrived and feeds a :class:`vbi_core.assembler.CrossingAssembler` (the same code as
the offline ``vbi identify BAG``). Each complete crossing is identified on a worker thread, off the
executor, and published on ``damping_estimate`` (vbi_interfaces/DampingEstimate) with a
``diagnostics`` entry. An incomplete crossing (gaps, axles out of line, no odometry) is published
as ``STATUS_REJECTED`` with the reason; the node keeps running.
"""

from __future__ import annotations

import math
import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import Imu

from vbi_core import VbiError
from vbi_core.identification import DampingEstimate as Estimate
from vbi_core.io.assembler import AssembledCrossing
from vbi_core.io.messages import IMU_TYPE, ODOM_TYPE
from vbi_core.pipeline.offline import identify_crossing, rejected
from vbi_interfaces.msg import DampingEstimate
from vbi_ros.entry import run_node, spin_in_slices
from vbi_ros.parameters import declare_pipeline_parameters
from vbi_ros.qos import LATCHED_QOS, ODOM_QOS, SENSOR_QOS
from vbi_ros.time import time_from_seconds
from vbi_ros.type_watch import TypeWatch

#: Seconds without any message after which an open crossing is closed (as incomplete if it is).
IDLE_CLOSE_S = 3.0
STATUS = {
    "ok": DampingEstimate.STATUS_OK,
    "low_confidence": DampingEstimate.STATUS_LOW_CONFIDENCE,
    "rejected": DampingEstimate.STATUS_REJECTED,
}


def to_message(
    est: Estimate, crossing: AssembledCrossing | None, bridge_name: str, stamp: Time
) -> DampingEstimate:
    """The ROS message of a :class:`vbi_core.DampingEstimate`."""
    msg = DampingEstimate()
    msg.header.stamp = stamp
    msg.header.frame_id = bridge_name
    msg.crossing_start = time_from_seconds(est.enter_time)
    msg.crossing_end = time_from_seconds(est.exit_time)
    msg.speed = float(est.speed)
    msg.samples = crossing.samples if crossing else 0
    msg.damping = float(est.damping)
    msg.damping_refined = float(est.damping_refined)
    msg.stiffness_factor = math.nan
    msg.grid = [float(v) for v in est.grid]
    msg.error = [float(v) for v in est.error]
    msg.depth = float(est.depth)
    msg.sharpness = float(est.sharpness)
    msg.dynamic_fraction = float(est.dynamic_fraction)
    msg.status = STATUS[est.status]
    msg.reason = est.reason
    return msg


class IdentifyNode(Node):
    """Crossing detection, buffering and identification."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("vbi_identify_node", **kwargs)
        self.cfg = cfg = declare_pipeline_parameters(self)
        self.assembler = cfg.assembler()
        self._lock = threading.Lock()
        self._front: list[bytes] = []
        self._rear: list[bytes] = []
        self._odom: list[bytes] = []
        self.received = [0, 0, 0]
        self.malformed = 0
        self._discarded_reported = 0
        self._last_data = time.monotonic()
        self._idle_closed = True
        self.estimates: list[tuple[AssembledCrossing, Estimate]] = []
        self.latencies: list[float] = []
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="vbi_identify")
        self._jobs: list[Future[None]] = []
        self.create_subscription(Imu, cfg.topic("axle_front/imu"), self._on_front, SENSOR_QOS, raw=True)
        self.create_subscription(Imu, cfg.topic("axle_rear/imu"), self._on_rear, SENSOR_QOS, raw=True)
        self.create_subscription(Odometry, cfg.topic("odom"), self._on_odom, ODOM_QOS, raw=True)
        self.pub = self.create_publisher(DampingEstimate, cfg.topic("damping_estimate"), LATCHED_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, cfg.topic("diagnostics"), LATCHED_QOS)
        self.create_timer(0.05, self._process)
        self.type_watch = TypeWatch(
            self,
            {
                cfg.topic("axle_front/imu"): IMU_TYPE,
                cfg.topic("axle_rear/imu"): IMU_TYPE,
                cfg.topic("odom"): ODOM_TYPE,
            },
        )
        self.get_logger().info(
            f"watching {cfg.scenario.bridge.span:g} m bridge at odom x = {cfg.bridge_start:g} m "
            f"on {cfg.topic('axle_front/imu')}, {cfg.topic('axle_rear/imu')}, {cfg.topic('odom')}"
        )

    def _on_front(self, data: bytes) -> None:
        with self._lock:
            self._front.append(data)

    def _on_rear(self, data: bytes) -> None:
        with self._lock:
            self._rear.append(data)

    def _on_odom(self, data: bytes) -> None:
        with self._lock:
            self._odom.append(data)

    def _process(self) -> None:
        with self._lock:
            front, rear, odom = self._front, self._rear, self._odom
            self._front, self._rear, self._odom = [], [], []
        self.received[0] += len(front)
        self.received[1] += len(rear)
        self.received[2] += len(odom)
        now = time.monotonic()
        if front or rear or odom:
            self._last_data, self._idle_closed = now, False
        elif not self._idle_closed and now - self._last_data > IDLE_CLOSE_S:
            # the streams stopped: a crossing still waiting for samples will not get them
            self._idle_closed = True
            for crossing in self.assembler.finish():
                self._jobs.append(self._pool.submit(self._identify, crossing, now))
            return
        try:
            bad = self.assembler.add_serialized(front, rear, odom)
            if bad:
                self.malformed += bad
                self.get_logger().warning(
                    f"skipped {bad} malformed message(s) ({self.malformed} so far); "
                    "a crossing they belong to is rejected for the missing samples"
                )
            if self.assembler.discarded > self._discarded_reported:
                self._discarded_reported = self.assembler.discarded
                self.get_logger().warning(
                    f"Imu samples without odometry on {self.cfg.topic('odom')}: "
                    f"{self.assembler.discarded} discarded so far (only the last 10 s are kept)",
                    throttle_duration_sec=5.0,
                )
            crossings = self.assembler.poll()
        except Exception as err:  # a bug must not stop the node: report, reset, go on
            self.get_logger().error(f"crossing detection failed, buffers reset: {err!r}")
            self.assembler = self.cfg.assembler()
            return
        for crossing in crossings:
            self._jobs.append(self._pool.submit(self._identify, crossing, time.monotonic()))

    def _identify(self, crossing: AssembledCrossing, t_ready: float) -> None:
        try:
            est = identify_crossing(crossing, self.cfg)
        except VbiError as err:  # identify_crossing maps these already; belt and braces
            est = rejected(str(err), crossing)
        except Exception as err:  # a bug must not stop the node
            self.get_logger().error(f"identification crashed: {err!r}")
            est = rejected(f"internal error: {err!r}", crossing)
        self._publish(est, crossing, t_ready)

    def _publish(self, est: Estimate, crossing: AssembledCrossing | None, t_ready: float) -> None:
        stamp = self.get_clock().now().to_msg()
        self.pub.publish(to_message(est, crossing, f"bridge_{self.cfg.scenario.bridge.span:g}m", stamp))
        latency = time.monotonic() - t_ready
        self.latencies.append(latency)
        if crossing is not None:
            self.estimates.append((crossing, est))
        level = {"ok": DiagnosticStatus.OK, "low_confidence": DiagnosticStatus.WARN}.get(
            est.status, DiagnosticStatus.ERROR
        )
        diag = DiagnosticArray()
        diag.header.stamp = stamp
        diag.status = [
            DiagnosticStatus(
                level=level,
                name="vbi_identify_node: crossing",
                message=est.status + (f": {est.reason}" if est.reason else ""),
                hardware_id="instrumented_vehicle",
                values=[
                    KeyValue(key="crossing", value=str(crossing.index if crossing else -1)),
                    KeyValue(key="samples", value=str(crossing.samples if crossing else 0)),
                    KeyValue(key="damping_refined", value=f"{est.damping_refined:.6f}"),
                    KeyValue(key="latency_s", value=f"{latency:.3f}"),
                    KeyValue(key="received_front_rear_odom", value=",".join(map(str, self.received))),
                    KeyValue(key="malformed_messages", value=str(self.malformed)),
                ],
            )
        ]
        self.pub_diag.publish(diag)
        self.get_logger().info(
            f"crossing {crossing.index if crossing else '-'}: {est.status}, xi = "
            f"{100 * est.damping_refined:.3f} % {('(' + est.reason + ')') if est.reason else ''}"
        )

    def flush(self) -> None:
        """Process what has arrived and close an open crossing (end of a replay)."""
        self._process()
        for crossing in self.assembler.finish():
            self._jobs.append(self._pool.submit(self._identify, crossing, time.monotonic()))
        self.wait_idle()

    def wait_idle(self, timeout: float = 30.0) -> None:
        """Wait for the running identifications."""
        end = time.monotonic() + timeout
        for job in list(self._jobs):
            job.result(timeout=max(0.0, end - time.monotonic()))

    def destroy_node(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=False)
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point (ros2/demos template, :func:`vbi_ros.entry.run_node`)."""
    run_node("vbi_identify_node", IdentifyNode, lambda executor, _: spin_in_slices(executor), args)


if __name__ == "__main__":
    main()

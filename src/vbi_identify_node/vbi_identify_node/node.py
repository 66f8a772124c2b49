"""vbi_identify_node: buffers each bridge crossing and publishes its damping estimate.

In its namespace (``/vbi`` by default), a 20 Hz timer takes both axle Imu streams by batch
(:class:`vbi_ros.batch.StreamSet`), decodes them vectorised with the odometry (``odom``) into a
:class:`vbi_core.io.assembler.CrossingAssembler` (as ``vbi identify BAG`` does). Each complete
crossing is identified on a worker thread at nice ``identification_nice`` (-10: its latency is
its CPU time; below 0 needs CAP_SYS_NICE or root, else a warning), and published latched:

- ``damping_estimate`` (vbi_interfaces/DampingEstimate), stamped with the crossing's end on the
  data's clock, ``frame_id`` ``bridge``, with the crossing index;
- ``bridge_estimate`` (vbi_interfaces/BridgeEstimate): the running fused estimate of the bridge
  over the crossings since start or ``~/reset`` (their likelihoods fused by one
  :class:`~vbi_core.identification.fusion.Fusion`, once per crossing);
- ``road_profile/front``, ``road_profile/rear`` (nav_msgs/Path, frame ``bridge``: x the road
  position [m], z the estimated road elevation [m]) at the identified damping (paper Figs. 7–8).

With ``bridge_catalog`` every catalogued bridge is cut and identified (``bridge_id`` its id, one
fused estimate each); ``store`` writes every estimate to an estimate store (issue 26). An
incomplete crossing (gaps, axles out of line, no odometry) is published as ``STATUS_REJECTED``
with the reason; the node keeps running. Services (std_srvs/Trigger): ``~/reset`` drops the
buffers and the fused estimates, ``~/flush`` identifies the open crossing now if the rear axle
has left the bridge (else it answers what is missing). A 1 Hz status goes to ``/diagnostics``.
:data:`RUNTIME` (``lowpass``, ``ok_width``, ``mismatch_threshold``) may change at run time (the
next crossing and the fused estimate use them); every other pipeline parameter is read-only.
"""

from __future__ import annotations

import os
import re
import threading
import time
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future as RclpyFuture
from sensor_msgs.msg import Imu
from std_srvs.srv import Trigger

from vbi_core import VbiError
from vbi_core.identification import DampingEstimate as Estimate
from vbi_core.identification.fusion import Fusion
from vbi_core.io.assembler import AssembledCrossing
from vbi_core.io.messages import IMU_TYPE, ODOM_TYPE
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_crossing, rejected, warm_up
from vbi_interfaces.msg import BridgeEstimate, DampingEstimate
from vbi_ros.batch import StreamSet
from vbi_ros.diagnostics import ERROR, OK, WARN, Heartbeat, Status
from vbi_ros.entry import run_node, spin_in_slices
from vbi_ros.parameters import DEFAULT_NAMESPACE, declare_pipeline_parameters
from vbi_ros.qos import LATCHED_QOS, ODOM_QOS, SENSOR_QOS
from vbi_ros.store import StoreWriter
from vbi_ros.type_watch import TypeWatch

from .bridges import BridgeFusions, GnssFeed, watching
from .idle import IdleWatch
from .messages import bridge_id, bridge_message, publish_profiles, to_message

#: Parameters applied at run time (``ros2 param set``).
RUNTIME = ("lowpass", "ok_width", "mismatch_threshold")
#: How long an identification has the process to itself [s] (messages wait in the queues).
PRIORITY_S = 0.4
#: Default nice value of the identification thread (latency = CPU time; bench_pipeline.py).
IDENTIFICATION_NICE = -10
#: Crossings (~2 MB each with their records) and latencies kept; all grew RSS ~200 MB / 10 min.
KEPT = 16
_MISSING = re.compile(r"(\d+) (?:front|rear)-axle sample\(s\) missing")


class IdentifyNode(Node):
    """Crossing detection, buffering and identification."""

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__("vbi_identify_node", **kwargs)
        self.declare_parameter(
            "publish_profiles",
            True,
            ParameterDescriptor(description="publish the estimated road profiles under both wheels"),
        )
        self.declare_parameter(
            "identification_nice",
            IDENTIFICATION_NICE,
            ParameterDescriptor(
                description=(
                    "nice value of the identification thread (Linux; below 0 needs CAP_SYS_NICE or "
                    "root, else a warning and the process's own): it takes the CPU from the "
                    "reception, the recorder and other work of its session while it identifies"
                ),
                integer_range=[IntegerRange(from_value=-20, to_value=19, step=1)],
                read_only=True,
            ),
        )
        self.cfg = cfg = declare_pipeline_parameters(self, runtime=RUNTIME, apply=self._apply)
        self.bridge = bridge_id(cfg)
        self.assembler = cfg.route_assembler()
        self._lock = threading.Lock()
        self._odom: list[bytes] = []
        self.received = [0, 0, 0]
        self.peak_batch = 0
        self.malformed = 0
        self.missing_samples = 0
        self._discarded_reported = 0
        self._generation = 0
        self.estimates: deque[tuple[AssembledCrossing, Estimate]] = deque(maxlen=KEPT)
        #: The fused estimate of each bridge: fused when a crossing is added, cleared by ``~/reset``.
        self.fusions = BridgeFusions(cfg)
        self.store = StoreWriter(self)
        self._fusion_lock = threading.Lock()
        self.latencies: deque[float] = deque(maxlen=KEPT)
        self.last: tuple[int, str, str] | None = None
        self.identification_nice: int | None = None  # the thread's, once set (None: not settable)
        self.last_cpu = 0.0  # CPU time of the last identification [s]
        self._pool = ThreadPoolExecutor(
            max_workers=1, thread_name_prefix="vbi_identify", initializer=self._set_priority
        )
        self._jobs: list[Future[None]] = []
        self._wake = RclpyFuture()
        self._started: float | None = None  # when the running identification started
        self.streams = StreamSet(self, Imu, ("axle_front/imu", "axle_rear/imu"), SENSOR_QOS)
        self.create_subscription(Odometry, "odom", self._on_odom, ODOM_QOS, raw=True)
        self.gnss = GnssFeed(self, cfg)  # gps/fix when the bridges are found by position
        self.pub = self.create_publisher(DampingEstimate, "damping_estimate", LATCHED_QOS)
        self.pub_bridge = self.create_publisher(BridgeEstimate, "bridge_estimate", LATCHED_QOS)
        self.pub_profiles = (
            self.create_publisher(Path, "road_profile/front", LATCHED_QOS),
            self.create_publisher(Path, "road_profile/rear", LATCHED_QOS),
        )
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_service(Trigger, "~/flush", self._on_flush)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.05, self._process, clock=steady)
        self.heartbeat = Heartbeat(self, self._status)
        topics = [self.resolve_topic_name(t) for t in ("axle_front/imu", "axle_rear/imu", "odom")]
        self.idle = IdleWatch(self, topics[:2], self.get_logger().info)
        self.type_watch = TypeWatch(self, dict(zip(topics, (IMU_TYPE, IMU_TYPE, ODOM_TYPE), strict=True)))
        self.get_logger().info(f"watching {watching(cfg)} on {', '.join(topics)}")
        # listening first (a restarted node must hear the next crossing), then the warm-up on the
        # identification thread, while the messages wait in the subscriptions' queues
        self._pool.submit(self._warm_up, cfg)

    @property
    def fusion(self) -> Fusion:  # the fused estimate of the bridge crossed last
        return self.fusions.last

    def _set_priority(self) -> None:
        """The identification thread's initializer: its nice value (``identification_nice``)."""
        want = int(self.get_parameter("identification_nice").value)
        try:
            os.setpriority(os.PRIO_PROCESS, tid := threading.get_native_id(), want)
            self.identification_nice = os.getpriority(os.PRIO_PROCESS, tid)
        except (OSError, AttributeError) as err:  # EACCES without CAP_SYS_NICE; no setpriority
            msg = f"could not give the identification thread nice {want} ({err}): it keeps the process's"
            self.get_logger().warning(f"{msg} (grant CAP_SYS_NICE, or set identification_nice 0)")

    def _warm_up(self, cfg: PipelineConfig) -> None:
        """:func:`warm_up` at no more priority than the process's (at -10 it starved the streams)."""
        tid, nice = threading.get_native_id(), self.identification_nice  # nice None: not settable
        if nice is not None and nice < (pid_nice := os.getpriority(os.PRIO_PROCESS, os.getpid())):
            os.setpriority(os.PRIO_PROCESS, tid, pid_nice)  # less priority: always permitted
        warm_up(cfg)  # a failure: the thread keeps the process's priority, the error its future
        os.setpriority(os.PRIO_PROCESS, tid, os.getpriority(os.PRIO_PROCESS, tid) if nice is None else nice)

    def _apply(self, cfg: PipelineConfig) -> None:
        """A run-time change (:data:`RUNTIME`): the next identification (and the fused estimate,
        for ``ok_width``) uses it."""
        self.cfg = cfg
        with self._fusion_lock:
            self.fusions.set_ok_width(cfg.ok_width)
        now = ", ".join(f"{name} = {getattr(cfg, name):g}" for name in RUNTIME)
        self.get_logger().info(f"now {now}")

    def _on_front(self, data: bytes) -> None:
        self.streams.feed(0, data)

    def _on_rear(self, data: bytes) -> None:
        self.streams.feed(1, data)

    def _on_odom(self, data: bytes) -> None:
        with self._lock:
            self._odom.append(data)

    def _status(self) -> Status:
        with self._lock:
            pending = (*self.streams.fed(), len(self._odom))
        values: dict[str, object] = {
            "received_front": self.received[0],
            "received_rear": self.received[1],
            "received_odom": self.received[2],
            "queue_front_rear_odom": ",".join(map(str, pending)),
            "largest_drain": self.peak_batch,
            "identifications_running": sum(not j.done() for j in self._jobs),
            "identification_nice": "" if self.identification_nice is None else self.identification_nice,
            "malformed_messages": self.malformed,
            "samples_missing": self.missing_samples,
            "samples_without_odometry": self.assembler.discarded,
            "lowpass_hz": self.cfg.lowpass,
            "ok_width": self.cfg.ok_width,
            "mismatch_threshold": self.cfg.mismatch_threshold,
        }
        if self.last is None:
            return OK, "waiting for the first crossing", values
        index, status, reason = self.last
        values.update({"last_crossing": index, "last_status": status, "last_reason": reason})
        values["last_latency_s"] = f"{self.latencies[-1]:.3f}" if self.latencies else ""
        values["last_cpu_s"] = f"{self.last_cpu:.3f}"
        with self._fusion_lock:
            n = self.fusion.current() if len(self.fusion) else None
        if n is not None:
            values.update({"fused_damping": f"{n.damping:.6f}", "fused_n_used": n.n_used})
        level = {"ok": OK, "low_confidence": WARN}.get(status, ERROR)
        return level, f"crossing {index}: {status}" + (f": {reason}" if reason else ""), values

    def _process(self) -> None:
        if not self.context.ok():  # shut down under the timer: nothing to take from
            return
        with self._lock:
            odom, self._odom = self._odom, []
        batches = self.streams.take()
        n_front, n_rear = (len(offsets) - 1 for _, offsets in batches)
        self.received[0] += n_front
        self.received[1] += n_rear
        self.received[2] += len(odom)
        self.peak_batch = max(self.peak_batch, n_front, n_rear)
        now = time.monotonic()
        if n_front or n_rear or odom:
            self.idle.data(now)
        elif self.idle.poll(now):  # the streams stopped: an open crossing will not get its samples
            self._submit(self.assembler.finish(), now)
            return
        try:
            self.gnss.feed(self.assembler)
            bad = sum(self.assembler.add_imu_packed(axle, *b) for axle, b in enumerate(batches))
            bad += self.assembler.add_serialized([], [], odom)
            if bad:
                self.malformed += bad
                self.get_logger().warning(
                    f"skipped {bad} malformed message(s) ({self.malformed} so far); "
                    "a crossing they belong to is rejected for the missing samples"
                )
            if self.assembler.discarded > self._discarded_reported:
                self._discarded_reported = self.assembler.discarded
                self.get_logger().warning(
                    f"Imu samples without odometry on {self.resolve_topic_name('odom')}: "
                    f"{self.assembler.discarded} discarded so far (only the last 10 s are kept)",
                    throttle_duration_sec=5.0,
                )
            crossings = self.assembler.poll()
        except Exception as err:  # a bug must not stop the node: report, reset, go on
            self.get_logger().error(f"crossing detection failed, buffers reset: {err!r}")
            self.assembler = self.cfg.route_assembler()
            return
        self._submit(crossings, time.monotonic())

    def _submit(self, crossings: list[AssembledCrossing], t_ready: float) -> None:
        gen = self._generation
        for crossing in crossings:
            self._jobs.append(self._pool.submit(self._identify, crossing, t_ready, gen))
        self._jobs = [j for j in self._jobs if not j.done()]
        if crossings:
            self._started = time.monotonic()  # priority from now, before the worker has the GIL
            if not self._wake.done():
                self._wake.set_result(None)  # the spin returns and gives the identification priority

    def wake_future(self) -> RclpyFuture:
        """What the spin waits for: completed when a crossing is submitted (:func:`spin_in_slices`)."""
        if self._wake.done():
            self._wake = RclpyFuture()
        return self._wake

    def priority_left(self) -> float:
        """Seconds the running identification still has priority (:data:`PRIORITY_S`)."""
        started = self._started
        return 0.0 if started is None else max(0.0, started + PRIORITY_S - time.monotonic())

    def _identify(self, crossing: AssembledCrossing, t_ready: float, generation: int = 0) -> None:
        cfg = self.cfg
        self._started = time.monotonic()
        cpu0 = time.thread_time()
        try:
            est = identify_crossing(crossing, cfg)
        except VbiError as err:  # identify_crossing maps these already; belt and braces
            est = rejected(str(err), crossing)
        except Exception as err:  # a bug must not stop the node
            self.get_logger().error(f"identification crashed: {err!r}")
            est = rejected(f"internal error: {err!r}", crossing)
        finally:
            self._started = None
        self._publish(est, crossing, t_ready, generation, time.thread_time() - cpu0)
        if est.status != "rejected" and self.get_parameter("publish_profiles").value:
            publish_profiles(self.pub_profiles, crossing, est, cfg, self.get_logger())

    def _publish(
        self,
        est: Estimate,
        crossing: AssembledCrossing | None,
        t_ready: float,
        generation: int = 0,
        cpu: float = 0.0,
    ) -> None:
        bridge = self.cfg.bridge_name(crossing.bridge_id) if crossing is not None else self.bridge
        msg = to_message(est, crossing, bridge)
        self.pub.publish(msg)
        latency = time.monotonic() - t_ready
        if crossing is not None:
            self.store.write(est, bridge=bridge, index=crossing.index, end_ns=crossing.end_ns)
            self.estimates.append((crossing, est))
        self.missing_samples += sum(int(m) for m in _MISSING.findall(est.reason))
        index = crossing.index if crossing else -1
        self.last = (index, est.status, est.reason)
        self.latencies.append(latency)
        self.last_cpu = cpu
        with self._fusion_lock:
            if generation == self._generation:
                self._publish_fused(msg.header.stamp, self.fusions.add(bridge, est))
        self.heartbeat.publish()
        self.get_logger().info(
            f"crossing {index if crossing else '-'}: {est.status}, xi = "
            f"{100 * est.damping_refined:.3f} % {('(' + est.reason + ')') if est.reason else ''}"
        )

    def _publish_fused(self, stamp: Time, bridge: str | None = None) -> None:
        """Publish the fused estimate of ``bridge`` (default: all; with the fusion lock held)."""
        for bid, fusion in self.fusions.by_bridge.items():
            if bridge is None or bid == bridge:
                self.pub_bridge.publish(bridge_message(fusion.current(), bid, stamp))

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """``~/reset``: drop the buffered streams, any open crossing and the fused estimate."""
        with self._lock:
            self._odom = []
        self.streams.drop()
        with self._fusion_lock:
            self._generation += 1
            dropped = self.fusions.reset()
            self._publish_fused(Time())
        self.assembler = self.cfg.route_assembler()
        self.idle.closed = True
        self.last = None
        response.success = True
        response.message = f"buffers dropped, fused estimate of {dropped} crossing(s) cleared"
        self.get_logger().info(f"reset: {response.message}")
        return response

    def _on_flush(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """``~/flush``: take what has arrived, close the open crossing and identify it now when
        its data suffice (the rear axle has left the bridge; its run-out may be missing);
        otherwise answer what is missing and keep it open."""
        self._process()
        crossings, missing = self.assembler.flush()
        self.idle.closed = self.idle.closed or not missing
        self._submit(crossings, time.monotonic())
        identifying = f"identifying crossing(s) {', '.join(str(c.index) for c in crossings)}"
        response.success = bool(crossings) and not missing
        if missing:
            response.message = f"the open crossing lacks data ({missing}), kept open" + (
                f"; {identifying}" if crossings else ""
            )
        else:
            response.message = identifying if crossings else "no open crossing"
        return response

    def flush(self) -> None:
        """Process what has arrived and close an open crossing (end of a replay), then wait."""
        self._process()
        self._submit(self.assembler.finish(), time.monotonic())
        self.wait_idle()

    def wait_idle(self, timeout: float = 30.0) -> None:
        """Wait for the running identifications."""
        end = time.monotonic() + timeout
        for job in list(self._jobs):
            job.result(timeout=max(0.0, end - time.monotonic()))

    def destroy_node(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=False)
        self.streams.destroy()
        self.store.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point (:func:`vbi_ros.entry.run_node`)."""
    run_node(
        "vbi_identify_node",
        IdentifyNode,
        lambda executor, node: spin_in_slices(executor, yielding=node),
        args,
    )


if __name__ == "__main__":
    main()

"""vbi_sim_node: emulates the instrumented vehicle (SPEC §4).

Simulates each crossing with :func:`vbi_core.simulate_crossing` and publishes, in its namespace
(``/vbi`` unless ``__ns`` or a launch file's ``namespace=`` says otherwise), with the sample times
as stamps (the data's clock, from ``start_stamp`` (0) at the first sample; also published on
``/clock``, ahead of each batch of samples, so that nodes with ``use_sim_time`` share it):

- ``axle_front/imu``, ``axle_rear/imu`` (sensor_msgs/Imu, REP 145, one per sample, 8192 Hz);
- ``odom`` (nav_msgs/Odometry, 100 Hz): front-axle distance from the start of the drive, speed;
- ``truth/damping`` (std_msgs/Float64, latched) and ``truth/midspan_displacement``
  (geometry_msgs/Vector3Stamped, z [m], 100 Hz): the ground truth.

With ``bridge_catalog`` each crossing drives the catalog's route: every catalogued bridge with
an ``entrance``, in turn, the odometry and the clock running on
(:mod:`vbi_core.pipeline.route_drive`; ``truth/damping`` is each bridge's as its drive starts).

The Imu samples due go out by batch (:class:`vbi_ros.batch.BatchPublisher`: one call per
stream, the GIL released; rclpy per message without the C extension), the odometry and truth
of those samples after them. At ``real_time_factor`` 0 it publishes as fast as its readers
acknowledge, in chunks, yielding between them;
``real_time_factor`` may be changed at run time (``ros2 param set``), every other parameter is
read-only. A 1 Hz status goes to ``/diagnostics``. SIGINT/SIGTERM stop the publishing thread
before the context goes (no publish on an invalid context).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import rclpy
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy._rclpy_pybind11 import RCLError
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64

from vbi_core import VbiError
from vbi_core._blas import one_blas_thread
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.route_drive import RouteDrive, route_drive, route_segments
from vbi_ros.batch import BatchPublisher, pack
from vbi_ros.diagnostics import OK, Heartbeat, Status
from vbi_ros.entry import run_node, spin_once_until
from vbi_ros.parameters import DEFAULT_NAMESPACE, declare_pipeline_parameters
from vbi_ros.publishing import PublishingNode
from vbi_ros.qos import CLOCK_QOS, LATCHED_QOS, ODOM_QOS, SENSOR_QOS
from vbi_ros.time import time_from_ns

CHUNK = 128  # samples published between yields when as fast as possible (see MAX_BATCH)
#: At most this many samples of a stream per publish call: a pace fallen behind (a busy machine)
#: catches up in steps (at most 3x real time), and a burst of both streams (about 100 KB) stays
#: within a reader's socket buffer (the OS's 208 KB, which the profile keeps).
MAX_BATCH = 128
#: At real time, a pace fallen behind by more than this [s of wall time] (the process stopped or
#: descheduled that long) resumes at real time from where it stopped instead of catching up: a
#: catch-up burst of seconds at 3x real time outran a busy reader's socket buffer faster than the
#: writer's 2 s history could repair it (the stalled-stream fault test lost 547 and 2965 samples).
CATCH_UP_S = 0.25
#: As fast as possible, the samples published at most ahead of the readers' acknowledgements
#: (a reliable KEEP_LAST history of 16384 drops what a reader has not acknowledged beyond it).
AHEAD = 4096
#: A batch's publish calls longer than this [s] count as the writer being held (by a reader).
HELD_CALL_S = 0.1
#: A batch's publish calls taking longer than this [s] per sample are stalls: a writer blocked
#: by a dead reader (Fast DDS's shared-memory port mutex times out after 2 x 1 s per sample); a
#: reader joining holds it < 1 s, a reader behind by its whole history <= 0.1 s per sample (the
#: reliable writer's max_blocking_time).
STALL_S = 1.5


class SimNode(PublishingNode):
    """The simulated instrumented vehicle."""

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("namespace", DEFAULT_NAMESPACE)
        super().__init__("vbi_sim_node", **kwargs)
        self.declare_parameter(
            "exit_when_done",
            False,
            ParameterDescriptor(description="shut the process down after the last crossing"),
        )
        self.declare_parameter(
            "startup_wait",
            5.0,
            ParameterDescriptor(
                description="seconds to wait for Imu subscribers before publishing [s]",
                floating_point_range=[FloatingPointRange(from_value=0.0, to_value=600.0, step=0.0)],
            ),
        )
        self.declare_parameter(
            "subscribers",
            1,
            ParameterDescriptor(
                description="Imu subscribers (per axle) to wait for, up to startup_wait, before publishing",
                integer_range=[IntegerRange(from_value=0, to_value=100, step=1)],
            ),
        )
        self.declare_parameter(
            "start_stamp",
            0.0,
            ParameterDescriptor(
                description=(
                    "stamp of the drive's first sample [s]: 0, the simulation's clock; an epoch time "
                    "(e.g. 1.8e9) stamps the data as a real vehicle's clock would"
                ),
                floating_point_range=[FloatingPointRange(from_value=0.0, to_value=4.0e9, step=0.0)],
                read_only=True,
            ),
        )
        self.cfg = declare_pipeline_parameters(self, runtime=("real_time_factor",), apply=self._apply)
        # refuse at start-up (exit 2) a drive that would not fit in memory, with the number
        for segment in route_segments(self.cfg, 0):  # a catalog's route: each bridge's drive
            segment.scenario.check_simulation_size()
        self.streams = (
            BatchPublisher(self, Imu, "axle_front/imu", SENSOR_QOS),
            BatchPublisher(self, Imu, "axle_rear/imu", SENSOR_QOS),
        )
        self.pub_front, self.pub_rear = (s.publisher for s in self.streams)
        self.pub_odom = self.create_publisher(Odometry, "odom", ODOM_QOS)
        self.pub_mid = self.create_publisher(Vector3Stamped, "truth/midspan_displacement", ODOM_QOS)
        self.pub_truth = self.create_publisher(Float64, "truth/damping", LATCHED_QOS)
        self.pub_clock = self.create_publisher(Clock, "/clock", CLOCK_QOS)
        self.published = 0
        #: CPU time [s] the simulation of the crossings after the first took (the physics).
        self.physics_cpu_s = 0.0
        #: Per crossing published: (data [s], wall time [s]) of its samples going out (the next
        #: crossing is simulated meanwhile, in a worker thread): the achieved real-time factor
        #: is their ratio.
        self.paces: list[tuple[float, float]] = []
        self.crossing = 0
        self.state = "waiting for subscribers"
        self.data_time_ns = 0
        # the clock source stamps its status with the data's clock it publishes
        self.heartbeat = Heartbeat(self, self._status, stamp=lambda: time_from_ns(self.data_time_ns))
        self.start_publishing("vbi_sim")

    @property
    def exit_when_done(self) -> bool:
        return bool(self.get_parameter("exit_when_done").value)

    def _apply(self, cfg: PipelineConfig) -> None:
        """A run-time change (``real_time_factor``): the publishing thread re-reads the pace."""
        self.cfg = cfg
        self.get_logger().info(f"real_time_factor now {cfg.real_time_factor:g}")

    def _status(self) -> Status:
        return (
            OK,
            f"{self.state}: crossing {self.crossing}/{self.cfg.crossings}",
            {
                "samples_published": self.published,
                "crossing": self.crossing,
                "crossings": self.cfg.crossings,
                "real_time_factor": self.cfg.real_time_factor,
                "data_time_s": f"{self.data_time_ns * 1e-9:.3f}",
                "imu_subscribers": self.pub_front.get_subscription_count(),
            },
        )

    def wait_subscribers(self, timeout: float) -> bool:
        """Wait until both Imu topics have ``subscribers`` subscribers (or ``timeout`` [s])."""
        want = int(self.get_parameter("subscribers").value)
        end = time.monotonic() + timeout
        while time.monotonic() < end and not self.stopping():
            pubs = (self.pub_front, self.pub_rear)
            if all(p.get_subscription_count() >= want for p in pubs):
                return True
            time.sleep(0.02)
        return False

    def _prepare(self, k: int, t0_ns: int) -> RouteDrive:
        """Crossing ``k`` simulated and serialised, stamps from ``t0_ns`` (one BLAS thread: see
        :mod:`vbi_core._blas`): the configured bridge, or with ``bridge_catalog`` every
        catalogued bridge in turn (:func:`vbi_core.pipeline.route_drive.route_drive`)."""
        with one_blas_thread():
            return route_drive(self.cfg, k, t0_ns=t0_ns)

    def publish_loop(self) -> None:
        cfg = self.cfg
        try:
            self.wait_subscribers(float(self.get_parameter("startup_wait").value))
            self.crossing, self.state = 1, "simulating"
            start_ns = round(float(self.get_parameter("start_stamp").value) * 1e9)
            nxt: RouteDrive | None = self._prepare(0, start_ns)
            for k in range(cfg.crossings):
                if self.stopping() or nxt is None:
                    break
                drive, nxt = nxt, None
                msgs, sc = drive.messages, drive.segments[0].scenario
                self.crossing = k + 1
                bridges = ", ".join(
                    f"{s.bridge_id} at {s.entrance:g} m, xi = {100 * s.scenario.bridge.damping_ratio:.2f} %"
                    for s in drive.segments
                    if s.bridge_id
                )
                self.get_logger().info(
                    f"crossing {k + 1}/{cfg.crossings}: {msgs.stamps_ns.size} samples, "
                    + (bridges if bridges else f"xi = {100 * sc.bridge.damping_ratio:.2f} %")
                    + f", {sc.speed:g} m/s"
                )
                self.state = "publishing"
                if k == 0:  # the data's clock before its first sample, for use_sim_time nodes
                    self.pub_clock.publish(Clock(clock=time_from_ns(int(msgs.stamps_ns[0]))))
                    time.sleep(0.1)
                # the next crossing is simulated while this one's vehicle is on the bridge, when
                # the identifier only buffers: a real vehicle's sensors have no such burst of work,
                # and at the crossing's end it would take the identification's CPU
                t_next = int(msgs.stamps_ns[-1]) + 1_000_000_000
                prepare = (lambda k=k, t=t_next: self._prepare(k + 1, t)) if k + 1 < cfg.crossings else None
                nxt = self._publish(drive, prepare)
            if self.stopping():
                self.state = "stopped"
                return
            # let reliable readers take the tail (5 s in all: a reader that died never acks)
            self.state = "waiting for acknowledgements"
            deadline = time.monotonic() + 5.0
            for pub in (self.pub_front, self.pub_rear, self.pub_odom):
                left = max(0.0, deadline - time.monotonic())
                pub.wait_for_all_acked(rclpy.duration.Duration(nanoseconds=int(left * 1e9)))
            self.state = "done"
            self.get_logger().info(f"done: published {self.published} samples per axle")
        except VbiError as err:
            self.state = "failed"
            self.get_logger().error(f"simulation failed: {err}")
        except RCLError:
            if not self.stopping() and self.context.ok():
                raise
            self.state = "stopped"  # shut down under it: nothing left to publish to

    def _publish(
        self,
        drive: RouteDrive,
        prepare: Callable[[], RouteDrive] | None,
    ) -> RouteDrive | None:
        """Publish one crossing's messages, each bridge's truth (``truth/damping``) as its drive
        starts; once the front axle is on the first bridge, log it and start ``prepare`` (the
        next crossing) in a worker thread while the streams go on at their pace (a real sensor
        never pauses; the publishing thread needs the GIL only briefly per batch, the C publish
        releases it); it is joined at the crossing's end. Returns what it returned; its error is
        raised once this crossing is out."""
        msgs, entrance = drive.messages, drive.entrances[0]
        pairs = zip(drive.starts, drive.segments, strict=True)
        truths = [(i, s.scenario.bridge.damping_ratio) for i, s in pairs]
        rtf = self.cfg.real_time_factor
        stamps = msgs.stamps_ns
        n = stamps.size
        odom_idx = list(msgs.odom_index)
        j = 0
        packed = (pack(msgs.front), pack(msgs.rear))
        acked = 0  # samples the readers had acknowledged at the last wait (as fast as possible)
        wall0 = time.monotonic()
        sim0 = int(stamps[0])
        i = 0
        worker: _Prepare | None = None
        started, longest, held, stalls = time.monotonic(), 0.0, 0.0, 0
        cpu0 = time.process_time()
        resumed = 0  # times the pace was re-anchored after falling behind by over CATCH_UP_S
        while i < n and not self.stopping():
            if self.cfg.real_time_factor != rtf:  # changed at run time: re-anchor the pace
                rtf, wall0, sim0 = self.cfg.real_time_factor, time.monotonic(), int(stamps[i])
            if rtf > 0:
                due_ns = sim0 + int((time.monotonic() - wall0) * rtf * 1e9)
                if due_ns - int(stamps[i]) > CATCH_UP_S * rtf * 1e9:  # stalled: resume, no burst
                    wall0, sim0 = time.monotonic(), int(stamps[i])
                    due_ns, resumed = sim0, resumed + 1
                due = int(np.searchsorted(stamps, due_ns, side="right"))
                stop = min(n, max(i + 1, min(due, i + MAX_BATCH)))  # behind: catch up in steps
            else:
                stop = min(n, i + CHUNK)
            while truths and truths[0][0] < stop:  # a bridge's drive starts in this batch
                self.pub_truth.publish(Float64(data=truths.pop(0)[1]))
            self.data_time_ns = int(stamps[stop - 1])
            self.pub_clock.publish(Clock(clock=time_from_ns(self.data_time_ns)))
            t_call = time.monotonic()
            for stream, (data, offsets) in zip(self.streams, packed, strict=True):
                stream.publish(data, offsets[i : stop + 1])
            call = time.monotonic() - t_call
            longest = max(longest, call)
            held += call if call > HELD_CALL_S else 0.0
            stalls += call / (stop - i) > STALL_S
            while j < len(odom_idx) and odom_idx[j] < stop:
                self.pub_odom.publish(msgs.odom[j])
                self.pub_mid.publish(msgs.midspan[j])
                j += 1
            self.published += stop - i
            if rtf <= 0 and stop - acked >= AHEAD:  # no further ahead of the readers than that
                for pub in (self.pub_front, self.pub_rear):
                    pub.wait_for_all_acked(rclpy.duration.Duration(seconds=2.0))
                acked = stop
            i = stop
            if i > entrance >= 0:
                entrance = -1
                self.get_logger().info(
                    f"crossing {self.crossing}/{self.cfg.crossings}: front axle on the bridge "
                    f"(data time {self.data_time_ns * 1e-9:.3f} s)"
                )
            if prepare is not None and entrance < 0:
                worker, prepare = _Prepare(prepare), None
            # let the other threads of this process (an executor taking the messages) run
            time.sleep(0.005 if rtf > 0 else 0.0005)
        if i == n:
            wall, cpu = time.monotonic() - started, time.process_time() - cpu0
            self._log_pace(
                n, int(stamps[-1] - stamps[0]) * 1e-9, wall, (longest, held, stalls, resumed), rtf, cpu
            )
        if worker is not None:
            return self._prepared(worker.result())
        if prepare is not None and not self.stopping():
            return self._prepared(_Prepare(prepare).result())
        return None

    def _prepared(self, done: tuple[RouteDrive, float]) -> RouteDrive:
        """Log the CPU time the next crossing's simulation took (the physics: a real vehicle's
        sensor driver has none) and add it to :attr:`physics_cpu_s`."""
        nxt, cpu = done
        self.physics_cpu_s += cpu
        self.get_logger().info(
            f"next crossing simulated: {cpu:.3f} s CPU (physics {self.physics_cpu_s:.3f} s in all)"
        )
        return nxt

    def _log_pace(
        self,
        n: int,
        data_s: float,
        wall_s: float,
        calls: tuple[float, float, int, int],
        rtf: float,
        cpu_s: float,
    ) -> None:
        """Log how long a crossing's ``n`` samples (``data_s`` of data) took to go out, the
        next crossing simulated meanwhile (at ``rtf`` > 0 the pace kept, else the speed), and
        its publish calls: the longest, the time spent in calls over :data:`HELD_CALL_S` and the
        calls over :data:`STALL_S` per sample (a reader that blocks its writer shows there, a busy machine
        in the pace), how often the pace fell behind by over :data:`CATCH_UP_S` and resumed, and
        the process's CPU time meanwhile ``cpu_s`` [s] (the next crossing's physics included)."""
        longest, held, stalls, resumed = calls
        self.paces.append((data_s, wall_s))
        pace = f"{data_s / wall_s:.2f}x real time" if wall_s > 0 else "at once"
        self.get_logger().info(
            f"crossing {self.crossing}/{self.cfg.crossings} out: {n} samples in {wall_s:.2f} s "
            f"for {data_s:.2f} s of data ({pace}, real_time_factor {rtf:g}; longest publish "
            f"{1e3 * longest:.1f} ms, held {held:.2f} s, {stalls} stalled, resumed {resumed} times; "
            f"CPU {cpu_s:.2f} s)"
        )


class _Prepare:
    """``prepare()`` run in a daemon thread: :meth:`result` waits for it and returns its
    result and the thread's CPU time [s], or raises its error."""

    def __init__(self, prepare: Callable[[], RouteDrive]) -> None:
        self._prepare = prepare
        self._value: RouteDrive | None = None
        self._error: Exception | None = None
        self._cpu = 0.0
        self._thread = threading.Thread(target=self._run, name="vbi_sim_prepare", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        cpu0 = time.thread_time()
        try:
            self._value = self._prepare()
        except Exception as err:  # raised in the publishing thread, once this crossing is out
            self._error = err
        finally:
            self._cpu = time.thread_time() - cpu0

    def result(self) -> tuple[RouteDrive, float]:
        self._thread.join()
        if self._error is not None:
            raise self._error
        assert self._value is not None
        return self._value, self._cpu


def main(args: list[str] | None = None) -> None:
    """Entry point (:func:`vbi_ros.entry.run_node`); with ``exit_when_done`` it returns after the
    last crossing."""
    run_node(
        "vbi_sim_node",
        SimNode,
        lambda executor, node: spin_once_until(executor, lambda: node.exit_when_done and node.done.is_set()),
        args,
    )


if __name__ == "__main__":
    main()

"""vbi_monitor: the fleet's estimates of every bridge, fused, stored and tested for change.

It subscribes to ``NS/damping_estimate`` (vbi_interfaces/DampingEstimate, latched) of each
vehicle namespace in ``namespaces`` (empty: every namespace whose ``damping_estimate`` is on
the graph, looked for every 2 s), keeps each bridge's crossings (one per vehicle and crossing
end: a re-sent latched estimate is not counted twice; with ``store`` the store's earlier
crossings too, and each new one is written to it), and after each crossing publishes, latched:

- ``monitor/bridge_estimate`` (vbi_interfaces/BridgeEstimate): the bridge's estimate fused
  across vehicles and time (:func:`vbi_core.monitoring.history.fuse_records`, the same as
  ``vbi history``'s ``fused``; the crossings before an alarm);
- ``monitor/change_alarm`` (diagnostic_msgs/DiagnosticStatus, ERROR, name ``vbi_monitor/BRIDGE``)
  when the change test (:mod:`vbi_core.monitoring.change`; ``false_alarm_rate``, ``reference``,
  ``shift``) raises an alarm; and every second one status per bridge on ``/diagnostics``
  (OK: no change, WARN: too few crossings yet, ERROR: changed).
"""

from __future__ import annotations

import math
import threading
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from vbi_core.monitoring.change import ChangeOptions
from vbi_core.monitoring.history import BridgeHistory, bridge_history
from vbi_core.monitoring.store import StoredEstimate
from vbi_interfaces.msg import BridgeEstimate, DampingEstimate
from vbi_ros.diagnostics import ERROR, OK, WARN
from vbi_ros.entry import run_node, spin_in_slices
from vbi_ros.qos import DIAGNOSTICS_QOS, LATCHED_QOS
from vbi_ros.store import StoreWriter
from vbi_ros.time import seconds_from_time, time_from_seconds

__all__ = ["MonitorNode", "main", "record_from_message"]

ESTIMATE_TYPE = "vbi_interfaces/msg/DampingEstimate"
STATUS_NAMES = {
    DampingEstimate.STATUS_OK: "ok",
    DampingEstimate.STATUS_LOW_CONFIDENCE: "low_confidence",
    DampingEstimate.STATUS_REJECTED: "rejected",
    DampingEstimate.STATUS_MODEL_MISMATCH: "model_mismatch",
}


def record_from_message(msg: DampingEstimate, *, vehicle: str, source: str) -> StoredEstimate | None:
    """The store's row of a ``DampingEstimate`` (``None`` without a bridge or a time)."""
    t = seconds_from_time(msg.crossing_end) or seconds_from_time(msg.header.stamp)
    if not msg.bridge_id or t == 0.0:
        return None
    cal = {
        "status": msg.calibration_status,
        "reason": msg.calibration_reason,
        "k1_factor": msg.calibration_k1_factor,
        "k2_factor": msg.calibration_k2_factor,
        "c1_factor": msg.calibration_c1_factor,
        "c2_factor": msg.calibration_c2_factor,
        "distance_factor": msg.calibration_distance_factor,
        "entrance_offset": msg.calibration_entrance_offset,
    }
    return StoredEstimate(
        bridge_id=msg.bridge_id,
        vehicle=vehicle,
        crossing_time=t,
        enter_time=seconds_from_time(msg.crossing_start) or math.nan,
        damping=float(msg.damping_refined),
        std=float(msg.std),
        interval=(float(msg.interval_low), float(msg.interval_high)),
        status=STATUS_NAMES.get(msg.status, "rejected"),
        reason=msg.reason,
        speed=float(msg.speed),
        calibration=cal,
        source=source,
        crossing_index=int(msg.crossing_index),
    )


def _param(node: Node, name: str, default: Any, text: str, **rng: Any) -> Any:
    d = ParameterDescriptor(description=text, read_only=True)
    if "float_range" in rng:
        lo, hi = rng["float_range"]
        d.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
    if "int_range" in rng:
        lo, hi = rng["int_range"]
        d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
    return node.declare_parameter(name, default, d).value


class MonitorNode(Node):
    """The fleet monitor (module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("vbi_monitor", **kwargs)
        names = _param(
            self,
            "namespaces",
            [""],
            "vehicle namespaces whose damping_estimate is monitored (empty: all found on the graph)",
        )
        self.options = ChangeOptions(
            false_alarm_rate=_param(
                self,
                "false_alarm_rate",
                1e-3,
                "change test: alarms per crossing of an unchanged bridge",
                float_range=(1e-9, 0.49),
            ),
            reference=_param(
                self, "reference", 40, "change test: reference crossings", int_range=(5, 100000)
            ),
            shift=_param(
                self,
                "shift",
                1.0,
                "change test: the change it is tuned for [crossing standard errors]",
                float_range=(0.01, 10.0),
            ),
        )
        self.store = StoreWriter(self)
        self._lock = threading.Lock()
        #: bridge → {(vehicle, crossing_ms): record}
        self.records: dict[str, dict[tuple[str, int], StoredEstimate]] = {}
        self.histories: dict[str, BridgeHistory] = {}
        if self.store.store is not None:
            for r in self.store.store.records():
                self.records.setdefault(r.bridge_id, {})[(r.vehicle, r.crossing_ms)] = r
        self.pub_bridge = self.create_publisher(BridgeEstimate, "monitor/bridge_estimate", LATCHED_QOS)
        self.pub_alarm = self.create_publisher(DiagnosticStatus, "monitor/change_alarm", LATCHED_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        self._subs: dict[str, Any] = {}
        self.fixed = [n for n in names if n]
        for ns in self.fixed:
            self._watch(ns if ns.startswith("/") else "/" + ns)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if not self.fixed:
            self.create_timer(2.0, self._discover, clock=steady)
            self._discover()
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        for bridge in list(self.records):
            self._update(bridge, alarm=False)
        self.get_logger().info(
            f"monitoring {', '.join(self.fixed) if self.fixed else 'every vehicle on the graph'}; "
            f"{sum(len(v) for v in self.records.values())} stored crossing(s) of "
            f"{len(self.records)} bridge(s)"
        )

    def _watch(self, ns: str) -> None:
        topic = f"{ns.rstrip('/')}/damping_estimate"
        if topic in self._subs:
            return
        vehicle = ns.rstrip("/") or "/"
        self._subs[topic] = self.create_subscription(
            DampingEstimate, topic, lambda m, v=vehicle, t=topic: self._on_estimate(m, v, t), LATCHED_QOS
        )
        self.get_logger().info(f"watching {topic}")

    def _discover(self) -> None:
        for name, types in self.get_topic_names_and_types():
            if name.endswith("/damping_estimate") and ESTIMATE_TYPE in types:
                self._watch(name.removesuffix("/damping_estimate") or "/")

    def _on_estimate(self, msg: DampingEstimate, vehicle: str, topic: str) -> None:
        rec = record_from_message(msg, vehicle=vehicle, source=topic)
        if rec is None:
            return
        key = (rec.vehicle, rec.crossing_ms)
        with self._lock:
            known = self.records.setdefault(rec.bridge_id, {})
            if key in known and known[key] == rec:
                return  # the same latched estimate again
            known[key] = rec
        self.store.add(rec)
        self._update(rec.bridge_id, alarm=True)

    def _update(self, bridge: str, *, alarm: bool) -> None:
        with self._lock:
            recs = list(self.records[bridge].values())
        before = self.histories.get(bridge)
        h = bridge_history(bridge, recs, options=self.options)
        self.histories[bridge] = h
        f = h.fused
        msg = BridgeEstimate()
        last = h.records[-1] if h.records else None
        if last is not None:
            msg.header.stamp = time_from_seconds(last.crossing_time)
        msg.header.frame_id = "bridge"
        msg.bridge_id = bridge
        msg.damping = float(f.damping)
        msg.interval_low, msg.interval_high = (float(v) for v in f.interval)
        msg.std = float(f.std)
        msg.spread = float(f.spread)
        msg.n_used = f.n_used
        msg.n_rejected = f.n_rejected
        self.pub_bridge.publish(msg)
        # a new change: the first alarm, or one in the other direction (the CUSUM restarts after
        # each alarm, so a lasting change raises one every few crossings: said once)
        was = before.test.directions[-1:] if before is not None else ()
        raised = bool(h.test.directions) and tuple(h.test.directions[-1:]) != tuple(was)
        if alarm and h.verdict == "changed" and raised:
            self.pub_alarm.publish(self._status(h))
            self.get_logger().warning(f"change alarm: {self._status(h).message}")

    def _status(self, h: BridgeHistory) -> DiagnosticStatus:
        level = {"changed": ERROR, "no change": OK}.get(h.verdict, WARN)
        t = h.test
        if h.verdict == "changed":
            way = "rose" if t.directions[-1] > 0 else "fell"
            text = (
                f"{h.bridge_id}: damping {way} (reference {100 * t.reference_damping:.3f} %, since the alarm "
                f"{100 * h.recent.damping:.3f} % over {h.recent.n_used} crossing(s))"
            )
        else:
            text = f"{h.bridge_id}: {h.verdict} ({h.fused.n_used} crossing(s) fused)"
        values = {
            "fused_damping": f"{h.fused.damping:.6f}",
            "n_used": h.fused.n_used,
            "alarms": len(t.alarms),
            "reference_damping": f"{t.reference_damping:.6f}",
            "vehicles": ",".join(h.vehicles),
        }
        return DiagnosticStatus(
            level=level,
            name=f"vbi_monitor/{h.bridge_id}",
            message=text,
            hardware_id=h.bridge_id,
            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()],
        )

    def _publish_diagnostics(self) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [self._status(h) for h in self.histories.values()]
        if arr.status:
            self.pub_diag.publish(arr)

    def destroy_node(self) -> None:
        self.store.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point (:func:`vbi_ros.entry.run_node`)."""
    run_node("vbi_monitor", MonitorNode, lambda executor, _: spin_in_slices(executor), args)


if __name__ == "__main__":
    main()

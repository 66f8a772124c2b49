"""A 1 Hz status of every node on ``/diagnostics`` (absolute, where diagnostic_aggregator and
rqt_robot_monitor look), on a steady timer so it beats whether or not the data's clock runs."""

from __future__ import annotations

from collections.abc import Callable, Mapping

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from .qos import DIAGNOSTICS_QOS

__all__ = ["ERROR", "OK", "WARN", "Heartbeat", "Status"]

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR

#: What a node reports: level (:data:`OK`, :data:`WARN`, :data:`ERROR`), message, key → value.
Status = tuple[bytes, str, Mapping[str, object]]


class Heartbeat:
    """Publish ``status()`` as one ``DiagnosticStatus`` named after the node (its fully qualified
    name, so two vehicles in two namespaces are told apart) every ``period`` seconds of steady
    time, stamped with the node's clock (the data's clock under ``use_sim_time``) or ``stamp()``
    (the clock source itself: the simulator's data clock). :meth:`publish` sends one now (e.g.
    when a crossing was identified)."""

    def __init__(
        self,
        node: Node,
        status: Callable[[], Status],
        period: float = 1.0,
        stamp: Callable[[], Time] | None = None,
    ) -> None:
        self.node = node
        self.status = status
        self.stamp = stamp or (lambda: node.get_clock().now().to_msg())
        self.name = node.get_fully_qualified_name()
        self.hardware_id = node.get_namespace()
        self.pub = node.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        self.timer = node.create_timer(period, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.sent = 0

    def publish(self) -> None:
        level, message, values = self.status()
        arr = DiagnosticArray()
        arr.header.stamp = self.stamp()
        arr.status = [
            DiagnosticStatus(
                level=level,
                name=self.name,
                message=message,
                hardware_id=self.hardware_id,
                values=[KeyValue(key=str(k), value=str(v)) for k, v in values.items()],
            )
        ]
        self.pub.publish(arr)
        self.sent += 1

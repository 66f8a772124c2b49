"""The ``store`` parameter of the identifier and the monitor: every estimate written to the
SQLite estimate store (:mod:`vbi_core.monitoring.store`), one row per crossing."""

from __future__ import annotations

import threading

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from vbi_core.identification.estimate import DampingEstimate
from vbi_core.monitoring.store import EstimateStore, StoredEstimate, record_from_estimate

__all__ = ["StoreWriter"]


class StoreWriter:
    """Declares ``store`` (read-only; empty: no store) on ``node`` and writes rows to it.

    A failed write is logged and the node goes on (the estimate is published already). Writes
    from several threads are serialised.
    """

    def __init__(self, node: Node) -> None:
        self._node = node
        node.declare_parameter(
            "store",
            "",
            ParameterDescriptor(
                description="SQLite estimate store written with every crossing's estimate (empty: none)",
                read_only=True,
            ),
        )
        path = str(node.get_parameter("store").value)
        self.store = EstimateStore(path) if path else None
        self._lock = threading.Lock()
        self.written = 0

    def write(self, est: DampingEstimate, *, bridge: str, index: int, end_ns: int) -> None:
        """The row of one crossing's estimate, from this node's namespace and estimate topic."""
        if self.store is None:
            return
        rec = record_from_estimate(
            est,
            bridge_id=bridge,
            vehicle=self._node.get_namespace(),
            source=self._node.resolve_topic_name("damping_estimate"),
            crossing_index=index,
            end_ns=end_ns,
        )
        if rec is not None:
            self.add(rec)

    def add(self, rec: StoredEstimate) -> None:
        if self.store is None:
            return
        try:
            with self._lock:
                self.store.add(rec)
                self.written += 1
        except Exception as err:  # the store must not stop the node
            self._node.get_logger().error(f"estimate store {str(self.store.path)!r}: write failed: {err!r}")

    def close(self) -> None:
        if self.store is not None:
            with self._lock:
                self.store.close()

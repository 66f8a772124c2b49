"""The identifier's fused estimates, one per bridge (a catalog's bridges, else the configured one)."""

from __future__ import annotations

import dataclasses
import math
import threading
from typing import Any

from rclpy.node import Node
from sensor_msgs.msg import NavSatFix

from vbi_core.identification import DampingEstimate as Estimate
from vbi_core.identification.fusion import Fusion, FusionOptions
from vbi_core.io.gnss import GNSS_TOPIC
from vbi_core.io.route import RouteAssembler
from vbi_core.pipeline.config import PipelineConfig
from vbi_ros.qos import GNSS_QOS

__all__ = ["BridgeFusions", "GnssFeed", "watching"]


class BridgeFusions:
    """A :class:`Fusion` per bridge id; ``last`` the one of the bridge crossed last (the first
    bridge before any crossing)."""

    def __init__(self, cfg: PipelineConfig) -> None:
        catalog = cfg.catalog()
        ids = catalog.ids if catalog is not None else (cfg.default_bridge_id,)
        self.by_bridge = {bid: Fusion(options=FusionOptions(ok_width=cfg.ok_width)) for bid in ids}
        self.last_id = ids[0]

    @property
    def last(self) -> Fusion:
        return self.by_bridge[self.last_id]

    def add(self, bridge: str, est: Estimate) -> str:
        """Fuse ``est`` into ``bridge``'s estimate (an unknown id: the last bridge's); its id."""
        if bridge in self.by_bridge:
            self.last_id = bridge
        self.last.add(est)
        return self.last_id

    def set_ok_width(self, ok_width: float) -> None:
        for f in self.by_bridge.values():
            f.set_options(dataclasses.replace(f.options, ok_width=ok_width))

    def reset(self) -> int:
        """Forget every crossing; how many there were."""
        n = sum(len(f) for f in self.by_bridge.values())
        for f in self.by_bridge.values():
            f.reset()
        return n


def watching(cfg: PipelineConfig) -> str:
    """The bridges the identifier watches, for its start-up log."""
    catalog = cfg.catalog()
    if catalog is None:
        return f"{cfg.scenario.bridge.span:g} m bridge at odom x = {cfg.bridge_start:g} m"
    found = "found by gps/fix" if cfg.gnss_radius > 0 else ""
    return ", ".join(
        f"{b.id} ({b.bridge.span:g} m at "
        + (found if found and math.isfinite(b.latitude + b.longitude) else f"odom x = {b.entrance:g} m")
        + ")"
        for b in catalog
    )


class GnssFeed:
    """``gps/fix`` (sensor_msgs/NavSatFix, best effort: it matches any driver's publisher) when
    the catalog's bridges are found by position (``gnss_radius`` > 0): raw messages buffered
    and fed to the route's assembler before the other streams (:meth:`feed`)."""

    def __init__(self, node: Node, cfg: PipelineConfig) -> None:
        catalog = cfg.catalog()
        self.active = cfg.gnss_radius > 0.0 and any(
            math.isfinite(b.latitude + b.longitude) for b in catalog or ()
        )
        self._buf: list[bytes] = []
        self._lock = threading.Lock()
        self.received = self.skipped = 0
        if self.active:
            node.create_subscription(NavSatFix, GNSS_TOPIC, self._on_fix, GNSS_QOS, raw=True)

    def _on_fix(self, data: bytes) -> None:
        with self._lock:
            self._buf.append(data)

    def feed(self, assembler: Any) -> None:
        with self._lock:
            fixes, self._buf = self._buf, []
        self.received += len(fixes)
        if fixes and isinstance(assembler, RouteAssembler):
            self.skipped += assembler.add_gnss_serialized(fixes)

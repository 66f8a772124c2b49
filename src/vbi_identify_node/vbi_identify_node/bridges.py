"""The identifier's fused estimates, one per bridge (a catalog's bridges, else the configured one)."""

from __future__ import annotations

import dataclasses

from vbi_core.identification import DampingEstimate as Estimate
from vbi_core.identification.fusion import Fusion, FusionOptions
from vbi_core.pipeline.config import PipelineConfig

__all__ = ["BridgeFusions", "watching"]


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
    return ", ".join(f"{b.id} ({b.bridge.span:g} m at odom x = {b.entrance:g} m)" for b in catalog)

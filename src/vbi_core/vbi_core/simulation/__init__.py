"""The coupled vehicle-bridge simulation (paper 2.3): a :class:`~vbi_core.config.Scenario` in,
a :class:`Crossing` with its ground truth out."""

from __future__ import annotations

from .crossing import Crossing, load_crossing
from .interaction import simulate_crossing

__all__ = ["Crossing", "load_crossing", "simulate_crossing"]

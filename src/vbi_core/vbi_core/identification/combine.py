"""Several crossings of one bridge combined into one estimate."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .estimate import DampingEstimate

__all__ = ["CombinedEstimate", "combine_estimates"]


@dataclass(frozen=True)
class CombinedEstimate:
    """Several crossings of one bridge combined (median of the accepted refined estimates).

    Attributes
    ----------
    damping : float
        Median [-] of the crossings with status ``ok`` (NaN when none).
    spread : float
        1.4826 × median absolute deviation [-] (a robust standard deviation).
    mean, std : float
        Mean and sample standard deviation of the accepted estimates [-].
    n_used, n_low_confidence : int
        Crossings combined, and those of them with status ``low_confidence``.
    n_rejected : int
        Crossings left out: status ``rejected`` or ``model_mismatch`` (the models do not
        explain them), and the likelihood fusion's outliers.
    interval : tuple of float
        90 % interval of the combined damping ratio [-] (NaN where not computed).
    n_outliers : int
        Crossings left out because their own data reject the joint estimate (likelihood
        fusion, :mod:`~vbi_core.identification.fusion`); counted in ``n_rejected`` too.
    n_mismatch : int
        Crossings with status ``model_mismatch``, left out (counted in ``n_rejected`` too).
    method : {"median", "likelihood"}
        How the crossings were combined.
    ok : bool
        The combined estimate meets the ``ok`` rule (closed interval, relative width at most
        ``ok_width``); the median has no interval and is ``ok`` when any crossing was.
    """

    damping: float
    spread: float
    mean: float
    std: float
    n_used: int
    n_low_confidence: int
    n_rejected: int
    estimates: tuple[float, ...] = field(default=())
    interval: tuple[float, float] = (math.nan, math.nan)
    n_outliers: int = 0
    n_mismatch: int = 0
    method: str = "median"
    ok: bool = False

    def to_dict(self) -> dict[str, object]:
        """Plain-data form (JSON-ready; NaN as ``None``)."""

        def num(v: float) -> float | None:
            return None if math.isnan(v) else float(v)

        return {
            "damping": num(self.damping),
            "interval": [num(v) for v in self.interval],
            "std": num(self.std),
            "n_used": self.n_used,
            "n_rejected": self.n_rejected,
            "n_outliers": self.n_outliers,
            "n_model_mismatch": self.n_mismatch,
            "n_low_confidence": self.n_low_confidence,
            "method": self.method,
            "ok": self.ok,
        }


def combine_estimates(estimates: Sequence[DampingEstimate]) -> CombinedEstimate:
    """Median and robust spread of several crossings' refined estimates (status ``ok`` only)."""
    ok = np.array([e.damping_refined for e in estimates if e.status == "ok"])
    n_low = sum(e.status == "low_confidence" for e in estimates)
    n_mis = sum(e.status == "model_mismatch" for e in estimates)
    n_rej = sum(e.status == "rejected" for e in estimates) + n_mis
    if ok.size == 0:
        nan = float("nan")
        return CombinedEstimate(nan, nan, nan, nan, 0, n_low, n_rej, n_mismatch=n_mis)
    med = float(np.median(ok))
    return CombinedEstimate(
        damping=med,
        spread=float(1.4826 * np.median(np.abs(ok - med))),
        mean=float(ok.mean()),
        std=float(ok.std(ddof=1)) if ok.size > 1 else 0.0,
        n_used=int(ok.size),
        n_low_confidence=n_low,
        n_rejected=n_rej,
        estimates=tuple(float(v) for v in ok),
        n_mismatch=n_mis,
        ok=True,
    )

"""A bridge's history from the store: its fused estimate, its trend and the change test's verdict.

The fusion here works on what the store and the ``DampingEstimate`` message carry (ξ, its
standard error, the status), not on the likelihood curves (which neither carries): the
inverse-variance mean of the usable crossings (``ok``, ``low_confidence``), its standard error
widened by the Birge ratio ``max(1, χ²/(N − 1))`` (scatter beyond the stated errors), and the
90 % interval ``± 1.645`` of it. The monitor node and ``vbi history`` both call
:func:`fuse_records`, so the live per-bridge estimate equals the offline one of the same crossings.
The trend is the weighted least-squares slope of ξ over time [1/year] with its standard error.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .change import ChangeOptions, ChangeTest, change_test
from .store import StoredEstimate

__all__ = ["BridgeHistory", "FusedRecords", "bridge_history", "fuse_records"]

Z_90 = 1.6448536269514722
YEAR_S = 365.25 * 86400.0


@dataclass(frozen=True)
class FusedRecords:
    """The fused estimate of crossings (:func:`fuse_records`).

    Attributes
    ----------
    damping, std : float
        Inverse-variance mean and its (Birge-widened) standard error [-]; NaN without usable ones.
    interval : tuple of float
        ``damping ± 1.645 std`` [-].
    birge : float
        ``sqrt(max(1, χ²/(N − 1)))``, the widening [-].
    spread : float
        Robust spread of the fused crossings' ξ, 1.4826 × their median absolute deviation [-].
    n_used, n_rejected : int
        Usable crossings fused; the others (``rejected``, ``model_mismatch``, no ξ).
    """

    damping: float
    std: float
    interval: tuple[float, float]
    birge: float
    n_used: int
    n_rejected: int
    spread: float = math.nan

    def to_dict(self) -> dict[str, object]:
        return {
            "damping": self.damping,
            "std": self.std,
            "interval": list(self.interval),
            "birge": self.birge,
            "spread": self.spread,
            "n_used": self.n_used,
            "n_rejected": self.n_rejected,
        }


def fuse_records(records: Sequence[StoredEstimate]) -> FusedRecords:
    """The fused estimate of ``records`` (module docstring)."""
    use = [r for r in records if r.usable]
    n_rej = len(records) - len(use)
    if not use:
        nan = math.nan
        return FusedRecords(nan, nan, (nan, nan), nan, 0, n_rej)
    x = np.array([r.damping for r in use])
    w = 1.0 / np.array([r.std for r in use]) ** 2
    mean = float(np.sum(w * x) / np.sum(w))
    chi2 = float(np.sum(w * (x - mean) ** 2))
    birge = math.sqrt(max(1.0, chi2 / (len(use) - 1))) if len(use) > 1 else 1.0
    std = birge / math.sqrt(float(np.sum(w)))
    spread = 1.4826 * float(np.median(np.abs(x - np.median(x))))
    return FusedRecords(mean, std, (mean - Z_90 * std, mean + Z_90 * std), birge, len(use), n_rej, spread)


def _slope(records: Sequence[StoredEstimate]) -> tuple[float, float]:
    """Weighted least-squares slope of ξ over time [1/year] and its standard error."""
    use = [r for r in records if r.usable]
    if len(use) < 3:
        return math.nan, math.nan
    t = np.array([r.crossing_time for r in use]) / YEAR_S
    t = t - t.mean()
    if float(np.ptp(t)) <= 0.0:
        return math.nan, math.nan
    x = np.array([r.damping for r in use])
    w = 1.0 / np.array([r.std for r in use]) ** 2
    a = np.stack([np.ones_like(t), t], axis=1)
    cov = np.linalg.inv(a.T @ (w[:, None] * a))
    beta = cov @ (a.T @ (w * x))
    res = x - a @ beta
    scale = max(1.0, float(np.sum(w * res**2)) / (len(use) - 2))
    return float(beta[1]), float(math.sqrt(cov[1, 1] * scale))


@dataclass(frozen=True)
class BridgeHistory:
    """One bridge's history.

    Attributes
    ----------
    bridge_id : str
    records : tuple of StoredEstimate
        Its crossings in time order.
    fused : FusedRecords
        All usable crossings (before an alarm) fused.
    recent : FusedRecords
        The crossings from the first alarm on (all when none).
    slope, slope_std : float
        Trend of ξ [1/year] and its standard error.
    test : ChangeTest
    vehicles : tuple of str
    """

    bridge_id: str
    records: tuple[StoredEstimate, ...] = field(repr=False)
    fused: FusedRecords
    recent: FusedRecords
    slope: float
    slope_std: float
    test: ChangeTest
    vehicles: tuple[str, ...]

    @property
    def verdict(self) -> str:
        return self.test.verdict

    @property
    def alarm_record(self) -> StoredEstimate | None:
        """The crossing at which the first alarm was raised."""
        i = self.test.first_alarm
        return None if i is None else [r for r in self.records if r.usable][i]

    def to_dict(self) -> dict[str, object]:
        alarm = self.alarm_record
        t = self.test
        return {
            "bridge_id": self.bridge_id,
            "crossings": len(self.records),
            "vehicles": list(self.vehicles),
            "fused": self.fused.to_dict(),
            "recent": self.recent.to_dict(),
            "trend_per_year": self.slope,
            "trend_std_per_year": self.slope_std,
            "verdict": t.verdict,
            "change_test": {
                "reference_damping": t.reference_damping,
                "reference_std": t.reference_std,
                "n_reference": t.n_reference,
                "dispersion": t.dispersion,
                "h": t.h,
                "k": t.k,
                "alarms": len(t.alarms),
                "first_alarm_time": alarm.crossing_time if alarm else None,
                "first_alarm_direction": (t.directions[0] if t.directions else None),
            },
        }


def bridge_history(
    bridge_id: str, records: Sequence[StoredEstimate], *, options: ChangeOptions | None = None
) -> BridgeHistory:
    """The history of ``bridge_id`` from its stored crossings."""
    recs = tuple(sorted(records, key=lambda r: (r.crossing_time, r.vehicle)))
    test = change_test(recs, options=options)
    use = [r for r in recs if r.usable]
    first = test.first_alarm
    before = [r for r in recs if not r.usable] + use[: first if first is not None else len(use)]
    after = use[first:] if first is not None else use
    slope, slope_std = _slope(before)
    return BridgeHistory(
        bridge_id,
        recs,
        fuse_records(before),
        fuse_records(after),
        slope,
        slope_std,
        test,
        tuple(sorted({r.vehicle for r in recs})),
    )

"""Has the bridge changed? A two-sided CUSUM of its crossings against its reference period.

Each crossing j after the reference period gives a standardised residual

    ``z_j = (ξ_j − ξ_ref,v) / sqrt(φ (σ_j² + var(ξ_ref,v)))``

against the reference mean ``ξ_ref,v`` of its own vehicle ``v`` (the inverse-variance mean of
that vehicle's reference crossings; the pooled one for a vehicle with fewer than
``min_vehicle_reference`` of them: a vehicle's model error is common to its crossings, so each
vehicle is compared with its own past), with ``σ_j`` the crossing's standard error and
``φ ≥ 1`` the over-dispersion of the reference residuals (their robust variance: scatter beyond
the stated intervals widens every later one). ``z`` is clipped at ``±clip`` (one wild crossing
does not raise the alarm alone). The CUSUM statistics

    ``S⁺_j = max(0, S⁺_{j−1} + z_j − k)``,  ``S⁻_j = max(0, S⁻_{j−1} − z_j − k)``

raise the alarm when either exceeds ``h`` (and restart). ``k = shift/2`` tunes the test for a
change of ``shift`` standard deviations; ``h`` follows from the **false-alarm rate** α per
crossing (:func:`threshold`: the two-sided in-control average run length ``1/α`` by Siegmund's
approximation, ``ARL₀ ≈ (e^{2kb} − 2kb − 1)/(2k²)`` per side, ``b = h + 1.166``; Siegmund 1985,
§X.2), so a bridge that does not change raises on average α alarms per crossing.

Examples
--------
>>> round(threshold(1e-3, k=0.5), 2)
5.75
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy

from ..errors import ConfigError
from .store import StoredEstimate

__all__ = ["ChangeOptions", "ChangeTest", "arl", "change_test", "threshold"]


@dataclass(frozen=True, kw_only=True)
class ChangeOptions:
    """Options of the change test.

    Parameters
    ----------
    false_alarm_rate : float
        Alarms per crossing of a bridge that does not change (two-sided), in (0, 0.5) [-].
    reference : int
        The first usable crossings of a bridge that are its reference period (≥ 5).
    shift : float
        The change the test is tuned for, in standard deviations of one crossing [-].
    clip : float
        Standardised residuals are clipped to ±clip [-].
    min_vehicle_reference : int
        Reference crossings a vehicle needs to be compared with its own mean.
    """

    false_alarm_rate: float = 1e-3
    reference: int = 40
    shift: float = 1.0
    clip: float = 4.0
    min_vehicle_reference: int = 5

    def __post_init__(self) -> None:
        if not 0.0 < self.false_alarm_rate < 0.5:
            raise ConfigError(f"false_alarm_rate must be in (0, 0.5) (got {self.false_alarm_rate!r})")
        if self.reference < 5:
            raise ConfigError(f"the reference period needs at least 5 crossings (got {self.reference!r})")
        if not 0.0 < self.shift <= 10.0:
            raise ConfigError(f"shift must be in (0, 10] standard deviations (got {self.shift!r})")
        if not self.clip > self.shift / 2:
            raise ConfigError(f"clip must exceed shift/2 (got clip {self.clip!r}, shift {self.shift!r})")
        if self.min_vehicle_reference < 2:
            raise ConfigError(f"min_vehicle_reference must be >= 2 (got {self.min_vehicle_reference!r})")

    @property
    def k(self) -> float:
        return self.shift / 2.0

    @property
    def h(self) -> float:
        return threshold(self.false_alarm_rate, k=self.k)


def arl(h: float, *, k: float, drift: float = 0.0) -> float:
    """Siegmund's average run length of a one-sided CUSUM with N(drift, 1) increments,
    reference ``k`` and threshold ``h`` [crossings]."""
    d = drift - k
    b = h + 1.166
    if abs(d) < 1e-9:
        return b * b
    return (math.exp(-2.0 * d * b) + 2.0 * d * b - 1.0) / (2.0 * d * d)


def threshold(false_alarm_rate: float, *, k: float) -> float:
    """The threshold ``h`` of a two-sided CUSUM with reference ``k`` whose false-alarm rate is
    ``false_alarm_rate`` per crossing (in-control two-sided ARL ``1/α``: ``2/α`` per side)."""
    target = 2.0 / false_alarm_rate
    return float(scipy.optimize.brentq(lambda h: arl(h, k=k) - target, 0.0, 200.0))


@dataclass(frozen=True)
class ChangeTest:
    """The change test of one bridge's crossings.

    Attributes
    ----------
    verdict : {"insufficient data", "no change", "changed"}
    reference_damping, reference_std : float
        The pooled reference mean and its standard error [-].
    dispersion : float
        φ, the reference residuals' over-dispersion (≥ 1).
    h, k : float
        Threshold and reference value of the CUSUM.
    z, upper, lower : tuple of float
        Per monitored crossing: residual and the two statistics (NaN in the reference period).
    alarms : tuple of int
        Indices (into the usable crossings) where an alarm was raised.
    directions : tuple of int
        +1 (ξ rose) or −1 (fell), per alarm.
    n_reference : int
    """

    verdict: str
    reference_damping: float
    reference_std: float
    dispersion: float
    h: float
    k: float
    z: tuple[float, ...]
    upper: tuple[float, ...]
    lower: tuple[float, ...]
    alarms: tuple[int, ...]
    directions: tuple[int, ...]
    n_reference: int

    @property
    def first_alarm(self) -> int | None:
        return self.alarms[0] if self.alarms else None


def _weighted(x: np.ndarray, s: np.ndarray) -> tuple[float, float]:
    w = 1.0 / s**2
    return float(np.sum(w * x) / np.sum(w)), float(1.0 / np.sum(w))


def change_test(records: Sequence[StoredEstimate], *, options: ChangeOptions | None = None) -> ChangeTest:
    """The CUSUM test of a bridge's crossings (the usable ones, in time order; module docstring)."""
    opts = options or ChangeOptions()
    use = [r for r in records if r.usable]
    n, R = len(use), opts.reference
    nan = math.nan
    if n < R:
        return ChangeTest("insufficient data", nan, nan, nan, opts.h, opts.k, (), (), (), (), (), n)
    x = np.array([r.damping for r in use])
    s = np.array([r.std for r in use])
    veh = [r.vehicle for r in use]
    pooled, pooled_var = _weighted(x[:R], s[:R])
    means: dict[str, tuple[float, float]] = {}
    for v in set(veh[:R]):
        idx = [i for i in range(R) if veh[i] == v]
        if len(idx) >= opts.min_vehicle_reference:
            means[v] = _weighted(x[idx], s[idx])
    ref = [means.get(veh[i], (pooled, pooled_var)) for i in range(n)]
    r0 = np.array([(x[i] - ref[i][0]) / s[i] for i in range(R)])
    dof = R - len(means) - (0 if len(means) == len({*veh[:R]}) else 1)
    mad = 1.4826 * float(np.median(np.abs(r0 - np.median(r0))))
    phi = max(1.0, mad * mad * R / max(dof, 1))
    h, k = opts.h, opts.k
    z, up, lo = [nan] * R, [nan] * R, [nan] * R
    alarms, dirs = [], []
    sp = sm = 0.0
    for i in range(R, n):
        zi = (x[i] - ref[i][0]) / math.sqrt(phi * s[i] ** 2 + phi * ref[i][1])
        zi = float(np.clip(zi, -opts.clip, opts.clip))
        sp, sm = max(0.0, sp + zi - k), max(0.0, sm - zi - k)
        z.append(zi)
        up.append(sp)
        lo.append(sm)
        if sp > h or sm > h:
            alarms.append(i)
            dirs.append(1 if sp > h else -1)
            sp = sm = 0.0
    verdict = "changed" if alarms else "no change"
    return ChangeTest(
        verdict,
        pooled,
        math.sqrt(phi * pooled_var),
        phi,
        h,
        k,
        tuple(z),
        tuple(up),
        tuple(lo),
        tuple(alarms),
        tuple(dirs),
        R,
    )

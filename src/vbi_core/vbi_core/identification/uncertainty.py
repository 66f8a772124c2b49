"""Intervals from a negative log-likelihood curve ℓ(ξ): the profile-likelihood (Wilks) interval
with an over-dispersion factor and a sandwich factor, and the curve a crossing carries for fusion.

For a likelihood ``ℓ`` whose terms are Exp(1) under the noise model, ``2 (ℓ(ξ0) − ℓ(ξ̂))`` is
χ²₁ (Wilks 1938), so the nominal 90 % interval is

    ``{ξ : ℓ(ξ) − ℓ_min ≤ ½ q · c · κ}``,  ``q = χ²_{1,0.90}`` for a known ``κ``

with ``c = max(1, ℓ_min / n_band)`` the quasi-likelihood over-dispersion (model error beyond the
noise; McCullagh & Nelder 1989, §9.2) and ``κ`` the sandwich (composite-likelihood) factor of
correlated frequency bins (Chandler & Bate 2007, Biometrika 94(1)), estimated by Monte Carlo in
:mod:`.likelihood`. ``κ`` is estimated from ν = 16 noise draws, so the statistic divided by it
is a squared Student t: the quantile is F(1, ν)'s (3.05) instead of χ²₁'s (2.71)
(:func:`lr_quantile`; with χ²₁, 210 SNR-20 crossings per span covered the truth in 86 / 84 / 87 %,
with F 88 / 86 / 91 %). The standard error is the interval's half-width / z₀.₉₅.

**The model-form floor** (issue 22). The likelihood describes the noise given the models; the
models themselves are credited a relative accuracy :data:`MODEL_TOLERANCE` (1e-3), the same that
the misfit check of :mod:`.calibration.chain` allows the bridge model. On noise-free data the noise
part of the interval is ~1e-5 of ξ, far below the error that another discretisation or another
integrator makes (~1e-4 of ξ), and 35 % of 54 such intervals excluded the truth
(``docs/intervals.md``; none with the floor). So ξ is
credited no better than a relative standard error ``σ_m`` = :data:`MODEL_TOLERANCE`: the
curve is flattened by ``g = 1 + σ_m²/s²`` (``s`` the noise interval's standard error in ``ln ξ``),
which for a quadratic ℓ in ``ln ξ`` adds ``σ_m²`` to the variance (in quadrature) and makes the
90 % interval at least ``± z₀.₉₅ σ_m`` (± 0.16 % of ξ). At SNR 10-50 ``s`` is 1-30 % of ξ and the
floor changes the interval by < 0.5 %. The curve keeps ``g`` (:attr:`LikelihoodCurve.floor`) and
``σ_m`` (:attr:`LikelihoodCurve.model_sd`): the fusion of crossings uses the flattened curves to
weigh and test them, and adds ``σ_m`` once, not divided by √N, to the joint interval (the model
error of one vehicle and bridge is common to their crossings; :mod:`.fusion`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from statistics import NormalDist

import numpy as np
import scipy
from numpy.typing import NDArray

__all__ = [
    "CHI2_90",
    "MODEL_TOLERANCE",
    "Z_95",
    "LikelihoodCurve",
    "curve_minimum",
    "level_interval",
    "lr_quantile",
]

Float = np.float64

#: Standard normal 95 % quantile (half-width of a 90 % interval in standard errors).
Z_95: float = NormalDist().inv_cdf(0.95)
#: χ²₁ quantile of the two-sided 90 % interval: the square of :data:`Z_95` (χ²₁ is a squared
#: standard normal; computed without scipy.stats, which a node imports only on first use).
CHI2_90: float = Z_95**2
#: Relative accuracy credited to the models: of the bridge displacement in the misfit check
#: (:mod:`.calibration.chain`), and of ξ in every interval (the model-form floor, module docstring).
MODEL_TOLERANCE: float = 1e-3


@dataclass(frozen=True, eq=False)
class LikelihoodCurve:
    """One crossing's negative log-likelihood on a fine log-spaced grid, what fusion sums.

    Attributes
    ----------
    xi : ndarray, shape (n,)
        Damping ratios [-], log-spaced.
    nll : ndarray, shape (n,)
        ``ℓ(ξ) − ℓ_min`` [-] (Whittle units: one per frequency bin under the noise model), with
        ``ℓ_min`` the true minimum (between the samples): zero at the crossing's estimate.
    dispersion : float
        ``ℓ_min / n_band`` (≈ 1 when the noise model explains the residual).
    kappa : float
        Sandwich factor of the interval threshold.
    n_band : int
        Frequency bins in ℓ.
    kappa_dof : float
        Degrees of freedom of ``kappa``'s estimate (the bootstrap draws it came from; ``inf``:
        known), for :func:`lr_quantile`.
    floor : float
        Factor ``g ≥ 1`` by which the model-form floor flattens the curve: ``nll / (scale · g)``
        is the log-likelihood whose interval carries the floor (module docstring; 1: none).
    model_sd : float
        The relative model-form standard error ``σ_m`` [-] behind ``floor`` (0: none); the
        fusion adds it once to the joint interval.
    load_sd : float
        The relative standard error ``σ_L`` [-] of the configured loads (:mod:`.load_share`; 0:
        none), in ``floor`` with ``σ_m``; the fusion adds its information-weighted mean once.
    """

    xi: NDArray[Float] = field(repr=False)
    nll: NDArray[Float] = field(repr=False)
    dispersion: float
    kappa: float
    n_band: int
    kappa_dof: float = math.inf
    floor: float = 1.0
    model_sd: float = 0.0
    load_sd: float = 0.0

    @property
    def scale(self) -> float:
        """``c = max(1, dispersion)``: the curve divided by it is a log-likelihood."""
        return max(1.0, self.dispersion)


def lr_quantile(kappa_dof: float = math.inf, tail: float = 0.10) -> float:
    """The quantile ``1 − tail`` (default 90 %) of the likelihood-ratio statistic
    ``2 (ℓ(ξ0) − ℓ_min)/(c κ̂)``: χ²₁ for a known ``κ``; ``F(1, ν)`` when ``κ̂`` is a mean of ν
    squared scores of noise draws (``κ̂ ~ κ χ²_ν/ν``, so the statistic is a squared Student t; at
    90 % with 16 draws 3.05 instead of 2.71)."""
    if not math.isfinite(kappa_dof):
        return CHI2_90 if tail == 0.10 else float(scipy.stats.chi2.isf(tail, 1))
    return float(scipy.stats.f.isf(tail, 1, max(kappa_dof, 1.0)))


def curve_minimum(xs: NDArray[Float], vals: NDArray[Float]) -> tuple[int, float, float]:
    """Index, parabola-refined location (in ``ln ξ``) and value of the minimum of a sampled curve.

    Parameters
    ----------
    xs, vals : ndarray, shape (n,)
        Log-spaced abscissae and values.

    Returns
    -------
    k : int
        Index of the smallest sample.
    x_min, v_min : float
        Refined location and value.
    """
    k = int(np.argmin(vals))
    if 0 < k < xs.size - 1:
        y0, y1, y2 = (float(v) for v in vals[k - 1 : k + 2])
        den = y0 - 2.0 * y1 + y2
        if den > 0:
            t = 0.5 * (y0 - y2) / den
            u = np.log(xs[k - 1 : k + 2])
            return k, float(np.exp(u[1] + t * (u[1] - u[0]))), y1 - 0.25 * (y0 - y2) * t
    return k, float(xs[k]), float(vals[k])


def level_interval(
    xs: NDArray[Float], vals: NDArray[Float], k: int, v_min: float, threshold: float
) -> tuple[float, float, bool]:
    """Ends of ``{ξ : vals − v_min ≤ threshold}`` around index ``k`` (linear interpolation).

    Returns
    -------
    lower, upper : float
        Interval ends (clipped to the grid ends when the curve does not rise that far), with
        ``lower <= xs[k] <= upper``.
    closed : bool
        Both ends found inside the grid.
    """
    ex = np.array(vals - v_min - threshold, dtype=Float)
    # the minimum belongs to the set even when its sample lies above ``v_min + threshold`` (an
    # interpolated ``v_min`` below it and a threshold of ~0: noise-free data)
    ex[k] = min(ex[k], 0.0)
    lo_i = np.flatnonzero(ex[:k] > 0)
    hi_i = np.flatnonzero(ex[k:] > 0)
    if lo_i.size:
        i = int(lo_i[-1])
        lower = float(np.interp(0.0, [ex[i + 1], ex[i]], [xs[i + 1], xs[i]]))
    else:
        lower = float(xs[0])
    if hi_i.size:
        i = k + int(hi_i[0])
        upper = float(np.interp(0.0, [ex[i - 1], ex[i]], [xs[i - 1], xs[i]]))
    else:
        upper = float(xs[-1])
    return lower, upper, bool(lo_i.size and hi_i.size)


def standard_error(lower: float, upper: float) -> float:
    """Half-width of a 90 % interval in standard errors [-] (NaN for NaN ends)."""
    if math.isnan(lower) or math.isnan(upper):
        return math.nan
    return (upper - lower) / (2.0 * Z_95)

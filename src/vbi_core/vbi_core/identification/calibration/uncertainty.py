"""The approach-road calibration's uncertainty, and what it does to ξ.

At SNR 20 the calibrated suspension dampings scatter by about 2 % (C1, C2; issue-11 report), and a
2 % error of C moves ξ by several per cent: measured on 60 honest SNR-20 crossings of the 25 and
35 m bridges, the likelihood's 90 % interval alone covered the truth in 77 % and 47 % of them. So
the interval must carry the calibration's uncertainty too.

1. :func:`hac_covariance`: the covariance of the fitted ``ln(factor)`` from the fit's Jacobian
   ``J`` and residual ``r`` (both drift-projected, at the optimum). The residual is far from
   white (double-integrated noise), so the plain ``s² (JᵀJ)⁻¹`` is wrong; the sandwich
   ``(JᵀJ)⁻¹ (Jᵀ Σ J) (JᵀJ)⁻¹`` takes ``Σ`` stationary with the residual's smoothed periodogram
   (a heteroskedasticity-and-autocorrelation-consistent estimate, Newey & West 1987, here in the
   frequency domain: ``Jᵀ Σ J ≈ (1/n) Σ_k Re(F_kᴴ F_k) S_k`` with ``F = DFT(J)``), each bin's
   periodogram divided by ``1 − h_k``, ``h_k`` the fit's leverage in that bin (the residual lacks
   the share of the noise the fit took, as in the HC2 correction of MacKinnon & White 1985).
2. :func:`calibration_variance`: the first-order variance of ξ̂, ``gᵀ C g``, with
   ``g = ∂ξ̂/∂ln(factor)`` by one-sided differences of the whitened likelihood's minimum. Only the
   suspension's K and C enter (the contact forces, and so the bridge response, do not depend on
   them: a perturbed vehicle changes only ``w_v``, a shift of the spectrum ``X(ξ)``; cheap). The
   pitch inertia and the distance factor are determined 5-60× better (report) and are left out.
   With the bridge position searched, each ``g`` follows the wheels placed again (the search
   takes up part of a vehicle error as a shift of δ: :func:`~.position_share.profiled_shift`).

When the approach road's Wald test keeps the configured vehicle, the share is instead the square
of the shift the fitted factors would make, ``(gᵀ p̂)²`` (``kept``: docs/intervals.md).

The likelihood's interval is then widened as if its curve were flatter by
``F = 1 + σ_cal²/σ_lik²`` (:attr:`~.likelihood.WhittleLikelihood.inflation`), which the fusion of
crossings inherits (a crossing's curve counts ``1/F`` as much).

Whether the approach road rejects the configured vehicle: :func:`wald_statistic` of the
log-factors. The covariance is estimated (from a smoothed periodogram), so the statistic is
Hotelling's T² with the estimate's effective degrees of freedom (:func:`hac_dof`,
:func:`wald_critical`), not χ², which rejected a true vehicle in 8.9 % of SNR-20 crossings at the
1 % level.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from ...models.vehicle_model import VehicleModel, with_factors
from ..inversion import ProfileInversion, settles
from ..likelihood import bridge_window
from .position_share import PositionFit, profiled_shift

__all__ = [
    "SUSPENSION",
    "calibration_variance",
    "group_wald",
    "hac_covariance",
    "hac_dof",
    "wald_critical",
    "wald_dof",
    "wald_statistic",
]

Float = np.float64
Complex = np.complex128
#: Fitted factors whose uncertainty enters ξ's interval: the suspension, and the tyres of a model
#: with axle masses.
SUSPENSION = ("k1", "k2", "c1", "c2", "kt1", "kt2")


def _smoothed_periodogram(
    jac: NDArray[Float], residual: NDArray[Float], a_inv: NDArray[np.floating], half_width: int
) -> tuple[NDArray[Complex], NDArray[Float], NDArray[Float]]:
    """``F = DFT(J)``, the one-sided bin weights ``w`` and the leverage-corrected periodogram of
    the residual smoothed over ``2 half_width + 1`` bins (``S_k``), for :func:`hac_covariance`."""
    n = jac.shape[0]
    fj = np.fft.rfft(jac, axis=0)
    # the fit removes from bin k a share h_k of the noise (its leverage there, Σ_k w_k h_k = p):
    # undone before smoothing, else sensitivities concentrated in a few bins see too little noise
    lev = np.real(np.einsum("ka,ab,kb->k", np.conj(fj), a_inv, fj)) / n
    per = np.abs(np.fft.rfft(residual)) ** 2 / n / np.clip(1.0 - lev, 0.1, 1.0)
    k = 2 * half_width + 1
    s = np.convolve(np.pad(per, half_width, mode="reflect"), np.ones(k) / k, mode="valid")
    w = np.full(per.size, 2.0)
    w[0] = 1.0
    if n % 2 == 0:
        w[-1] = 1.0
    return fj, w, s


def hac_covariance(jac: NDArray[Float], residual: NDArray[Float], *, half_width: int = 3) -> NDArray[Float]:
    """Sandwich covariance of least-squares parameters under stationary correlated residuals.

    Parameters
    ----------
    jac : ndarray, shape (n, p)
        Jacobian of the residual at the optimum.
    residual : ndarray, shape (n,)
    half_width : int
        The periodogram is averaged over ``2 half_width + 1`` neighbouring bins.

    Returns
    -------
    ndarray, shape (p, p)
        NaN when ``JᵀJ`` is singular.
    """
    n, p = jac.shape
    try:
        a_inv = np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        return np.full((p, p), math.nan)
    fj, w, s = _smoothed_periodogram(jac, residual, a_inv, half_width)
    m = np.real(np.einsum("ka,kb,k->ab", np.conj(fj), fj, w * s)) / n
    return np.asarray(a_inv @ m @ a_inv, dtype=Float)


def hac_dof(
    jac: NDArray[Float], residual: NDArray[Float], direction: ArrayLike, *, half_width: int = 3
) -> float:
    """Effective degrees of freedom ν of :func:`hac_covariance`'s variance of ``aᵀp̂``.

    That variance is a weighted sum ``Σ_j c_j I_j`` of the residual's periodogram ordinates
    ``I_j`` (each ``S_j χ²₂/2``, independent), so it is ``≈ χ²_ν/ν`` times its mean with
    Satterthwaite's (1946) ``ν = 2 (Σ c_j S_j)² / Σ v_j c_j² S_j²`` (``v_j`` = 1, and 2 for the
    real ordinates at 0 and Nyquist): about ``2 (2 half_width + 1)`` when the sensitivity
    ``J (JᵀJ)⁻¹ a`` lies in one interior bin, more when it spreads over many, about half that at 0.

    Parameters
    ----------
    jac, residual, half_width
        As :func:`hac_covariance`.
    direction : array_like, shape (p,)
        ``a``; for the Wald statistic ``Σ⁻¹ p̂``.

    Returns
    -------
    float
        ν (NaN when ``JᵀJ`` is singular or the variance is 0).
    """
    n, _ = jac.shape
    try:
        a_inv = np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        return math.nan
    fj, w, s = _smoothed_periodogram(jac, residual, a_inv, half_width)
    g = fj @ (a_inv @ np.asarray(direction, dtype=float))
    a = w * np.abs(g) ** 2 / n
    # c = (the smoothing's transpose) a: each bin j collects the weights of the bins whose window
    # (reflected at both ends, as in _smoothed_periodogram) holds it
    size, k = s.size, 2 * half_width + 1
    idx = np.arange(size)[:, None] + np.arange(-half_width, half_width + 1)[None, :]
    idx = np.abs(idx)
    idx = np.where(idx > size - 1, 2 * (size - 1) - idx, idx)
    c = np.bincount(idx.ravel(), weights=np.repeat(a / k, k), minlength=size)
    # an ordinate is S χ²₂/2 (variance S²), but S χ²₁ (variance 2 S²) at 0 and at Nyquist (w = 1)
    den = float(np.sum((3.0 - w) * c**2 * s**2))
    return 2.0 * float(c @ s) ** 2 / den if den > 0 else math.nan


#: Largest step in ``ln(factor)`` of :func:`calibration_variance`'s differences (a factor 1.65).
_MAX_STEP = 0.5


def calibration_variance(
    objective: object,
    inv: ProfileInversion,
    vehicle: VehicleModel,
    fit: tuple[str, ...],
    covariance: NDArray[Float],
    damping: float,
    *,
    position: PositionFit | None = None,
    kept: NDArray[Float] | None = None,
) -> float:
    """First-order variance of ξ̂ from the calibrated K and C (module docstring) [-²].

    Parameters
    ----------
    objective : WhittleLikelihood
        The crossing's likelihood with the calibrated ``vehicle`` (others: NaN).
    inv : ProfileInversion
        Its steps 1-3.
    vehicle : VehicleModel
        The calibrated vehicle.
    fit, covariance
        The fitted names (order of ``covariance``) and the covariance of their ``ln(factor)``.
    damping : float
        ξ̂ of ``objective``.
    position : PositionFit, optional
        The likelihood around its joint minimum in ``(ln ξ, δ)`` when the bridge position was
        searched (:func:`~.position_share.position_fit`): each sensitivity then follows the
        wheels placed again (:func:`~.position_share.profiled_shift`). The search takes up part
        of a vehicle error as a shift of the wheels: noise-free, a 1 % error of K1 on a 35 m
        bridge at 29 m/s moved δ̂ by 0.43 m and ξ̂ by 9.9 % (2.2 % with δ held), so the
        calibration's share of the variance, with δ held, was several times too small (issue 22).
    kept : ndarray, optional
        The fitted ``ln(factor)`` (order of ``fit``) when the approach road's Wald test kept the
        configured vehicle (``vehicle`` is then the configured one): the share is the square of
        the shift the fitted factors would make, ``(gᵀ p̂)²``, not ``gᵀ C g``. ξ̂ with the
        configured vehicle errs by ``gᵀ ε`` (``ε`` its unknown error), and ``p̂ = ε + n`` with
        ``cov(n) = C``, so ``E[(gᵀ p̂)²] = (gᵀ ε)² + gᵀ C g``: the vehicle's bias, which the test
        cannot see, and the fit's scatter, whose sample this is. With ``gᵀ C g`` a right
        vehicle's 90 % intervals covered 97.9-98.6 % at SNR 50-10; with this share 95.1-96.5 %,
        small vehicle errors 89.6-93.1 % (docs/intervals.md).
    """
    shifted = getattr(objective, "shifted_minimum", None)
    idx = [i for i, nm in enumerate(fit) if nm in SUSPENSION]
    if shifted is None or not idx or covariance.shape != (len(fit), len(fit)):
        return math.nan
    c = covariance[np.ix_(idx, idx)]
    if not np.all(np.isfinite(c)):
        return math.nan
    # a standard error's step, within [1e-4, _MAX_STEP] (an approach road that does not excite a
    # parameter, e.g. a smooth one, leaves it a standard error of 1e4 in ln(factor)); a damper
    # stepped up settles later (10 C/K): its step halved until it settles within the record
    rec = inv.record
    steps, scaled = [], []
    for i in idx:
        h = min(max(math.sqrt(max(float(covariance[i, i]), 0.0)), 1e-4), _MAX_STEP)
        veh = with_factors(vehicle, {fit[i]: math.exp(h)})
        while not settles(veh, rec) and h > 1e-4:
            h /= 2.0
            veh = with_factors(vehicle, {fit[i]: math.exp(h)})
        steps.append(h)
        scaled.append(veh)
    # K and C act on the tyre deflections only (the body motion is the measured one), whose ODE
    # settles in 10 time constants: the bridge window of the record serves (as the bootstrap's),
    # unless a scaled vehicle settles more slowly than it allows; then the whole record (a
    # body-sensor truck of C/K = 0.025 s at SNR 50 was rejected, "the record must start at least
    # 20.4 m before the bridge" of a bag with 100 m)
    record, _ = bridge_window(inv)
    window = inv
    if all(settles(v, record) for v in scaled):
        window = ProfileInversion(record, vehicle, inv.span, None, inv.options)
    base = window.profile_difference(window.w_v_corrected)
    if base.size != inv.comparison()[0].size:  # the window's comparison is not the crossing's
        window, base = inv, inv.profile_difference(inv.w_v_corrected)
    deltas = []
    for veh in scaled:
        other = ProfileInversion(window.record, veh, inv.span, None, inv.options)
        deltas.append(other.profile_difference(other.w_v_corrected) - base)
    g = np.empty(len(idx))
    for j, (h, delta) in enumerate(zip(steps, deltas, strict=True)):
        g[j] = (shifted(delta) - damping + damping * profiled_shift(objective, position, delta)) / h
    if kept is not None:
        return float(g @ np.asarray(kept, dtype=Float)[idx]) ** 2
    return float(g @ c @ g)


def wald_statistic(log_factors: NDArray[Float], covariance: NDArray[Float]) -> float:
    """``W = p̂ᵀ Σ⁻¹ p̂`` of fitted log-factors ``p̂`` (k,) with their covariance ``Σ`` (k, k)
    (:func:`hac_covariance`). NaN when ``Σ`` is missing or singular. Its law: :func:`wald_critical`."""
    p = np.asarray(log_factors, dtype=float)
    if p.size == 0 or covariance.shape != (p.size, p.size):
        return float("nan")
    try:
        return float(p @ np.linalg.solve(covariance, p))
    except np.linalg.LinAlgError:
        return float("nan")


def wald_dof(
    jac: NDArray[Float], residual: NDArray[Float], log_factors: NDArray[Float], covariance: NDArray[Float]
) -> float:
    """ν of :func:`hac_dof` in the Wald statistic's direction ``Σ⁻¹ p̂`` (NaN when ``Σ`` is singular)."""
    try:
        direction = np.linalg.solve(covariance, np.asarray(log_factors, dtype=float))
    except np.linalg.LinAlgError:
        return math.nan
    return hac_dof(jac, residual, direction)


def group_wald(
    jac: NDArray[Float],
    residual: NDArray[Float],
    log_factors: NDArray[Float],
    covariance: NDArray[Float],
    members: Sequence[int],
) -> tuple[float, float]:
    """``(W, ν)`` of the Wald test of the fitted log-factors ``members`` (indices into
    ``log_factors``) alone, the others free: ``W = p̂_gᵀ Σ_gg⁻¹ p̂_g`` with the marginal covariance
    ``Σ_gg`` and ν (:func:`hac_dof`) in its direction (``Σ_gg⁻¹ p̂_g``, 0 on the others). NaN when
    ``Σ_gg`` is singular. Its law: :func:`wald_critical` with ``k = len(members)``."""
    idx = np.asarray(members, dtype=int)
    p = np.asarray(log_factors, dtype=float)
    if idx.size == 0 or covariance.shape != (p.size, p.size):
        return math.nan, math.nan
    sub = covariance[np.ix_(idx, idx)]
    try:
        d = np.linalg.solve(sub, p[idx])
    except np.linalg.LinAlgError:
        return math.nan, math.nan
    direction = np.zeros(p.size)
    direction[idx] = d
    return float(p[idx] @ d), hac_dof(jac, residual, direction)


def wald_critical(k: int, dof: float, significance: float) -> float:
    """The value of :func:`wald_statistic` above which the configured vehicle is rejected.

    With an estimated covariance of ν effective degrees of freedom (:func:`hac_dof`) ``W`` is
    Hotelling's ``T²`` (Hotelling 1931): ``W (ν − k + 1)/(ν k) ~ F(k, ν − k + 1)`` under the
    configured vehicle, the fixed-smoothing law of HAC Wald tests (Sun 2013, Econometrics J.
    16(1)); ``χ²_k`` only as ν → ∞ (the bound for a NaN ν). Measured on 90 true-vehicle SNR-20
    crossings (docs/calibration.md): ν 15-94 (median 26), W's mean 8.0 against the T² mean
    ``k ν/(ν − k − 1)`` 8.3 and χ²₆'s 6; at the 1 % level χ²₆ rejected 8.9 % of them, the F law 0 %.

    Parameters
    ----------
    k : int
        Fitted factors.
    dof : float
        ν; ``ν ≤ k − 1`` (too few to test anything) gives ``inf``.
    significance : float
        Level of the test, in (0, 1).

    Returns
    -------
    float
    """
    if not math.isfinite(dof):
        return float(scipy.stats.chi2.isf(significance, k))
    d2 = dof - k + 1.0
    if d2 <= 0.0:
        return math.inf
    return float(scipy.stats.f.isf(significance, k, d2) * dof * k / d2)

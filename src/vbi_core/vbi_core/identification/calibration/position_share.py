"""The position's share of ξ's variance, and the likelihood's own bridge position: a 3 × 3
stencil of the likelihood in (ln ξ, δ) gives one Newton step in ``δ`` to the joint minimum and the
correlation ``ρ²`` whose Schur complement widens ξ's interval (``docs/intervals.md``). The search
for the position itself is :mod:`.location`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from ..inversion import ProfileInversion
from ..response import BridgeResponse
from .location import BRIDGE_CUTOFF, ShiftedCrossing

__all__ = [
    "MAX_POSITION_SHARE",
    "MAX_POSITION_STEP",
    "POSITION_STENCIL",
    "PositionFit",
    "position_fit",
    "profiled_shift",
    "stencil_fit",
]

Float = np.float64


#: Half-width [m] of the stencil in ``δ`` of :func:`position_fit`. The likelihood's band
#: (≤ 30 Hz) makes ℓ smooth in δ over ``v / 30 Hz`` (0.4-1 m), wider than this; its offsets
#: scatter by 1-3 cm at SNR 20 on the 35 m bridge (``docs/intervals.md``).
POSITION_STENCIL = 0.05
#: The largest step [m] in δ taken from the stencil's quadratic (its reach).
MAX_POSITION_STEP = 0.2
#: The largest share of ln ξ's variance given to the position, ``ρ²`` (``1/(1 − ρ²)`` = 100×
#: the noise's variance): also when ℓ does not rise in δ (the position undetermined).
MAX_POSITION_SHARE = 0.99


@dataclass(frozen=True)
class PositionFit:
    """The likelihood ℓ around ``(ξ̂, δ̂)`` as a quadratic in ``(ln ξ, δ)`` (:func:`position_fit`).

    Attributes
    ----------
    correlation : float
        ``ρ² = H_uδ²/(H_uu H_δδ)`` [-], the squared correlation of ``ln ξ`` and δ: the marginal
        variance of ``ln ξ`` is ``1/(1 − ρ²)`` times the one with δ known.
    delta_step : float
        Newton step in δ to ℓ's joint minimum [m] (within ± :data:`MAX_POSITION_STEP`).
    delta_std : float
        Marginal standard error of δ under ℓ [m] (its over-dispersion and sandwich factors taken
        from ξ's interval).
    hessian : ndarray, shape (2, 2), optional
        ``H`` of ℓ in ``(u, δ)`` (None when ℓ has no minimum in δ).
    tangents : ndarray, shape (2, n_front), optional
        ``∂d/∂u`` and ``∂d/∂δ`` of the mismatch ``d`` at the stencil's centre [m] (for
        :func:`profiled_shift`; None from :func:`stencil_fit` alone).
    """

    correlation: float
    delta_step: float
    delta_std: float
    hessian: NDArray[Float] | None = field(default=None, repr=False, compare=False)
    tangents: NDArray[Float] | None = field(default=None, repr=False, compare=False)


def position_fit(
    objective: object,
    inv: ProfileInversion,
    response: BridgeResponse,
    xi: float,
    *,
    h_delta: float = POSITION_STENCIL,
    cutoff: float = BRIDGE_CUTOFF,
) -> PositionFit | None:
    """The likelihood ℓ of a located crossing as a quadratic in ``(u, δ)``, ``u = ln ξ``: how
    much of ξ's variance comes from not knowing where the bridge is, and where ℓ puts the bridge.

    For ℓ quadratic in ``(u, δ)`` with Hessian ``H``, the interval with δ known is that of
    ``H_uu``; with δ estimated too, the profile likelihood ``min_δ ℓ(u, δ)`` has curvature
    ``H_uu − H_uδ²/H_δδ = H_uu (1 − ρ²)``, ``ρ² = H_uδ²/(H_uu H_δδ)``: the marginal variance of
    ``u`` is ``1/(1 − ρ²)`` times the conditional one (the Schur complement). ``H`` and the
    gradient are taken by central differences of ℓ on a 3 × 3 stencil around ``(ξ, δ̂)`` (``h_u``
    the conditional standard error of ``ln ξ``, within 0.005-0.1; ``h_δ``
    :data:`POSITION_STENCIL`), the wheels shifted as the position search shifts them
    (:class:`ShiftedCrossing`). ``ρ²`` is scale-free: the over-dispersion and sandwich factors of
    ℓ, common to both directions, cancel.

    Parameters
    ----------
    objective : WhittleLikelihood
        The crossing's likelihood (with :meth:`~.likelihood.WhittleLikelihood.nll_of_differences`;
        any other objective: None), after its ``uncertainty()`` (its ``noise_std`` sets ``h_u``).
    inv, response
        Its steps 1-4, the wheels at the located offset δ̂.
    xi : float
        ξ̂ [-].
    h_delta : float
        ``h_δ`` [m], narrowed to what the record allows.
    cutoff : float
        Drift-projection cut-off of :class:`ShiftedCrossing` [Hz] (not used by ℓ).

    Returns
    -------
    PositionFit or None
        ``correlation`` :data:`MAX_POSITION_SHARE` and no step when ℓ does not rise in δ; None when
        it cannot be computed (another objective, no room to shift, ℓ not convex in ``u``).
    """
    nll_of = getattr(objective, "nll_of_differences", None)
    std = float(getattr(objective, "noise_std", math.nan))
    if nll_of is None or not (math.isfinite(xi) and xi > 0.0):
        return None
    shifted = ShiftedCrossing(inv, response, 2.0 * h_delta, cutoff)
    lo, hi = shifted.limits
    hd = min(h_delta, -lo, hi)
    if hd < 1e-3:
        return None
    hu = float(np.clip(std / xi, 0.005, 0.1)) if math.isfinite(std) else 0.02
    us = math.log(xi) + hu * np.array([-1.0, 0.0, 1.0])
    d = np.stack(
        [np.stack([shifted.difference(math.exp(float(u)), dd) for u in us]) for dd in (-hd, 0.0, hd)]
    )
    e = np.array([nll_of(row) for row in d])
    fit = stencil_fit(e, hu, hd, conditional_var=(std / xi) ** 2 if math.isfinite(std) else math.nan)
    if fit is None or fit.hessian is None:
        return fit
    tangents = np.stack([(d[1, 2] - d[1, 0]) / (2.0 * hu), (d[2, 1] - d[0, 1]) / (2.0 * hd)])
    return replace(fit, tangents=tangents)


def profiled_shift(objective: object, fit: PositionFit | None, delta: NDArray[Float]) -> float:
    """How much further ``u = ln ξ̂`` moves when the mismatch changes by ``delta`` and the wheels
    are placed again, than with them held: ``Δu(δ free) − Δu(δ held)`` to first order [-].

    A change ``Δ`` of the mismatch (another vehicle's ``w_v``: the calibration's error) moves the
    likelihood's joint minimum in ``(u, δ)`` by ``−H⁻¹ b``, ``b = ∇_{(u,δ)} ℓ`` of ``Δ``: ``ℓ`` is a
    quadratic form ``Q(d)`` of the mismatch, so ``b = 2 ⟨∂d/∂(u, δ), Δ⟩_Q``, with
    ``⟨a, c⟩_Q = (Q(a + c) − Q(a − c))/4``. With δ held the move is ``−b_u/H_uu``. The two differ
    where ``H_uδ ≠ 0``: the position search then takes up part of a vehicle error as a shift of
    the wheels, and ξ follows it (a 1 % error of K1 moves ξ̂ 4× as far with δ searched as with δ
    held, noise-free; issue 22). 0 when ``fit`` carries no Hessian or tangents (nothing to say).

    Parameters
    ----------
    objective : WhittleLikelihood
        The crossing's likelihood (its ``nll_of_differences`` is ``Q``).
    fit : PositionFit or None
        :func:`position_fit` of the crossing.
    delta : ndarray, shape (n_front,)
        ``Δ`` [m], on the compared samples of ``fit.tangents``.
    """
    nll_of = getattr(objective, "nll_of_differences", None)
    if fit is None or fit.hessian is None or fit.tangents is None or nll_of is None:
        return 0.0
    t = fit.tangents
    if t.shape[1] != np.shape(delta)[-1]:
        return 0.0
    q = nll_of(np.concatenate([t + delta, t - delta]))
    b = 0.5 * (q[:2] - q[2:])  # 2 ⟨t_i, Δ⟩_Q
    h = fit.hessian
    total = float(np.linalg.solve(h, b)[0])
    return float(b[0] / h[0, 0] - total)


def stencil_fit(
    e: NDArray[Float], hu: float, hd: float, *, conditional_var: float = math.nan
) -> PositionFit | None:
    """:class:`PositionFit` of the quadratic through ℓ on a 3 × 3 stencil (:func:`position_fit`).

    Parameters
    ----------
    e : ndarray, shape (3, 3)
        ``ℓ(u₀ + j h_u, δ₀ + i h_δ)`` at ``e[i + 1, j + 1]``, ``i, j ∈ {−1, 0, 1}``.
    hu, hd : float
        The stencil's steps in ``u = ln ξ`` [-] and δ [m].
    conditional_var : float
        Variance of ``u`` with δ known [-] (sets ℓ's scale for ``delta_std``; NaN: not known).

    Returns
    -------
    PositionFit or None
        None when ℓ is not convex in ``u``; ``correlation`` :data:`MAX_POSITION_SHARE` and no step
        when the quadratic has no minimum in δ.
    """
    h_uu = (e[1, 2] - 2.0 * e[1, 1] + e[1, 0]) / hu**2
    h_dd = (e[2, 1] - 2.0 * e[1, 1] + e[0, 1]) / hd**2
    h_ud = (e[2, 2] - e[2, 0] - e[0, 2] + e[0, 0]) / (4.0 * hu * hd)
    g_u = (e[1, 2] - e[1, 0]) / (2.0 * hu)
    g_d = (e[2, 1] - e[0, 1]) / (2.0 * hd)
    if not (h_uu > 0.0):
        return None
    det = h_uu * h_dd - h_ud**2
    if not (h_dd > 0.0 and det > 0.0):
        return PositionFit(MAX_POSITION_SHARE, 0.0, math.inf)
    rho2 = min(h_ud**2 / (h_uu * h_dd), MAX_POSITION_SHARE)
    step = (h_ud * g_u - h_uu * g_d) / det
    scale = conditional_var * h_uu  # c κ: var(u | δ) = c κ / H_uu
    return PositionFit(
        correlation=float(rho2),
        delta_step=float(np.clip(step, -MAX_POSITION_STEP, MAX_POSITION_STEP)),
        delta_std=float(math.sqrt(scale * h_uu / det)) if scale > 0 else math.nan,
        hessian=np.array([[h_uu, h_ud], [h_ud, h_dd]], dtype=Float),
    )

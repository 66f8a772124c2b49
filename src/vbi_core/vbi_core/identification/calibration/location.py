"""The wheels' position relative to the bridge, found with the damping ratio (issue 11).

A configured entrance off by ``ε`` and an odometry lagging the accelerometers by ``τ`` are
invisible on the approach road; on the bridge they shift the wheels against the bridge model.
At constant speed both are one offset ``δ = −ε + v τ``: bridge coordinate = record position + δ.
It is found with ξ by minimising the mismatch ξ's objective minimises (the drift-projected
:class:`DriftProjectedRError`, or the likelihood's noise-weighted one) over ``(ξ, δ)``
(:func:`locate_bridge`): a scan of ``δ`` with ξ minimised at each scanned offset
(held at one assumed ξ, the scan picked a wrong offset when the true ξ was far from it: issue 22),
then a polish of that profile in δ (:func:`_profile_polish`; Gauss-Newton in ``(ξ, δ)`` stalled
under noise). The likelihood then places the wheels at its own joint minimum and gives the
position's share of ξ's variance (:func:`position_fit`, ``docs/intervals.md``). Each trial
offset is one fractional resampling of the vehicle-derived signals (:mod:`~.shifted`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import scipy
from numpy.typing import NDArray

from ...errors import DataError
from ...models.bridge import Bridge
from ...models.vehicle_model import VehicleModel
from ..inversion import ProfileInversion
from ..likelihood import WhittleLikelihood
from ..objectives import RError, register_objective
from ..options import IdentificationOptions
from ..record import AxleRecord
from ..response import BridgeResponse
from .projection import drift_basis
from .shifted import BRIDGE_CUTOFF, ShiftedCrossing

__all__ = [
    "BRIDGE_CUTOFF",
    "DriftProjectedRError",
    "ShiftedCrossing",
    "locate_bridge",
]

Float = np.float64


class DriftProjectedRError:
    """The paper's ``r_error`` with the drift projected out of the mismatch:
    ``‖(I − Q Qᵀ)(r_est,1 − r_est,2)‖²``, ``Q`` spanning ``1, t`` and ``cos(π j τ)`` below
    ``cutoff`` over the compared samples (:func:`~.fit.drift_basis`).

    The affine term is what the paper's linear correction removes (here by least squares); the
    low cosines hold the random walk of doubly integrated noise, which otherwise dominates the
    mismatch at SNR 20 (``docs/calibration.md``, "Origin"). Registered as ``"r_error_projected"``.
    """

    name = "r_error_projected"

    def __init__(
        self, inv: ProfileInversion, response: BridgeResponse, cutoff: float = BRIDGE_CUTOFF
    ) -> None:
        self.base = base = RError.of(inv, response)
        self.inv, self.response = inv, response
        self.front = base.front
        self.q = drift_basis(inv.record.elapsed[base.front], cutoff)

    def with_response(self, response: BridgeResponse) -> DriftProjectedRError:
        """The same objective for another response at the same positions, e.g.
        :meth:`BridgeResponse.with_stiffness`: the drift basis and the mode shapes are reused."""
        other = object.__new__(DriftProjectedRError)
        other.__dict__.update(self.__dict__)
        other.response = response
        other.base = self.base.for_response(response)
        return other

    def residuals(self, xis: NDArray[Float]) -> NDArray[Float]:
        """Projected per-sample mismatch for each damping ratio, (len(xis), n_front) [m]."""
        d = self.base.differences(np.asarray(xis, dtype=float))  # base has this objective's response
        return np.asarray(d - (d @ self.q) @ self.q.T)

    def errors(self, xis: NDArray[Float], *, chunk: int = 8) -> NDArray[Float]:
        xis = np.asarray(xis, dtype=float)
        out = np.empty(xis.size)
        for s0 in range(0, xis.size, chunk):
            d = self.residuals(xis[s0 : s0 + chunk])
            out[s0 : s0 + chunk] = np.einsum("gf,gf->g", d, d)
        return out

    def __call__(self, xi: float) -> float:
        return float(self.errors(np.array([xi]))[0])


register_objective(DriftProjectedRError.name, DriftProjectedRError)


def check_shift_room(shifted: ShiftedCrossing, needed: float) -> None:
    """Raise when the record leaves no room at all to search the position."""
    if shifted.limits[1] - shifted.limits[0] < min(needed, 0.1):
        raise DataError("the record leaves no road around the crossing to search the bridge position")


def locate_bridge(
    record: AxleRecord,
    vehicle: VehicleModel,
    bridge: Bridge,
    opts: IdentificationOptions,
    max_offset: float,
    cutoff: float,
    step: float,
) -> tuple[float, int]:
    """The offset ``δ`` [m] of the wheels against the bridge, and the residual evaluations.

    A scan of ``δ`` at ``step`` spacing with ξ profiled out at each scanned ``δ``
    (:func:`_profile_scan`: the mismatch minimised over ξ, not evaluated at one assumed ξ, whose
    error picks a wrong ``δ`` when the true ξ is far from it: issue 22), then the profile's
    minimum within a step of the best scanned offset (:func:`_profile_polish`).

    The mismatch is the one ξ's estimate minimises: the drift-projected ``r_error`` for the
    paper's objective, the likelihood's quadratic form (the mismatch weighted by its noise's
    spectrum, ``nll_of_differences``) for the likelihood (the default). Unweighted, the noise
    steps 1-3 amplify decides: with axle sensors (a model with axle masses) its narrowband residue
    at the body-on-suspension modes swung the projected mismatch in δ with a period of ~2.5 m at
    20 m/s, and the wheels were found 0.4-2.9 m off at SNR 50 with the true vehicle configured
    (issue 24; the likelihood: 0.03-0.34 m).
    """
    inv = ProfileInversion(record, vehicle, bridge.span, None, opts)
    shifted = ShiftedCrossing(inv, BridgeResponse(inv, bridge, opts), max_offset, cutoff)
    lo, hi = shifted.limits
    if hi - lo < 1e-3:
        return 0.0, 0
    xi_lo, xi_hi = _xi_bounds(opts)
    scan = np.unique(
        np.concatenate([np.arange(0.0, lo - 1e-9, -step), np.arange(0.0, hi + 1e-9, step), [lo, hi]])
    )
    error: Callable[[float, float], float] = shifted.error
    if opts.objective == WhittleLikelihood.name:  # its weighting, the noise bootstrapped mid-range
        weighting = WhittleLikelihood.weighting(inv, shifted.response, math.sqrt(xi_lo * xi_hi))
        nll_of = weighting.nll_of_differences
        error = lambda xi, d: float(nll_of(shifted.difference(xi, d)))  # noqa: E731
    d0, xi0, n_profile = _profile_scan(error, scan, xi_lo, xi_hi)
    bracket = (max(lo, d0 - step), min(hi, d0 + step))
    d, _, n_polish = _profile_polish(error, d0, xi0, bracket, xi_lo, xi_hi, fine=shifted.error)
    return d, n_profile + n_polish


#: The polish's stages (:func:`_profile_polish`): half-width of the bracket in ``δ`` [m] (the
#: first: the scan's step), tolerance in ``δ`` [m] and the step of the three-point profile in
#: ``ln ξ``. ξ moves by up to ~4 % of itself per cm of ``δ`` (the default bridge at 22 m/s, ξ
#: 2.6 %): the last stage's 0.05 mm keeps the noise-free estimate within 0.1 %; the first stage's
#: 0.15 covers ξ(δ) over the scan's step (it moves by 10-20 % over 1.5 m, twice the default step,
#: on the 35 m bridge).
_POLISH_STAGES = ((math.nan, 2e-2, 0.15), (0.04, 5e-4, 0.05), (4e-3, 5e-5, 0.02))


def _profile_polish(
    error: Callable[[float, float], float],
    d0: float,
    xi0: float,
    bracket: tuple[float, float],
    xi_lo: float,
    xi_hi: float,
    *,
    fine: Callable[[float, float], float] | None = None,
) -> tuple[float, float, int]:
    """The offset minimising the mismatch profiled over ξ, ``min_ξ E(ξ, δ)``, within ``bracket``:
    returns ``(δ [m], its ξ, evaluations)``.

    Bounded Brent in δ of the profile, each value the vertex of the parabola in ``ln ξ`` through
    ``E`` at three damping ratios (:class:`_ParabolicProfile`): first over ``bracket`` around the
    scan's ``(δ, ξ)`` to 2 cm, the three moved toward the vertex when it lies outside them (ξ(δ)
    is steep near the right offset); then twice over a narrower bracket around the last stage's
    ``(δ, ξ)``, the three fixed around its ξ and closer (a smooth function of δ for Brent, whose
    error, which moves the minimum by up to a few mm, shrinks with the distance of the centre from
    the profile's ξ): :data:`_POLISH_STAGES`.

    ``fine``: the mismatch of the later stages (default ``error``): the unweighted one after the
    likelihood's first stage (cheaper; the chain's likelihood then moves the wheels to its own
    minimum, :func:`~.position_share.position_fit`).

    Not Gauss-Newton on the residual (``least_squares`` in ``(ξ, δ)``, until issue 22's last
    part): shifting the wheels by δ also shifts the record's noise against the bridge. Its
    derivative is large (noise up to the low-pass) and enters ``JᵀJ``, while its share of the
    gradient, ``½ ∂‖noise‖²/∂δ``, is ~0 (the noise's energy does not depend on the shift): the
    Gauss-Newton steps were a small fraction of the way. At SNR 20 (35 m bridge, 12 m/s, the
    configured entrance 1 m off) it stopped at −1.46 m after 12 evaluations (−1.34 m after 50),
    for a profile minimum at −1.00 m, and ξ was 10 % off with an interval of ± 1.6 %.
    """
    n_eval = 0
    d, xi = d0, xi0
    for width, xatol, h in _POLISH_STAGES:
        lo, hi = bracket if math.isnan(width) else (max(bracket[0], d - width), min(bracket[1], d + width))
        if hi - lo <= xatol:
            continue
        stage_error = error if math.isnan(width) or fine is None else fine
        profile = _ParabolicProfile(stage_error, xi, h, xi_lo, xi_hi, adapt=math.isnan(width))
        profile(d)
        scipy.optimize.minimize_scalar(profile, bounds=(lo, hi), method="bounded", options={"xatol": xatol})
        n_eval += profile.n_eval
        _, d, xi = profile.best
    return float(d), float(xi), n_eval


#: The first stage's moves of its three damping ratios toward the vertex (at most, each at most
#: ``_JUMP`` steps): ξ(δ) is steep where the offset is right (noise-free, 0.2 → 2.6 % over 0.25 m).
_MOVES, _JUMP = 6, 8.0


class _ParabolicProfile:
    """``min_ξ E(ξ, δ)`` as the vertex of the parabola in ``ln ξ`` through ``E`` at three damping
    ratios ``h`` apart (:func:`_profile_polish`). ``adapt``: the three are moved to the last
    vertex whenever it falls outside them (the first stage, where ξ(δ) may move far); else fixed
    (a smooth function of δ)."""

    def __init__(
        self,
        error: Callable[[float, float], float],
        xi: float,
        h: float,
        xi_lo: float,
        xi_hi: float,
        *,
        adapt: bool,
    ) -> None:
        self.error, self.h, self.adapt = error, h, adapt
        self.u_lo, self.u_hi = math.log(xi_lo) + h, math.log(xi_hi) - h
        self.u0 = self._clip(math.log(xi))
        self.n_eval = 0
        self.best = (math.inf, math.nan, xi)

    def _clip(self, u: float) -> float:
        return min(max(u, self.u_lo), self.u_hi)

    def _vertex(self, d: float) -> tuple[float, float, float]:
        """(value, ln ξ, the vertex's offset from the centre in steps h)."""
        us = self.u0 + self.h * np.array([-1.0, 0.0, 1.0])
        e = np.array([self.error(math.exp(float(x)), d) for x in us])
        self.n_eval += 3
        den = e[0] - 2.0 * e[1] + e[2]
        if den > 0.0:
            t = 0.5 * float(e[0] - e[2]) / float(den)
            if abs(t) <= 1.0 or not self.adapt:  # within the three: the vertex
                t = float(np.clip(t, -2.0, 2.0))
                return float(e[1] - 0.25 * (e[0] - e[2]) * t), self.u0 + t * self.h, t
            k = int(np.argmin(e))  # outside them: the smallest of the three, and where to go
            return float(e[k]), self.u0 + float(np.clip(t, -_JUMP, _JUMP)) * self.h, t
        k = int(np.argmin(e))
        return float(e[k]), float(us[k]) + (k - 1) * self.h, float(k - 1) * 2.0

    def __call__(self, d: float) -> float:
        val, u, t = self._vertex(d)
        for _ in range(_MOVES):
            if not self.adapt or abs(t) <= 1.0 or self._clip(u) == self.u0:
                break
            self.u0 = self._clip(u)
            val, u, t = self._vertex(d)
        u = min(max(u, self.u_lo - self.h), self.u_hi + self.h)
        if val < self.best[0]:
            self.best = (val, float(d), math.exp(u))
        return val


#: Damping ratios at which the position scan evaluates the mismatch at each offset (log-spaced
#: over the search bounds), before the bounded refinement around the smallest.
_PROFILE_POINTS = 5
#: Tolerance of that refinement in ``ln ξ`` (5 % in ξ: enough to rank the offsets).
_PROFILE_XATOL = 0.05
#: Offsets whose smallest coarse mismatch is within this factor of the best one are refined
#: (a coarse value is the profile's upper bound; a 33 m bridge at ξ 8 %, SNR 20: 2.1× above the
#: refined one at the true offset, the wrong offsets 3-14× above).
_PROFILE_RANGE = 4.0


def _xi_bounds(opts: IdentificationOptions) -> tuple[float, float]:
    """The damping ratios the position search may take: the grid's, widened to the likelihood's
    grid (0.2-10 %) when that is the objective (the final ξ search covers it)."""
    lo, hi = opts.grid[0], opts.grid[-1]
    if opts.objective != "r_error":
        lo, hi = min(lo, opts.likelihood.grid[0]), max(hi, opts.likelihood.grid[-1])
    return float(lo), float(hi)


def _profile_scan(
    error: Callable[[float, float], float], scan: NDArray[Float], lo: float, hi: float
) -> tuple[float, float, int]:
    """The scanned offset whose mismatch minimised over ξ in ``[lo, hi]`` is smallest: returns
    ``(δ [m], its ξ, evaluations)``.

    At every offset the mismatch on :data:`_PROFILE_POINTS` log-spaced ξ; at the offsets whose
    smallest value is within :data:`_PROFILE_RANGE` of the best, bounded Brent in ``ln ξ`` between
    the neighbours of that smallest value."""
    u = np.linspace(math.log(lo), math.log(hi), _PROFILE_POINTS)
    coarse = np.array([[error(math.exp(float(x)), float(d)) for x in u] for d in scan])
    n_eval = coarse.size
    best = (math.inf, 0.0, 0.0)
    floor = float(coarse.min())
    for i, d in enumerate(scan):
        k = int(np.argmin(coarse[i]))
        if coarse[i, k] > _PROFILE_RANGE * floor:
            continue
        dd = float(d)
        res = scipy.optimize.minimize_scalar(
            lambda x, dd=dd: error(math.exp(float(x)), dd),
            bounds=(float(u[max(k - 1, 0)]), float(u[min(k + 1, u.size - 1)])),
            method="bounded",
            options={"xatol": _PROFILE_XATOL},
        )
        n_eval += int(res.nfev)
        e, x = (float(res.fun), float(res.x)) if float(res.fun) < coarse[i, k] else (coarse[i, k], u[k])
        if e < best[0]:
            best = (e, dd, math.exp(float(x)))
    return best[1], best[2], n_eval

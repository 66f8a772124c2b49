"""The bridge's stiffness with its damping, when the configured bridge model does not explain a
crossing: the joint (ξ, EJ) minimum of the paper's section 4.7.1.

The calibrated chain (:func:`~vbi_core.identification.identify_calibrated`) flags a crossing
``model_mismatch`` when the bridge-section mismatch is many times what the approach road and the
model tolerance allow. The vehicle is calibrated by then; what is left is the bridge model, and
its first suspect is the flexural stiffness ``EJ`` (a design value, cracking, bearings, the
asphalt's share): the paper identifies ξ and an EJ factor together from the same mismatch
(Figs. 15-17). :func:`fit_bridge_stiffness` minimises the drift-projected ``r_error`` over
``(ln ξ, ln f)`` (Nelder–Mead, bounded), scaling the modal model instead of solving the FE model
again (:meth:`~.response.BridgeResponse.with_stiffness`). The caller re-identifies ξ with the
bridge at the factor found and keeps it only when the misfit check then passes.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
import scipy

from ...models.bridge import Bridge
from ..inversion import ProfileInversion
from ..response import BridgeResponse
from .location import DriftProjectedRError

__all__ = [
    "STIFFNESS_BOUNDS",
    "Refit",
    "Stage",
    "StiffnessFit",
    "fit_bridge_stiffness",
    "refit_bridge_stiffness",
]

#: One bridge model's stage of the calibrated chain: the wheels' position shift [m], steps 1-3,
#: step 4 and the drift-projected r_error.
Stage: TypeAlias = tuple[float, ProfileInversion, BridgeResponse, DriftProjectedRError]

#: EJ factors searched (of the configured model's) [-].
STIFFNESS_BOUNDS = (0.8, 1.25)


@dataclass(frozen=True)
class StiffnessFit:
    """Result of :func:`fit_bridge_stiffness`.

    Attributes
    ----------
    factor : float
        EJ factor of the joint minimum, of the configured model's [-].
    damping : float
        ξ at the joint minimum [-].
    error : float
        Drift-projected ``r_error`` there [m²].
    at_bound : bool
        The factor is at a bound of the search: the data ask for more than it allows.
    evaluations : int
    """

    factor: float
    damping: float
    error: float
    at_bound: bool
    evaluations: int


def fit_bridge_stiffness(
    objective: DriftProjectedRError,
    damping: float,
    *,
    bounds: tuple[float, float] = STIFFNESS_BOUNDS,
    damping_bounds: tuple[float, float] = (1e-3, 0.2),
) -> StiffnessFit:
    """The joint (ξ, EJ-factor) minimum of ``objective`` (module docstring).

    Parameters
    ----------
    objective : DriftProjectedRError
        The crossing's drift-projected ``r_error`` with the configured bridge model.
    damping : float
        Start: ξ found with the configured model [-].
    bounds, damping_bounds : (float, float)
        Searched EJ factors and damping ratios [-].

    Examples
    --------
    >>> fit = fit_bridge_stiffness(objective, 0.03)  # doctest: +SKIP
    >>> fit.factor  # doctest: +SKIP
    1.03
    """
    base = objective.response
    lo, hi = math.log(bounds[0]), math.log(bounds[1])
    dlo, dhi = math.log(damping_bounds[0]), math.log(damping_bounds[1])
    start = min(max(math.log(damping), dlo), dhi)

    def error(u: np.ndarray) -> float:
        f = math.exp(float(u[1]))
        scaled = objective.with_response(base.with_stiffness(f))
        return float(scaled.errors(np.array([math.exp(float(u[0]))]))[0])

    # a simplex first along the valley's two axes: ξ by 10 %, EJ by 2 %
    simplex = np.array([[start, 0.0], [start + 0.1, 0.0], [start, 0.02]])
    res = scipy.optimize.minimize(
        error,
        np.array([start, 0.0]),
        method="Nelder-Mead",
        bounds=[(dlo, dhi), (lo, hi)],
        options={"initial_simplex": simplex, "xatol": 1e-4, "fatol": 0.0, "maxfev": 400},
    )
    ln_f = float(res.x[1])
    at_bound = min(ln_f - lo, hi - ln_f) < 1e-3
    return StiffnessFit(math.exp(ln_f), math.exp(float(res.x[0])), float(res.fun), at_bound, int(res.nfev))


@dataclass(frozen=True)
class Refit:
    """Result of :func:`refit_bridge_stiffness`: the EJ ``factor`` (of the configured model's),
    the bridge model at it, its ``stage`` and the fits made."""

    factor: float
    bridge: Bridge
    stage: Stage
    fits: int


def refit_bridge_stiffness(
    stage: Callable[[Bridge], Stage],
    bridge: Bridge,
    first: Stage,
    damping: float,
    *,
    bounds: tuple[float, float] = STIFFNESS_BOUNDS,
    tolerance: float = 2e-4,
    max_fits: int = 6,
) -> Refit | None:
    """EJ and ξ together, with the wheels located again against each bridge model.

    The bridge-position search compensates part of a stiffness error by a shift (a 3 % stiffer
    bridge, noise-free: −0.17 m on 25 m), so a joint (ξ, EJ) fit at the shift found with the
    configured model stops short (EJ × 1.025 for 1.03). The fit and the position search are
    alternated, ``f_{k+1} = f_k · fit(stage(f_k))``, and every other step extrapolated by Aitken's
    Δ² (Steffensen): the iteration converges linearly, 4-10× per step (measured).

    Parameters
    ----------
    stage : callable
        Bridge model → its :data:`Stage` (position search, steps 1-4).
    bridge : Bridge
        Configured bridge model.
    first : Stage
        ``stage(bridge)``, already computed.
    damping : float
        ξ found with the configured model [-].
    bounds : (float, float)
        EJ factors allowed in all [-].
    tolerance : float
        Converged when a fit changes the factor by less than this (relative).
    max_fits : int

    Returns
    -------
    Refit or None
        ``None`` when the data ask for a factor beyond ``bounds``.
    """
    factors = [1.0]
    current, xi, plain = first, damping, False
    for n in range(1, max_fits + 1):
        f = factors[-1]
        fit = fit_bridge_stiffness(current[3], xi, bounds=(bounds[0] / f, bounds[1] / f))
        if fit.at_bound:
            return None
        g = f * fit.factor
        if abs(fit.factor - 1.0) < tolerance:
            return Refit(f, _scaled(bridge, f), current, n)
        if plain:  # Steffensen: Δ² over (f_{k−1}, f_k, g)
            f0, f1 = factors[-2], f
            den = g - 2.0 * f1 + f0
            if abs(den) > 1e-12:
                g = min(max(g - (g - f1) ** 2 / den, bounds[0]), bounds[1])
        plain = not plain
        factors.append(g)
        current, xi = stage(_scaled(bridge, g)), fit.damping
    f = factors[-1]
    return Refit(f, _scaled(bridge, f), current, max_fits)


def _scaled(bridge: Bridge, factor: float) -> Bridge:
    return dataclasses.replace(bridge, stiffness_factor=bridge.stiffness_factor * factor)

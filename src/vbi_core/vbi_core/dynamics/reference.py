"""Closed-form reference solutions used to verify the FE/Wilson-θ simulator.

They share no code with the FE model: continuous-beam modal series and statics.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..models.bridge import Bridge

__all__ = ["midspan_influence_line", "moving_force_deflection"]

Float = np.float64


def moving_force_deflection(
    bridge: Bridge,
    force: float,
    speed: float,
    t: ArrayLike,
    x: float,
    *,
    n_terms: int = 40,
) -> NDArray[Float]:
    """Deflection (positive **down**) at ``x`` of a simply supported beam under a constant force.

    Frýba, *Vibration of Solids and Structures under Moving Loads* (1972), ch. 1: the force ``F``
    [N] enters at ``t = 0`` and moves at ``speed`` [m/s]; mode ``j`` obeys
    ``q_j'' + 2ξ_j ω_j q_j' + ω_j² q_j = 2F/(μL) sin(jπct/L)``, solved in closed form from rest,
    with ``ω_j = (jπ/L)² sqrt(EJ/μ)`` and ``ξ_j`` from the Rayleigh law of the bridge (ξ in modes
    1 and 2). Valid while the force is on the beam, ``0 ≤ t ≤ L/c``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Time since the force entered [s].
    x : float
        Position along the beam [m].
    n_terms : int
        Number of modes in the series.
    """
    tt = np.asarray(t, dtype=float)
    span, mu = bridge.span, bridge.mass_per_length
    j = np.arange(1, n_terms + 1)
    om = (j * np.pi / span) ** 2 * np.sqrt(bridge.flexural_rigidity / mu)
    alpha = 2 * bridge.damping_ratio * om[0] * om[1] / (om[0] + om[1])
    beta = 2 * bridge.damping_ratio / (om[0] + om[1])
    out = np.zeros_like(tt)
    f0 = 2.0 * force / (mu * span)
    for jj, w in zip(j, om, strict=True):
        xi = alpha / (2 * w) + beta * w / 2
        big_w = jj * np.pi * speed / span
        d = (w**2 - big_w**2) ** 2 + (2 * xi * w * big_w) ** 2
        a_p = f0 * (w**2 - big_w**2) / d
        b_p = -f0 * 2 * xi * w * big_w / d
        # homogeneous part from the roots of s² + 2ξωs + ω² (complex, or real when overdamped)
        s1, s2 = np.roots([1.0, 2 * xi * w, w**2]).astype(complex)
        k1 = (s2 * b_p - a_p * big_w) / (s1 - s2)
        k2 = -b_p - k1
        q = (
            a_p * np.sin(big_w * tt)
            + b_p * np.cos(big_w * tt)
            + (k1 * np.exp(s1 * tt) + k2 * np.exp(s2 * tt)).real
        )
        out += q * np.sin(jj * np.pi * x / span)
    return out


def midspan_influence_line(bridge: Bridge, a: ArrayLike) -> NDArray[Float]:
    """Static midspan deflection (positive down) per unit load at ``a`` [m/N].

    ``δ = a (3L² − 4a²) / (48 EJ)`` for ``a ≤ L/2``, symmetric; zero off the beam.
    """
    span, ei = bridge.span, bridge.flexural_rigidity
    aa = np.asarray(a, dtype=float)
    on = (aa >= 0) & (aa <= span)
    b = np.where(aa > span / 2, span - aa, aa)
    return np.where(on, b * (3 * span**2 - 4 * b**2) / (48 * ei), 0.0)

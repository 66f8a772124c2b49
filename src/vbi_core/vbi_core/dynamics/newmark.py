"""Newmark's average-acceleration method: a second integrator for the honest checks.

Data generated with another integrator than the identifier's Wilson-θ avoid the "inverse crime"
(SPEC §3). Registered as ``"newmark"`` (:mod:`~vbi_core.dynamics.recurrence`).

Reference: N. M. Newmark, "A method of computation for structural dynamics", J. Eng. Mech. Div.
ASCE 85 (1959) 67-94; β = 1/4, γ = 1/2 (unconditionally stable, no algorithmic damping).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import in_closed_interval, positive
from .recurrence import LinearStepIntegrator, register_integrator, square_matrices

__all__ = ["Newmark"]

Float = np.float64


@dataclass(frozen=True)
class Newmark(LinearStepIntegrator):
    """Newmark-β with time step ``dt`` [s]; the default is the average-acceleration rule."""

    dt: float
    beta: float = 0.25
    gamma: float = 0.5

    def __post_init__(self) -> None:
        positive("dt", self.dt)
        in_closed_interval("beta", self.beta, 0.0, 0.5)
        in_closed_interval("gamma", self.gamma, 0.5, 1.0)

    def operator(
        self, m: ArrayLike, c: ArrayLike, k: ArrayLike
    ) -> tuple[NDArray[Float], NDArray[Float], NDArray[Float]]:
        """The step ``x[n+1] = A x[n] + B0 f[n] + B1 f[n+1]``, ``x = (u, v, a)`` (B0 = 0)."""
        m_, c_, k_ = square_matrices(m, c, k)
        n = m_.shape[0]
        dt, be, ga = self.dt, self.beta, self.gamma
        eye = np.eye(n)
        d_inv = np.linalg.inv(m_ + ga * dt * c_ + be * dt**2 * k_)
        au = -d_inv @ k_
        av = -d_inv @ (c_ + dt * k_)
        aa = -d_inv @ ((1 - ga) * dt * c_ + (0.5 - be) * dt**2 * k_)
        big_a = np.block(
            [
                [
                    eye + be * dt**2 * au,
                    dt * eye + be * dt**2 * av,
                    (0.5 - be) * dt**2 * eye + be * dt**2 * aa,
                ],
                [ga * dt * au, eye + ga * dt * av, (1 - ga) * dt * eye + ga * dt * aa],
                [au, av, aa],
            ]
        )
        b1 = np.vstack([be * dt**2 * d_inv, ga * dt * d_inv, d_inv])
        return big_a, np.zeros_like(b1), b1

    def sdof_operators(
        self, omega: ArrayLike, xi: ArrayLike
    ) -> tuple[NDArray[Float], NDArray[Float], NDArray[Float]]:
        """:meth:`operator` of unit-mass oscillators, shapes (k, 3, 3), (k, 3), (k, 3)."""
        om = np.atleast_1d(np.asarray(omega, dtype=float))
        xis = np.broadcast_to(np.asarray(xi, dtype=float), om.shape)
        ops = [self.operator([[1.0]], [[2.0 * x * w]], [[w * w]]) for w, x in zip(om, xis, strict=True)]
        return (
            np.stack([o[0] for o in ops]),
            np.stack([o[1][:, 0] for o in ops]),
            np.stack([o[2][:, 0] for o in ops]),
        )


register_integrator("newmark", lambda dt, **_: Newmark(dt))

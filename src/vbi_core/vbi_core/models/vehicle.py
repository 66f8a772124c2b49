"""The 2-DOF half-car (paper section 2.1, eqs. 1-3, 5, 8; SPEC table 1).

Degrees of freedom ``q = (y_s, θ_s)``: body bounce [m] (positive up, from static equilibrium) and
pitch [rad]. Axle 1 is the front axle. The contact kinematics of eq. (3) map ``q`` to the vertical
motion above each axle, ``z = T q`` with ``T = [[1, D1], [1, -D2]]`` (axle 1 moves with
``y_s + D1 θ_s``, axle 2 with ``y_s - D2 θ_s``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from .._validate import positive

__all__ = ["STANDARD_GRAVITY", "HalfCar"]

#: Gravity [m/s²] used for the static axle loads: the value behind the paper's P1 = 61778 N.
STANDARD_GRAVITY = 9.806

Float = np.float64


@dataclass(frozen=True)
class HalfCar:
    """Half-car vehicle model (paper Fig. 1, Table 1).

    Parameters
    ----------
    body_mass : float
        Sprung mass ``m_s`` [kg].
    pitch_inertia : float
        Pitch moment of inertia ``I_s`` [kg m²].
    d1, d2 : float
        Distance from the centre of gravity to axle 1 (front) and axle 2 (rear) [m].
    k1, k2 : float
        Combined tyre/suspension stiffness at axle 1 and 2 [N/m].
    c1, c2 : float
        Combined suspension damping at axle 1 and 2 [N s/m].
    """

    body_mass: float = 18000.0
    pitch_inertia: float = 55500.0
    d1: float = 1.95
    d2: float = 1.05
    k1: float = 2.0e6
    k2: float = 5.0e6
    c1: float = 10.0e3
    c2: float = 20.0e3

    def __post_init__(self) -> None:
        for name in ("body_mass", "pitch_inertia", "d1", "d2", "k1", "k2"):
            positive(f"vehicle.{name}", getattr(self, name))
        for name in ("c1", "c2"):
            positive(f"vehicle.{name}", getattr(self, name))

    @classmethod
    def paper(cls) -> HalfCar:
        """The vehicle of Table 1 (2.39 Hz pitch, 3.18 Hz bounce)."""
        return cls()

    @classmethod
    def frequency_matched(cls) -> HalfCar:
        """The vehicle of paper section 4.8 (4.61 Hz pitch, 5.66 Hz bounce)."""
        return cls(k1=7.96e6, k2=1.48e7)

    def with_stiffness_factor(self, factor_k1: float = 1.0, factor_k2: float = 1.0) -> HalfCar:
        """A copy with K1 and K2 multiplied (suspension-stiffness error studies, paper 4.7.2)."""
        return replace(self, k1=self.k1 * factor_k1, k2=self.k2 * factor_k2)

    @property
    def wheelbase(self) -> float:
        """Axle spacing ``D1 + D2`` [m]."""
        return self.d1 + self.d2

    @property
    def contact_matrix(self) -> NDArray[Float]:
        """``T`` (2, 2): vertical motion above axle i is ``(T q)_i`` (eq. 3 sign convention)."""
        return np.array([[1.0, self.d1], [1.0, -self.d2]])

    @property
    def mass_matrix(self) -> NDArray[Float]:
        """``diag(m_s, I_s)`` (2, 2) [kg, kg m²]."""
        return np.diag([self.body_mass, self.pitch_inertia])

    @property
    def axle_stiffness(self) -> NDArray[Float]:
        """``diag(K1, K2)`` [N/m]."""
        return np.diag([self.k1, self.k2])

    @property
    def axle_damping(self) -> NDArray[Float]:
        """``diag(C1, C2)`` [N s/m]."""
        return np.diag([self.c1, self.c2])

    @property
    def stiffness_matrix(self) -> NDArray[Float]:
        """``T^T diag(K) T`` (2, 2), from eqs. (1)-(3)."""
        t = self.contact_matrix
        return t.T @ self.axle_stiffness @ t

    @property
    def damping_matrix(self) -> NDArray[Float]:
        """``T^T diag(C) T`` (2, 2), from eqs. (1)-(3)."""
        t = self.contact_matrix
        return t.T @ self.axle_damping @ t

    def natural_frequencies(self) -> tuple[float, float]:
        """Undamped natural frequencies [Hz], ascending (pitch then bounce for Table 1)."""
        w2 = np.linalg.eigvals(np.linalg.solve(self.mass_matrix, self.stiffness_matrix))
        f = np.sort(np.sqrt(w2.real)) / (2.0 * np.pi)
        return float(f[0]), float(f[1])

    def static_axle_loads(self, g: float = STANDARD_GRAVITY) -> tuple[float, float]:
        """Static loads ``P1 = m g D2/(D1+D2)``, ``P2 = m g D1/(D1+D2)`` [N] (paper section 2.1)."""
        w = self.body_mass * positive("g", g)
        return w * self.d2 / self.wheelbase, w * self.d1 / self.wheelbase

    def road_load(self, w_contact: NDArray[Float], w_contact_rate: NDArray[Float]) -> NDArray[Float]:
        """Generalised force on ``q`` from the motion under the wheels (eqs. 1-3).

        Parameters
        ----------
        w_contact, w_contact_rate : ndarray, shape (n, 2)
            Total displacement ``w_v,i`` [m] and its time derivative [m/s] under each wheel.

        Returns
        -------
        ndarray, shape (n, 2)
            ``T^T (diag(K) w + diag(C) ẇ)`` [N, N m].
        """
        k = np.array([self.k1, self.k2])
        c = np.array([self.c1, self.c2])
        return (w_contact * k + w_contact_rate * c) @ self.contact_matrix

    def tyre_forces(
        self,
        q: NDArray[Float],
        q_rate: NDArray[Float],
        w_contact: NDArray[Float],
        w_contact_rate: NDArray[Float],
    ) -> NDArray[Float]:
        """Dynamic wheel forces ``F_t,i`` [N] of eq. (3), shape (n, 2)."""
        t = self.contact_matrix
        k = np.array([self.k1, self.k2])
        c = np.array([self.c1, self.c2])
        return k * (q @ t.T - w_contact) + c * (q_rate @ t.T - w_contact_rate)

    def axle_accelerations(self, q_acc: NDArray[Float]) -> NDArray[Float]:
        """Axle accelerations of eq. (8), ``ÿ_s + D1 θ̈_s`` and ``ÿ_s − D2 θ̈_s`` [m/s²], (n, 2)."""
        return q_acc @ self.contact_matrix.T

"""The 2-DOF half-car (paper section 2.1, eqs. 1-3, 5, 8; SPEC table 1).

Degrees of freedom ``q = (y_s, θ_s)``: body bounce [m] (positive up, from static equilibrium) and
pitch [rad]. Axle 1 is the front axle. The contact kinematics of eq. (3) map ``q`` to the vertical
motion above each axle, ``z = T q`` with ``T = [[1, D1], [1, -D2]]`` (axle 1 moves with
``y_s + D1 θ_s``, axle 2 with ``y_s - D2 θ_s``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import ClassVar

import numpy as np
import scipy
from numpy.typing import NDArray

from .._validate import positive
from ..parameters import check
from .pitching_body import PitchingBody
from .vehicle_model import WheelMotion, register_vehicle_model

__all__ = ["STANDARD_GRAVITY", "HalfCar"]

#: Gravity [m/s²] used for the static axle loads: the value behind the paper's P1 = 61778 N.
STANDARD_GRAVITY = 9.806

Float = np.float64


@dataclass(frozen=True)
class HalfCar(PitchingBody):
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

    #: Generalised coordinates ``q = (y_s, θ_s)``: bounce [m] and pitch [rad].
    n_dof: ClassVar[int] = 2
    #: What the approach-road calibration may fit: its names → the fields they scale.
    calibration_fields: ClassVar[Mapping[str, str]] = MappingProxyType(
        {"k1": "k1", "k2": "k2", "c1": "c1", "c2": "c2", "inertia": "pitch_inertia", "mass": "body_mass"}
    )
    #: Fitted by default (the body mass comes from the weighed axle loads).
    default_calibration: ClassVar[tuple[str, ...]] = ("k1", "k2", "c1", "c2", "inertia")

    def __post_init__(self) -> None:
        for name in ("body_mass", "pitch_inertia", "d1", "d2", "k1", "k2", "c1", "c2"):
            check(f"vehicle.{name}", getattr(self, name))

    @classmethod
    def paper(cls) -> HalfCar:
        """The vehicle of Table 1 (2.39 Hz pitch, 3.18 Hz bounce)."""
        return cls()

    @classmethod
    def from_axle_loads(
        cls,
        front: float,
        rear: float,
        *,
        wheelbase: float,
        gravity: float = STANDARD_GRAVITY,
        **fields: float,
    ) -> HalfCar:
        """The half-car whose body mass and centre of gravity follow from weighed axle loads.

        ``m_s = (P1 + P2)/g``, ``D1 = L P2/(P1 + P2)``, ``D2 = L P1/(P1 + P2)`` (the static
        balance of paper section 2.1 inverted), with ``L`` the wheelbase [m]; ``fields`` set the
        other parameters (``pitch_inertia``, ``k1`` ...).

        Examples
        --------
        >>> car = HalfCar.from_axle_loads(61778.0, 114730.0, wheelbase=3.0)
        >>> round(car.body_mass), round(car.d1, 3)
        (18000, 1.95)
        """
        total = positive("front + rear axle load", front + rear)
        return cls(
            body_mass=total / gravity, d1=wheelbase * rear / total, d2=wheelbase * front / total, **fields
        )

    @classmethod
    def frequency_matched(cls) -> HalfCar:
        """The vehicle of paper section 4.8 (4.61 Hz pitch, 5.66 Hz bounce)."""
        return cls(k1=7.96e6, k2=1.48e7)

    def with_stiffness_factor(self, factor_k1: float = 1.0, factor_k2: float = 1.0) -> HalfCar:
        """A copy with K1 and K2 multiplied (suspension-stiffness error studies, paper 4.7.2)."""
        return replace(self, k1=self.k1 * factor_k1, k2=self.k2 * factor_k2)

    @property
    def assumed_state(self) -> tuple[float, ...]:
        """Assumed initial state of paper 4.6.3: bounce 2 mm, the rest zero (y_s, θ_s, ẏ_s, θ̇_s)."""
        return (2e-3, 0.0, 0.0, 0.0)

    @property
    def settling_time(self) -> float:
        """10 suspension time constants ``C_i/K_i`` [s]: the start of the wheel ODE has decayed."""
        return 10.0 * max(self.c1 / self.k1, self.c2 / self.k2)

    @property
    def mass_matrix(self) -> NDArray[Float]:
        """``diag(m_s, I_s)`` (2, 2) [kg, kg m²]: the body's (:attr:`body_mass_matrix`)."""
        return self.body_mass_matrix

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

    def noise_transfer(self, s: NDArray[np.complex128]) -> NDArray[np.complex128]:
        """Steps 1-3 in the Laplace domain, (n_f, 2, 2): ``W_v,i = Σ_j G_ij(s) a_j`` with
        ``G = diag(1/s²) + diag(1/(K + C s)) A``, ``A = T⁻ᵀ M T⁻¹`` (the tyre force
        ``F_t = −A a`` through eq. 3's ``e = F_t/(K + C s)``, the body's ``z = a/s²``)."""
        t = self.contact_matrix
        a_mat = np.linalg.solve(t.T, self.mass_matrix @ np.linalg.inv(t))
        k = np.array([self.k1, self.k2])[None, :, None]
        c = np.array([self.c1, self.c2])[None, :, None]
        sc = s[:, None, None]
        return np.eye(2)[None] / sc**2 + a_mat[None] / (k + c * sc)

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

    def wheel_motion(
        self, acceleration: NDArray[Float], dt: float, initial_state: NDArray[Float], gravity: float
    ) -> WheelMotion:
        """Steps 1-3 of the paper (section 3) for this half-car.

        1. Axle accelerations → body accelerations (eq. 8 inverted): ``a = T q̈``.
        2. Eqs. (1), (2), (5): ``T^T F_t = −M q̈`` and ``R = P − F_t``.
        3. The body motion by integrating ``q̈`` (linear between samples, the β = 1/6 rule), then
           eq. (3) as ``C ẇ + K w = K z + C ż − F_t`` for each wheel, solved exactly for inputs
           linear between samples (the paper uses Runge–Kutta).

        Parameters
        ----------
        acceleration : ndarray, shape (..., n, 2)
            Axle accelerations [m/s²], front then rear, gravity removed; leading axes are
            independent records of the same length (e.g. the bootstrap's noise draws).
        dt : float
            Sampling interval [s].
        initial_state : ndarray, shape (4,)
            ``(y_s, θ_s, ẏ_s, θ̇_s)`` at the first sample.
        gravity : float
            ``g`` [m/s²] for the static loads.

        Returns
        -------
        WheelMotion
            Its arrays with the leading axes of ``acceleration``.
        """
        t = self.contact_matrix
        t_inv = np.asarray(np.linalg.inv(t), dtype=Float)
        # T^T F_t = −M q̈ with q̈ = T⁻¹ a: F_t = −T⁻ᵀ M T⁻¹ a; channel by channel, since 2 × 2
        # products over long (..., n, 2) arrays are slow
        acc = [acceleration[..., 0], acceleration[..., 1]]
        tyre = [-f for f in _mix(t_inv.T @ self.mass_matrix @ t_inv, acc)]
        loads = self.static_axle_loads(gravity)
        # the motion above each axle z = T q, integrated from the axle accelerations themselves
        z0, z_rate0 = t @ initial_state[:2], t @ initial_state[2:]
        z, z_rate = zip(
            *(_integrate(acc[i], dt, float(z0[i]), float(z_rate0[i])) for i in range(2)), strict=True
        )
        w_v = [
            _wheel_displacement(k, c, z[i], z_rate[i], tyre[i], dt)
            for i, (k, c) in enumerate(((self.k1, self.c1), (self.k2, self.c2)))
        ]
        body = [*_mix(t_inv, list(z)), *_mix(t_inv, list(z_rate))]
        return WheelMotion(
            np.stack(tyre, axis=-1),
            np.stack([loads[0] - tyre[0], loads[1] - tyre[1]], axis=-1),
            tuple(body),
            np.stack(w_v, axis=-1),
        )


def _mix(m: NDArray[Float], channels: list[NDArray[Float]]) -> list[NDArray[Float]]:
    """``m @ (c_0, c_1)`` for two channels (..., n) each: the channels of ``(..., n, 2) @ mᵀ``."""
    return [m[j, 0] * channels[0] + m[j, 1] * channels[1] for j in range(2)]


def _integrate(acc: NDArray[Float], dt: float, x0: float, v0: float) -> tuple[NDArray[Float], NDArray[Float]]:
    """Displacement and velocity (..., n) from accelerations (..., n) linear between samples
    (the Newmark/Wilson β = 1/6 rule), from ``x0``, ``v0`` at the first sample."""
    shape = (*acc.shape[:-1], 1)
    vel = np.concatenate(
        [np.full(shape, v0), v0 + np.cumsum(0.5 * dt * (acc[..., 1:] + acc[..., :-1]), axis=-1)], axis=-1
    )
    incr = dt * vel[..., :-1] + dt**2 / 6.0 * (acc[..., 1:] + 2.0 * acc[..., :-1])
    disp = np.concatenate([np.full(shape, x0), x0 + np.cumsum(incr, axis=-1)], axis=-1)
    return disp, vel


def _wheel_displacement(
    k: float, c: float, z: NDArray[Float], z_rate: NDArray[Float], tyre: NDArray[Float], dt: float
) -> NDArray[Float]:
    """Eq. (3) for one wheel as ``C ẇ + K w = K z + C ż − F_t``, exact for inputs linear between
    samples; arrays (..., n) [m, m/s, N]."""
    u = (k * z + c * z_rate - tyre) / c
    a = k / c
    e = np.exp(-a * dt)
    i0 = (1.0 - e) / a
    i1 = (dt / a - (1.0 - e) / a**2) / dt
    w0 = z[..., 0] - tyre[..., 0] / k  # spring relation; the damper term decays
    # w[n+1] = e w[n] + (i0 − i1) u[n] + i1 u[n+1]
    out = np.empty_like(z)
    out[..., 0] = w0
    zi = (e * w0 + (i0 - i1) * u[..., 0])[..., None]
    out[..., 1:] = scipy.signal.lfilter([i1, i0 - i1], [1.0, -e], u[..., 1:], axis=-1, zi=zi)[0]
    return out


register_vehicle_model(
    "half_car",
    HalfCar,
    presets={"paper": HalfCar.paper, "frequency_matched": HalfCar.frequency_matched},
    default_preset="paper",
)

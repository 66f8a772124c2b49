"""Steps 1-3 of the identification for the half-car with axle masses
(:class:`~vbi_core.models.vehicle_axles.HalfCarAxles`, ``docs/vehicle_axles.md``): from the two
accelerometers (on the axles or on the body) to the total displacement under each wheel, the
body's free vibration that the record cannot settle (``transient_basis``), and the same steps in
the Laplace domain (``noise_transfer``, the likelihood's noise floor)."""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .linear_ode import free_response, modal_response, tyre_contact
from .vehicle import _integrate, _mix, _wheel_displacement
from .vehicle_model import WheelMotion

__all__ = ["AxleInversion"]

Float = np.float64


class AxleInversion:
    """The inverse steps of :class:`HalfCarAxles` (a mixin: the model's fields and matrices are
    its own)."""

    if TYPE_CHECKING:
        body_mass: float
        pitch_inertia: float
        k1: float
        k2: float
        c1: float
        c2: float
        axle_mass1: float
        axle_mass2: float
        kt1: float
        kt2: float
        ct1: float
        ct2: float
        sensors: str

        @property
        def contact_matrix(self) -> NDArray[Float]: ...

        @property
        def body_mass_matrix(self) -> NDArray[Float]: ...

        def static_axle_loads(self, g: float = ...) -> tuple[float, float]: ...

    def noise_transfer(self, s: NDArray[np.complex128]) -> NDArray[np.complex128]:
        """Steps 1-3 in the Laplace domain, (n_f, 2, 2): ``W_i = Σ_j G_ij(s) a_j`` (what the
        likelihood's noise spectrum needs). Axle sensors: ``Y_a = a/s²``, the body
        ``Q_b = H(s) Y_a`` (``H`` of the suspension-driven body), ``S = (K + C s)(T H − I) Y_a``;
        body sensors: ``Z = a/s²``, ``S = −T⁻ᵀ M_b T⁻¹ a``, ``Y_a = Z − S/(K + C s)``; both:
        ``F_t = S − M_a s² Y_a``, ``W = Y_a − F_t/(K_t + C_t s)``."""
        t = self.contact_matrix
        eye = np.eye(2)[None]
        sc = s[:, None, None]
        ks = np.diag([self.k1, self.k2])[None] + sc * np.diag([self.c1, self.c2])[None]  # K + C s
        kt = np.diag([self.kt1, self.kt2])[None] + sc * np.diag([self.ct1, self.ct2])[None]
        ma = np.diag([self.axle_mass1, self.axle_mass2])[None]
        if self.sensors == "axle":
            ya = eye / sc**2
            # M_b s² Q + Tᵀ (K + C s) T Q = Tᵀ (K + C s) Y_a
            mb = self.body_mass_matrix[None] * sc**2
            h = np.linalg.solve(mb + t.T[None] @ ks @ t[None], t.T[None] @ ks)
            susp = ks @ (t[None] @ h - eye) @ ya
        else:
            a_b = np.linalg.solve(t.T, self.body_mass_matrix @ np.linalg.inv(t))
            susp = -np.broadcast_to(a_b[None], ks.shape)
            ya = eye / sc**2 - np.linalg.solve(ks, susp)
        tyre = susp - ma * sc**2 @ ya
        return np.asarray(ya - np.linalg.solve(kt, tyre))

    # --- steps 1-3 ------------------------------------------------------------------------------
    def wheel_motion(
        self, acceleration: NDArray[Float], dt: float, initial_state: NDArray[Float], gravity: float
    ) -> WheelMotion:
        """Steps 1-3 for this model (module docstring).

        Parameters
        ----------
        acceleration : ndarray, shape (..., n, 2)
            The two accelerometers [m/s²], front then rear, gravity removed.
        dt : float
            Sampling interval [s].
        initial_state : ndarray, shape (8,)
            ``(q, q̇)`` at the first sample.
        gravity : float
            ``g`` [m/s²] for the static loads.

        Returns
        -------
        WheelMotion
            ``body_state`` is ``(q, q̇)`` (..., n, 8).
        """
        acc = [acceleration[..., 0], acceleration[..., 1]]
        q0, v0 = np.asarray(initial_state[:4], dtype=Float), np.asarray(initial_state[4:], dtype=Float)
        if self.sensors == "axle":
            motion = [_integrate_sampled(acc[i], dt, float(q0[2 + i]), float(v0[2 + i])) for i in range(2)]
            ya, ya_rate = [m[0] for m in motion], [m[1] for m in motion]
            qb, qb_rate = self._body_response(ya, ya_rate, dt, q0[:2], v0[:2])
            t = self.contact_matrix
            z, z_rate = _mix(t, qb), _mix(t, qb_rate)
            susp = [
                k * (z[i] - ya[i]) + c * (z_rate[i] - ya_rate[i])
                for i, (k, c) in enumerate(((self.k1, self.c1), (self.k2, self.c2)))
            ]
            ya_acc = acc
        else:
            ya, ya_rate, ya_acc, susp, qb, qb_rate = self._axles_from_body(acc, dt, q0, v0)
        tyre = [susp[0] - self.axle_mass1 * ya_acc[0], susp[1] - self.axle_mass2 * ya_acc[1]]
        w_v = [
            tyre_contact(kt, ct, ya[i], ya_rate[i], tyre[i], dt)
            for i, (kt, ct) in enumerate(((self.kt1, self.ct1), (self.kt2, self.ct2)))
        ]
        loads = self.static_axle_loads(gravity)
        body = [*qb, ya[0], ya[1], *qb_rate, ya_rate[0], ya_rate[1]]
        return WheelMotion(
            np.stack(tyre, axis=-1),
            np.stack([loads[0] - tyre[0], loads[1] - tyre[1]], axis=-1),
            tuple(body),
            np.stack(w_v, axis=-1),
        )

    def transient_basis(self, n: int, dt: float) -> tuple[NDArray[Float], NDArray[Float]]:
        """What the unknown initial body state adds to the wheel displacements and to the tyre
        forces, (k, n, 2) each [m, N per unit state]: the response of :meth:`wheel_motion` to each
        unit initial body state (``y_s``, ``θ_s``, ``ẏ_s``, ``θ̇_s``) with the axles at rest and no
        acceleration, which decays to zero (the affine drift of a wrong initial axle state is the
        linear correction's). ``k = 4`` with axle sensors (the body's free vibration does not
        settle within a record), ``0`` with body sensors (a wrong initial state only adds an
        affine drift, and the suspension's ODE settles)."""
        if self.sensors != "axle":
            return np.zeros((0, n, 2)), np.zeros((0, n, 2))
        return _cached_transient(self, n, dt)

    def _transient_basis(self, n: int, dt: float) -> tuple[NDArray[Float], NDArray[Float]]:
        # the body's free vibration, axles at rest: the suspension forces S = K T q_b + C T q̇_b
        # (= the tyre forces F_t, the axles having no acceleration) per unit initial state
        a_mat, _ = self._body_state_space()
        t = self.contact_matrix
        forces_of_state = np.hstack([np.diag([self.k1, self.k2]) @ t, np.diag([self.c1, self.c2]) @ t])
        force = free_response(a_mat, forces_of_state, n, dt)  # (4 states, n, 2)
        w = np.stack(
            [
                tyre_contact(kt, ct, np.zeros((4, n)), np.zeros((4, n)), force[..., i], dt)
                for i, (kt, ct) in enumerate(((self.kt1, self.ct1), (self.kt2, self.ct2)))
            ],
            axis=-1,
        )
        return np.ascontiguousarray(w), np.ascontiguousarray(force)

    def _body_response(
        self,
        ya: list[NDArray[Float]],
        ya_rate: list[NDArray[Float]],
        dt: float,
        qb0: NDArray[Float],
        vb0: NDArray[Float],
    ) -> tuple[list[NDArray[Float]], list[NDArray[Float]]]:
        """The body's ``q_b, q̇_b`` (2 channels each, (..., n)) driven through its suspension by the
        axle motion: ``ẋ = A x + B u``, ``x = (q_b, q̇_b)``, ``u = (y_a, ẏ_a)``."""
        a_mat, b_mat = self._body_state_space()
        x = modal_response(
            a_mat, b_mat, [ya[0], ya[1], ya_rate[0], ya_rate[1]], dt, np.concatenate([qb0, vb0])
        )
        return [x[0], x[1]], [x[2], x[3]]

    def _body_state_space(self) -> tuple[NDArray[Float], NDArray[Float]]:
        t = self.contact_matrix
        ks, cs = np.diag([self.k1, self.k2]), np.diag([self.c1, self.c2])
        minv = np.linalg.inv(self.body_mass_matrix)
        a = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ t.T @ ks @ t, -minv @ t.T @ cs @ t]])
        b = np.block([[np.zeros((2, 4))], [minv @ t.T @ ks, minv @ t.T @ cs]])
        return a, b

    def _axles_from_body(
        self, acc: list[NDArray[Float]], dt: float, q0: NDArray[Float], v0: NDArray[Float]
    ) -> tuple[list[NDArray[Float]], ...]:
        """Body sensors: the body's motion, the suspension forces and the axles' motion."""
        t = self.contact_matrix
        t_inv = np.asarray(np.linalg.inv(t), dtype=Float)
        z0, z_rate0 = t @ q0[:2], t @ v0[:2]
        z, z_rate = zip(
            *(_integrate(acc[i], dt, float(z0[i]), float(z_rate0[i])) for i in range(2)), strict=True
        )
        # Tᵀ S = −M_b q̈_b with q̈_b = T⁻¹ a: S = −T⁻ᵀ M_b T⁻¹ a
        susp = [-f for f in _mix(t_inv.T @ self.body_mass_matrix @ t_inv, acc)]
        ya, ya_rate, ya_acc = [], [], []
        for i, (k, c) in enumerate(((self.k1, self.c1), (self.k2, self.c2))):
            # the suspension deflection s = z − y_a of C ṡ + K s = S: y_a = z − s
            y = _wheel_displacement(k, c, z[i], z_rate[i], susp[i], dt)
            s = z[i] - y
            s_rate = (susp[i] - k * s) / c
            s_acc = (np.gradient(susp[i], dt, axis=-1) - k * s_rate) / c
            ya.append(y)
            ya_rate.append(z_rate[i] - s_rate)
            ya_acc.append(acc[i] - s_acc)
        qb, qb_rate = _mix(t_inv, list(z)), _mix(t_inv, list(z_rate))
        return ya, ya_rate, ya_acc, susp, qb, qb_rate


def _integrate_sampled(
    acc: NDArray[Float], dt: float, x0: float, v0: float
) -> tuple[NDArray[Float], NDArray[Float]]:
    """Displacement and velocity (..., n) of a smooth motion from samples of its acceleration
    (..., n) [m/s²], from ``x0`` [m], ``v0`` [m/s] at the first sample: the linear-acceleration rule
    with its ``O(Δt²)`` error removed (the Numerov/Störmer correction, e.g. Hairer, Nørsett and
    Wanner, *Solving ODEs I*, 1993, §III.10). On samples of ``e^{iωt}`` the rule's displacement and
    velocity are the exact ones times ``1 − (ωΔt)²/12 + O((ωΔt)⁴)`` (its transfer functions
    ``Δt² (2 + cos ωΔt) / (6 (cos ωΔt − 1))`` and ``(Δt/2) cot(ωΔt/2)``); ``−Δt²/12 · a`` and
    ``−Δt²/12 · ȧ`` cancel that term. With axle sensors this matters: the axles' hop (10-25 Hz)
    sits on stiff tyres, and ``w = y_a − F_t/K_t`` is small beside ``y_a`` there."""
    disp, vel = _integrate(acc, dt, x0, v0)
    jerk = np.gradient(acc, dt, axis=-1) if acc.shape[-1] > 1 else np.zeros_like(acc)
    c = dt * dt / 12.0
    return disp - c * (acc - acc[..., :1]), vel - c * (jerk - jerk[..., :1])


@functools.lru_cache(maxsize=32)
def _cached_transient(model: AxleInversion, n: int, dt: float) -> tuple[NDArray[Float], NDArray[Float]]:
    """:meth:`AxleInversion.transient_basis` once per (frozen, hashable) model, length and step:
    every stage of one crossing (position scan, polish, estimate) asks for it again. Read-only."""
    w, force = model._transient_basis(n, dt)
    w.setflags(write=False)
    force.setflags(write=False)
    return w, force

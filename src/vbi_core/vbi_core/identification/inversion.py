"""Steps 1-3 of the identification: axle accelerations → contact forces and the total
displacement under each wheel, and the geometry of the two wheels' comparison (step 6).

1. Axle accelerations → body accelerations (eq. 8 inverted).
2. Eqs. (1), (2) → dynamic tyre forces ``F_t,i``; eq. (5) → contact forces ``R_i = P_i − F_t,i``.
3. The body motion by integrating the accelerations (linear acceleration between samples, the
   Wilson/Newmark β = 1/6 rule), then eq. (3) as a first-order ODE for the total displacement
   under each wheel ``w_v,i``, solved exactly for inputs linear between samples (the paper uses
   Runge–Kutta); then the linear correction of ``w_v,2`` that makes the two wheels' totals agree
   over both supports (paper 4.6.3).
"""

from __future__ import annotations

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from .._validate import finite_array, positive
from ..errors import DataError
from ..models.measurement import lowpass as lowpass_filter
from ..models.vehicle_model import VehicleModel, WheelMotion
from .options import IdentificationOptions
from .record import AxleRecord
from .shared_steps import shared

__all__ = ["ProfileInversion", "settles"]

Float = np.float64


class ProfileInversion:
    """Steps 1-3 for one record and vehicle model, and the comparison geometry of step 6.

    Parameters
    ----------
    record : AxleRecord
    vehicle : VehicleModel
        E.g. :class:`~vbi_core.models.vehicle.HalfCar`.
    span : float
        Bridge span [m].
    initial_state : array_like, shape (4,), optional
        The vehicle's ``(q, q̇)`` at the first sample (the half-car's ``(y_s, θ_s, ẏ_s, θ̇_s)``);
        default the vehicle's ``assumed_state`` (paper 4.6.3).
    options : IdentificationOptions
    """

    def __init__(
        self,
        record: AxleRecord,
        vehicle: VehicleModel,
        span: float,
        initial_state: ArrayLike | None = None,
        options: IdentificationOptions | None = None,
    ) -> None:
        self.options = options or IdentificationOptions()
        self.record = record
        self.vehicle = vehicle
        self.span = positive("bridge span", span)
        state0 = finite_array(
            "initial_state", vehicle.assumed_state if initial_state is None else initial_state, ndim=1
        )
        n_state = 2 * vehicle.n_dof
        if state0.shape != (n_state,):
            raise DataError(
                f"initial_state must be the vehicle's (q, q̇), shape ({n_state},) (got {state0.shape})"
            )
        self.initial_state = state0
        fs = record.sampling_rate
        self.dt = 1.0 / fs
        x_front = record.position
        x_rear = x_front - vehicle.wheelbase
        self.x = np.stack([x_front, x_rear], axis=1)
        self._steady: bool | None = None
        self._drift: _DriftSystem | tuple[()] | None = None  # :meth:`_drift_system`, once
        self._rear_time: NDArray[Float] | None = None  # :meth:`_front_time_at_rear`, once
        self._check_coverage()
        motion = self.motion(record.acceleration)  # steps 1-3
        self.tyre_force = motion.tyre_force
        self.contact_force = motion.contact_force
        self.w_v = motion.wheel_displacement
        basis = getattr(vehicle, "transient_basis", None)
        n = record.n_samples
        #: (k, n, 2) each: what the unknown initial state adds to ``w_v`` and to the tyre forces
        #: beyond an affine drift (``VehicleModel.transient_basis``; none for the paper's
        #: half-car), each basis function scaled to a peak of 1 m in ``w_v``
        self.transient: NDArray[Float]
        self.transient_force: NDArray[Float]
        self.transient, self.transient_force = (
            (np.zeros((0, n, 2)), np.zeros((0, n, 2))) if basis is None else basis(n, self.dt)
        )
        if self.transient.shape[0]:
            scale = np.abs(self.transient).max(axis=(1, 2))
            scale = np.where(scale > 0.0, scale, 1.0)[:, None, None]
            self.transient, self.transient_force = self.transient / scale, self.transient_force / scale
            # the free vibration's coefficients, from the approach road and the supports (where
            # the bridge is at rest), also remove it from the forces that load the bridge model
            coef = self._drift_coefficients(self.w_v)
            if coef is not None:
                free = np.tensordot(coef[3:], self.transient_force, axes=1)
                self.tyre_force = self.tyre_force - free
                self.contact_force = self.contact_force + free
        self._w_v_corrected: NDArray[Float] | None = None
        self._comparison: tuple[NDArray[np.intp], NDArray[np.intp], NDArray[Float]] | None = None

    def motion(self, acceleration: NDArray[Float]) -> WheelMotion:
        """Steps 1-3 (the options' low-pass, then :meth:`VehicleModel.wheel_motion` from this
        inversion's initial state) for accelerations at this record's samples, (..., n, 2)
        [m/s²]: leading axes are other records at the same positions (the bootstrap's noise draws).
        Inside :func:`~.shared_steps.shared_steps` the motion of an array is computed once (it
        does not depend on the positions)."""
        opts = self.options

        def compute() -> tuple[NDArray[Float], WheelMotion]:
            return acceleration, self.unshared_motion(acceleration)

        # the same array (kept alive with its value, so its id is not another's) and vehicle
        key = ("motion", id(acceleration), self.vehicle, self.dt, self.initial_state.tobytes())
        return shared((*key, opts.lowpass, opts.gravity), compute)[1]

    def unshared_motion(self, acceleration: NDArray[Float]) -> WheelMotion:
        """:meth:`motion`, computed every time (for arrays used once: the bootstrap's draws)."""
        opts = self.options
        acc = acceleration
        if opts.lowpass > 0.0:
            acc = lowpass_filter(acc, self.record.sampling_rate, opts.lowpass, axis=-2)
        return self.vehicle.wheel_motion(acc, self.dt, self.initial_state, opts.gravity)

    def _check_coverage(self) -> None:
        veh, span = self.vehicle, self.span
        xf = self.record.position
        settle = veh.settling_time * self.record.speed
        if not settles(veh, self.record):
            raise DataError(
                f"the record must start at least {settle:.4g} m before the bridge (10 time constants "
                f"C/K of the suspension at {self.record.speed:.4g} m/s) so the wheel-displacement ODE "
                f"settles; it starts at {xf[0]:.4g} m, the entrance at 0 (keep more road before the "
                "bridge: pre_roll, record_approach)"
            )
        if xf[-1] - veh.wheelbase < span:
            raise DataError(
                f"the record ends before the rear axle leaves the bridge (rear axle at "
                f"{xf[-1] - veh.wheelbase:.3g} m, span {span:g} m): incomplete crossing"
            )

    @property
    def w_v_corrected(self) -> NDArray[Float]:
        """``w_v`` with the linear correction of ``w_v,2`` (paper 4.6.3), (n, 2) [m]."""
        if self._w_v_corrected is None:
            self._w_v_corrected = self.linear_correction(self.w_v)
        return self._w_v_corrected

    def linear_correction(self, w_v: NDArray[Float]) -> NDArray[Float]:
        """Correct ``w_v,2`` so that both wheels agree at the entrance and exit supports (where
        the bridge displacement is zero): paper 4.6.3, generalised to a varying speed and to a
        vehicle whose free vibration does not settle within the record.

        A wrong initial state of the body integration adds to each wheel's ``w_v`` a drift
        affine in time, so the two wheels' difference at road position ``x`` is off by
        ``A + B t_1(x) + C t_2(x)`` (``t_i(x)``: when wheel ``i`` is at ``x``). At constant speed
        this is affine in ``x``, fixed by the two supports: the paper's linear correction
        ``w_v,2 += Δ0 + (ΔL − Δ0) x_2 / L``. When the speed varies (the wheels' time lag changes
        over the bridge by more than 1e-6 of itself), the two supports fix ``A + B t_1 + C t_2``
        up to one parameter, which the approach road before the bridge fixes by least squares
        (there the two wheels' difference is zero too).

        A vehicle model with a :attr:`transient` (the free vibration of a body driven through
        its suspension by measured axle motion, :meth:`HalfCarAxles.transient_basis`) adds
        ``Σ_k a_k h_k,i(t)`` to wheel ``i``, with coefficients ``a_k`` common to both wheels
        (one body): they are fitted with ``A, B, C`` on the approach road and the supports, and
        removed from both wheels. Without approach road (fewer than 16 samples) only the
        paper's correction is made.

        ``w_v`` is (..., n, 2) [m]: leading axes are records at the same positions.
        """
        xf, xr = self.x[:, 0], self.x[:, 1]
        out = w_v.copy()
        c = self._drift_coefficients(w_v)
        if c is None:
            span = self.span
            ends = np.array([0.0, span])
            delta = _interp(ends, xf, w_v[..., 0]) - _interp(ends, xr, w_v[..., 1])  # (..., 2)
            d0, d1 = delta[..., :1], delta[..., 1:]
            out[..., 1] += d0 + (d1 - d0) * xr / span
            return out
        t = self.record.elapsed
        c = c[..., None, :]
        # added to the rear wheel's samples: its own time, and when the front wheel was there
        out[..., 1] += c[..., 0] + c[..., 1] * self._front_time_at_rear() + c[..., 2] * t
        for k in range(self.transient.shape[0]):
            out -= c[..., 3 + k, None] * self.transient[k]
        return out

    def _drift_coefficients(self, w_v: NDArray[Float]) -> NDArray[Float] | None:
        """``(A, B, C, a_1 … a_k)`` (..., 3 + k) of :meth:`linear_correction` fitted on the approach
        road subject to the supports, or None for the paper's correction (steady speed and no
        transient, or fewer than 16 approach samples)."""
        system = self._drift_system()
        if system is None:
            return None
        approach, front_ends, rear_ends, rear_app, g, kkt = system
        front, rear = w_v[..., 0], w_v[..., 1]
        delta = front_ends(front) - rear_ends(rear)  # (..., 2)
        # constrained least squares: min |d_app − G c|² subject to H c = (Δ0, ΔL)
        d_app = front[..., approach] - rear_app(rear)
        m = g.shape[1]
        rhs = np.concatenate([2.0 * d_app @ g, delta], axis=-1)  # (..., m + 2)
        sol = np.linalg.lstsq(kkt, rhs.reshape(-1, m + 2).T, rcond=None)[0][:m]  # (m, records)
        return np.asarray(sol.T.reshape(*rhs.shape[:-1], m), dtype=Float)

    def _front_time_at_rear(self) -> NDArray[Float]:
        """When the front wheel was where the rear wheel is at each sample, (n,) [s after the
        record's first sample]; computed once (read-only)."""
        if self._rear_time is None:
            self._rear_time = np.interp(self.x[:, 1], self.x[:, 0], self.record.elapsed)
            self._rear_time.flags.writeable = False
        return self._rear_time

    def _drift_system(self) -> _DriftSystem | None:
        """What :meth:`_drift_coefficients` needs of the positions alone, computed once (the
        positions and the transient do not change; the position search and the bootstrap ask
        for it once per shifted record): the approach samples, the interpolations at the supports
        and at the approach samples with their brackets found, ``G`` and the KKT matrix. None for
        the paper's correction."""
        if self._drift is not None:
            return self._drift or None
        self._drift = ()
        if not self.uses_approach:
            return None
        approach = self._approach_samples()
        if approach.size < 16:
            return None
        xf, xr = self.x[:, 0], self.x[:, 1]
        ends = np.array([0.0, self.span])
        t = self.record.elapsed  # from the record's start: the columns 1, t, t_rear well scaled
        t1_ends, t2_ends = self._support_times()
        x_app = xf[approach]
        front_ends, rear_ends, rear_app = _Interp(ends, xf), _Interp(ends, xr), _Interp(x_app, xr)
        hs = self.transient
        g_cols = [np.ones(x_app.size), t[approach], np.interp(x_app, xr, t)]
        g_cols += [hk[approach, 0] - rear_app(hk[:, 1]) for hk in hs]
        h_cols = [np.ones(2), t1_ends, t2_ends]
        h_cols += [front_ends(hk[:, 0]) - rear_ends(hk[:, 1]) for hk in hs]
        g = np.stack(g_cols, axis=1)
        hm = np.stack(h_cols, axis=1)
        kkt = np.block([[2.0 * g.T @ g, hm.T], [hm, np.zeros((2, 2))]])
        self._drift = (approach, front_ends, rear_ends, rear_app, g, kkt)
        return self._drift

    @property
    def uses_approach(self) -> bool:
        """True when :meth:`linear_correction` fits on the approach road: a varying speed, or a
        vehicle :attr:`transient` to remove."""
        return not self.steady or self.transient.shape[0] > 0

    def _support_times(self) -> tuple[NDArray[Float], NDArray[Float]]:
        """When the front and the rear wheel are at the entrance and the exit support, (2,) each
        [s after the record's first sample]."""
        xf, xr = self.x[:, 0], self.x[:, 1]
        t = self.record.elapsed
        ends = np.array([0.0, self.span])
        return np.interp(ends, xf, t), np.interp(ends, xr, t)

    @property
    def steady(self) -> bool:
        """True when the wheels' time lag is the same at both supports (to 1e-6 of itself): the
        speed is constant over the bridge for the linear correction, which then needs no approach
        (computed once: the positions do not change)."""
        if self._steady is None:
            t1_ends, t2_ends = self._support_times()
            lag = t2_ends - t1_ends
            self._steady = bool(abs(lag[1] - lag[0]) <= 1e-6 * lag[0])
        return self._steady

    def _approach_samples(self) -> NDArray[np.intp]:
        """Front samples before the bridge whose position the rear wheel also covers, after the
        wheel-displacement ODE has settled (the vehicle's ``settling_time`` from the start)."""
        xf, xr = self.x[:, 0], self.x[:, 1]
        settled = self.record.elapsed >= self.vehicle.settling_time
        first = xr[np.argmax(settled)]
        return np.flatnonzero((xf >= first) & (xf <= 0.0))

    def comparison(self) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[Float]]:
        """Front samples on the bridge and, for each, the rear samples bracketing that position.

        Returns ``(front_idx, rear_idx, weight)``: the rear value at the front sample's position is
        ``(1 − weight) v[rear_idx] + weight v[rear_idx + 1]``. Computed once (read-only arrays).
        """
        if self._comparison is None:
            xf, xr = self.x[:, 0], self.x[:, 1]
            front = np.flatnonzero((xf >= 0.0) & (xf <= self.span))
            pos = xf[front]
            j = np.clip(np.searchsorted(xr, pos, side="right") - 1, 0, xr.size - 2)
            w = (pos - xr[j]) / (xr[j + 1] - xr[j])
            for a in (front, j, w):
                a.flags.writeable = False
            self._comparison = (front, j, w)
        return self._comparison

    def profile_difference(self, w_v: NDArray[Float]) -> NDArray[Float]:
        """``w_v,1 − w_v,2`` at the same road positions over the bridge (cubic in ``w_v,2``);
        ``w_v`` (..., n, 2) [m] → (..., n_front).

        The rear wheel's not-a-knot cubic spline is built on the samples around the bridge only
        (:data:`_SPLINE_PAD` more on each side): a cubic spline's dependence on a far sample
        decays as ``(2 − √3)^k`` over ``k`` knots (de Boor, *A Practical Guide to Splines*, 2001,
        ch. IV), ``10⁻²⁵`` here, so it equals the spline through every sample to rounding."""
        front, rear, _ = self.comparison()
        if front.size == 0:
            return np.asarray(w_v[..., front, 0], dtype=Float)
        lo = max(int(rear[0]) - _SPLINE_PAD, 0)
        hi = min(int(rear[-1]) + 2 + _SPLINE_PAD, self.x.shape[0])
        spline = scipy.interpolate.CubicSpline(self.x[lo:hi, 1], w_v[..., lo:hi, 1], axis=-1)
        return np.asarray(w_v[..., front, 0] - spline(self.x[front, 0]), dtype=Float)


#: Samples beyond the compared positions on which the rear wheel's spline is built.
_SPLINE_PAD = 48


def _interp(x: NDArray[Float], xp: NDArray[Float], fp: NDArray[Float]) -> NDArray[Float]:
    """``np.interp(x, xp, fp)`` for ``fp`` (..., n) along its last axis (``x`` within ``xp``)."""
    j = np.clip(np.searchsorted(xp, x, side="right") - 1, 0, xp.size - 2)
    slope = (fp[..., j + 1] - fp[..., j]) / (xp[j + 1] - xp[j])
    return np.asarray(slope * (x - xp[j]) + fp[..., j], dtype=Float)


class _Interp:
    """:func:`_interp` at fixed ``x`` in fixed ``xp``, the brackets found once (bit for bit the same
    values): ``_Interp(x, xp)(fp)``."""

    __slots__ = ("j", "offset", "step")

    def __init__(self, x: NDArray[Float], xp: NDArray[Float]) -> None:
        self.j = j = np.clip(np.searchsorted(xp, x, side="right") - 1, 0, xp.size - 2)
        self.step = xp[j + 1] - xp[j]
        self.offset = x - xp[j]

    def __call__(self, fp: NDArray[Float]) -> NDArray[Float]:
        j = self.j
        slope = (fp[..., j + 1] - fp[..., j]) / self.step
        return np.asarray(slope * self.offset + fp[..., j], dtype=Float)


#: :meth:`ProfileInversion._drift_system`: the approach samples, the interpolations at the
#: supports (front, rear wheel) and at the approach samples (rear wheel), ``G`` and the KKT matrix.
_DriftSystem = tuple[NDArray[np.intp], _Interp, _Interp, _Interp, NDArray[Float], NDArray[Float]]


def settles(vehicle: VehicleModel, record: AxleRecord) -> bool:
    """Whether ``vehicle``'s wheel-displacement ODE settles (10 time constants C/K of its
    suspension) before the front wheel enters, within ``record``: what steps 1-3 need."""
    return vehicle.settling_time * record.speed <= -float(record.position[0])

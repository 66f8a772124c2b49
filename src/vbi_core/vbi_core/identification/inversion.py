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
import scipy.interpolate
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from .._validate import finite_array, positive
from ..errors import DataError
from ..models.measurement import lowpass as lowpass_filter
from ..models.vehicle import HalfCar
from .options import ASSUMED_STATE, IdentificationOptions
from .record import AxleRecord

__all__ = ["ProfileInversion"]

Float = np.float64


class ProfileInversion:
    """Steps 1-3 for one record and vehicle model, and the comparison geometry of step 6.

    Parameters
    ----------
    record : AxleRecord
    vehicle : HalfCar
    span : float
        Bridge span [m].
    initial_state : array_like, shape (4,), optional
        ``(y_s, θ_s, ẏ_s, θ̇_s)`` at the first sample; default :data:`ASSUMED_STATE`.
    options : IdentificationOptions
    """

    def __init__(
        self,
        record: AxleRecord,
        vehicle: HalfCar,
        span: float,
        initial_state: ArrayLike | None = None,
        options: IdentificationOptions | None = None,
    ) -> None:
        self.options = opts = options or IdentificationOptions()
        self.record = record
        self.vehicle = vehicle
        self.span = positive("bridge span", span)
        state0 = finite_array(
            "initial_state", ASSUMED_STATE if initial_state is None else initial_state, ndim=1
        )
        if state0.shape != (4,):
            raise DataError(f"initial_state must be (y_s, θ_s, ẏ_s, θ̇_s), shape (4,) (got {state0.shape})")
        self.initial_state = state0
        fs = record.sampling_rate
        self.dt = 1.0 / fs
        x_front = record.position
        x_rear = x_front - vehicle.wheelbase
        self.x = np.stack([x_front, x_rear], axis=1)
        self._check_coverage()
        acc = record.acceleration
        if opts.lowpass > 0.0:
            acc = lowpass_filter(acc, fs, opts.lowpass)
        # step 1 (eq. 8): axle accelerations = T q̈
        t = vehicle.contact_matrix
        q_acc = np.linalg.solve(t, acc.T).T
        # step 2 (eqs. 1, 2, 5): T^T F = −M q̈,  R = P − F
        self.tyre_force = -np.linalg.solve(t.T, vehicle.mass_matrix @ q_acc.T).T
        self.contact_force = np.array(vehicle.static_axle_loads(opts.gravity)) - self.tyre_force
        # step 3: body motion, linear acceleration between samples
        dt = self.dt
        q_vel = state0[2:] + np.concatenate(
            [[np.zeros(2)], np.cumsum(0.5 * dt * (q_acc[1:] + q_acc[:-1]), axis=0)]
        )
        incr = dt * q_vel[:-1] + dt**2 / 6.0 * (q_acc[1:] + 2.0 * q_acc[:-1])
        q = state0[:2] + np.concatenate([[np.zeros(2)], np.cumsum(incr, axis=0)])
        self.body_state = np.hstack([q, q_vel])
        self.w_v = self._total_displacement(vehicle, q @ t.T, q_vel @ t.T)
        self._w_v_corrected: NDArray[Float] | None = None

    def _check_coverage(self) -> None:
        veh, span = self.vehicle, self.span
        xf = self.record.position
        settle = 10.0 * max(veh.c1 / veh.k1, veh.c2 / veh.k2) * self.record.speed
        if xf[0] > -settle:
            raise DataError(
                f"the record must start at least {settle:.3g} m before the bridge (10 time constants "
                f"C/K of the suspension at {self.record.speed:.3g} m/s) so the wheel-displacement ODE "
                f"settles; it starts at {xf[0]:.3g} m"
            )
        if xf[-1] - veh.wheelbase < span:
            raise DataError(
                f"the record ends before the rear axle leaves the bridge (rear axle at "
                f"{xf[-1] - veh.wheelbase:.3g} m, span {span:g} m): incomplete crossing"
            )

    def _total_displacement(
        self, vehicle: HalfCar, z: NDArray[Float], z_rate: NDArray[Float]
    ) -> NDArray[Float]:
        """Eq. (3) as ``C ẇ + K w = K z + C ż − F_t``, exact for inputs linear between samples."""
        dt = self.dt
        out = np.empty_like(z)
        for i, (k, c) in enumerate(((vehicle.k1, vehicle.c1), (vehicle.k2, vehicle.c2))):
            u = (k * z[:, i] + c * z_rate[:, i] - self.tyre_force[:, i]) / c
            a = k / c
            e = np.exp(-a * dt)
            i0 = (1.0 - e) / a
            i1 = (dt / a - (1.0 - e) / a**2) / dt
            w0 = z[0, i] - self.tyre_force[0, i] / k  # spring relation; the damper term decays
            # w[n+1] = e w[n] + (i0 − i1) u[n] + i1 u[n+1]
            out[0, i] = w0
            out[1:, i] = scipy.signal.lfilter(
                [i1, i0 - i1], [1.0, -e], u[1:], zi=[e * w0 + (i0 - i1) * u[0]]
            )[0]
        return out

    @property
    def w_v_corrected(self) -> NDArray[Float]:
        """``w_v`` with the linear correction of ``w_v,2`` (paper 4.6.3), (n, 2) [m]."""
        if self._w_v_corrected is None:
            self._w_v_corrected = self.linear_correction(self.w_v)
        return self._w_v_corrected

    def linear_correction(self, w_v: NDArray[Float]) -> NDArray[Float]:
        """Correct ``w_v,2`` by the linear function of position that makes both wheels agree at
        the entrance and exit supports (where the bridge displacement is zero)."""
        xf, xr = self.x[:, 0], self.x[:, 1]
        span = self.span
        d0 = np.interp(0.0, xf, w_v[:, 0]) - np.interp(0.0, xr, w_v[:, 1])
        d1 = np.interp(span, xf, w_v[:, 0]) - np.interp(span, xr, w_v[:, 1])
        out = w_v.copy()
        out[:, 1] += d0 + (d1 - d0) * xr / span
        return out

    def comparison(self) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[Float]]:
        """Front samples on the bridge and, for each, the rear samples bracketing that position.

        Returns ``(front_idx, rear_idx, weight)``: the rear value at the front sample's position is
        ``(1 − weight) v[rear_idx] + weight v[rear_idx + 1]``.
        """
        xf, xr = self.x[:, 0], self.x[:, 1]
        front = np.flatnonzero((xf >= 0.0) & (xf <= self.span))
        pos = xf[front]
        j = np.clip(np.searchsorted(xr, pos, side="right") - 1, 0, xr.size - 2)
        w = (pos - xr[j]) / (xr[j + 1] - xr[j])
        return front, j, w

    def profile_difference(self, w_v: NDArray[Float]) -> NDArray[Float]:
        """``w_v,1 − w_v,2`` at the same road positions over the bridge (cubic in ``w_v,2``)."""
        front, _, _ = self.comparison()
        spline = scipy.interpolate.CubicSpline(self.x[:, 1], w_v[:, 1])
        return w_v[front, 0] - spline(self.x[front, 0])

"""Bridge damping from the axle accelerations: the six steps of the paper (section 3).

1. Axle accelerations → body bounce and pitch accelerations (eq. 8 inverted).
2. Eqs. (1), (2) → dynamic tyre forces ``F_t,i``; eq. (5) → contact forces ``R_i = P_i − F_t,i``.
3. The body motion by integrating the accelerations (linear acceleration between samples, the
   Wilson/Newmark β = 1/6 rule), then eq. (3) as a first-order ODE for the total displacement
   under each wheel ``w_v,i``, solved exactly for inputs linear between samples (the paper uses
   Runge–Kutta); then the linear correction of ``w_v,2`` that makes the two wheels' totals agree
   over both supports (paper 4.6.3).
4. ``R_i`` applied as moving forces to the FE beam for every damping ratio of the grid (Wilson-θ,
   modal; the modes above ``n_modes`` by their static response) → ``w_b,i``.
5. ``r_est,i = w_v,i − w_b,i`` (eq. 9).
6. ``r_error = Σ (r_est,1 − r_est,2)²`` (eq. 10), both estimates **at the same road position**
   over the bridge; the estimate is the damping of least ``r_error``, refined by a bounded scalar
   minimisation between the neighbours of the grid minimum.

The identification uses only what the vehicle measures (:class:`AxleRecord`) and the models of
vehicle and bridge; nothing from the simulator's internal truth.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Literal

import numpy as np
import scipy.interpolate
import scipy.optimize
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from ._validate import finite_array, in_open_interval, non_negative, positive, positive_int
from .beam import Bridge, FEBeam
from .errors import ConfigError, DataError
from .measurement import lowpass as lowpass_filter
from .record import AxleRecord
from .vehicle import STANDARD_GRAVITY, HalfCar
from .wilson import WILSON_THETA, WilsonTheta

__all__ = [
    "ASSUMED_STATE",
    "PAPER_GRID",
    "CombinedEstimate",
    "DampingEstimate",
    "ErrorSurface",
    "IdentificationOptions",
    "ProfileEstimate",
    "ProfileInversion",
    "combine_estimates",
    "error_surface",
    "estimated_profiles",
    "identify_damping",
]

Float = np.float64
Status = Literal["ok", "low_confidence", "rejected"]

#: The paper's grid: 0.5 % to 6 % in steps of 0.1 % (56 values).
PAPER_GRID: tuple[float, ...] = tuple(np.round(np.arange(5, 61) * 1e-3, 6))
#: Assumed initial state of paper 4.6.3: bounce 2 mm, the rest zero (y_s, θ_s, ẏ_s, θ̇_s).
ASSUMED_STATE: tuple[float, float, float, float] = (2e-3, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class IdentificationOptions:
    """Options of :func:`identify_damping`.

    Parameters
    ----------
    grid : sequence of float
        Damping ratios tried [-], strictly increasing, each in (0, 1).
    refine : bool
        Refine the grid minimum by bounded scalar minimisation (to ``refine_tol``).
    refine_tol : float
        Absolute tolerance of the refined damping ratio [-] (1e-4 = 0.01 %).
    lowpass : float
        Zero-phase low-pass of the accelerations before step 1 [Hz]; 0 disables it.
    gravity : float
        ``g`` [m/s²] for the static axle loads.
    theta : float
        Wilson-θ of the beam model.
    n_modes : int
        Beam modes integrated dynamically; the higher ones enter by their static response
        (mode-acceleration method); 0 keeps every mode dynamic. The default 6 changed the
        refined estimate by at most 2.4e-6 (absolute) against all 40 modes dynamic, on noisy
        crossings of the three bridges at 10 and 30 m/s.
    min_depth : float
        Below this relative depth ``1 − min/max`` of the error curve the estimate is
        ``low_confidence``.
    """

    grid: tuple[float, ...] = PAPER_GRID
    refine: bool = True
    refine_tol: float = 1e-4
    lowpass: float = 0.0
    gravity: float = STANDARD_GRAVITY
    theta: float = WILSON_THETA
    n_modes: int = 6
    min_depth: float = 0.01

    def __post_init__(self) -> None:
        try:
            grid = tuple(float(g) for g in self.grid)
        except (TypeError, ValueError) as err:
            raise ConfigError(f"grid must be a sequence of numbers (got {self.grid!r})") from err
        if len(grid) < 3:
            raise ConfigError(f"grid needs at least 3 damping ratios (got {len(grid)})")
        for g in grid:
            in_open_interval("grid value", g, 0.0, 1.0)
        if np.any(np.diff(grid) <= 0):
            raise ConfigError("grid must be strictly increasing")
        object.__setattr__(self, "grid", grid)
        positive("refine_tol", self.refine_tol)
        non_negative("lowpass", self.lowpass)
        positive("gravity", self.gravity)
        positive_int("n_modes", self.n_modes, minimum=0, maximum=10000)
        in_open_interval("min_depth", self.min_depth, 0.0, 1.0)


@dataclass(frozen=True, eq=False)
class DampingEstimate:
    """Result of one crossing.

    Attributes
    ----------
    damping : float
        Grid estimate [-] (NaN when rejected).
    damping_refined : float
        Refined estimate [-] (equal to ``damping`` without refinement).
    grid, error : ndarray, shape (n_grid,)
        Damping ratios tried and ``r_error`` [m²] at each.
    depth : float
        ``1 − min(error)/max(error)``: 0 for a flat curve.
    sharpness : float
        Relative curvature at the minimum, ``ξ² r''/r`` [-] (NaN at the grid edge).
    dynamic_fraction : float
        RMS of the bridge's dynamic (non-static) displacement under the front wheel over its RMS
        total, at the estimate: how much the crossing excited the bridge.
    status : {"ok", "low_confidence", "rejected"}
    reason : str
        Why the status is not ``ok`` (empty when ok).
    speed : float
        Mean speed of the record [m/s].
    enter_time, exit_time : float
        Front axle entering and rear axle leaving the bridge [s].
    """

    damping: float
    damping_refined: float
    grid: NDArray[Float]
    error: NDArray[Float]
    depth: float
    sharpness: float
    dynamic_fraction: float
    status: Status
    reason: str
    speed: float
    enter_time: float
    exit_time: float

    def to_dict(self) -> dict[str, object]:
        """Plain-data form (JSON-ready)."""
        return {
            "damping": self.damping,
            "damping_refined": self.damping_refined,
            "grid": self.grid.tolist(),
            "error": self.error.tolist(),
            "depth": self.depth,
            "sharpness": self.sharpness,
            "dynamic_fraction": self.dynamic_fraction,
            "status": self.status,
            "reason": self.reason,
            "speed": self.speed,
            "enter_time": self.enter_time,
            "exit_time": self.exit_time,
        }


@dataclass(frozen=True, eq=False)
class ErrorSurface:
    """``r_error`` over (damping, stiffness factor) and its minimum.

    Attributes
    ----------
    kind : {"bridge", "suspension"}
        Which stiffness was scaled: the bridge's ``EJ`` or the front suspension ``K1``.
    damping_grid : (n_d,), stiffness_grid : (n_k,), error : (n_d, n_k)
    damping, stiffness_factor : float
        Location of the least error on the grid.
    """

    kind: Literal["bridge", "suspension"]
    damping_grid: NDArray[Float]
    stiffness_grid: NDArray[Float]
    error: NDArray[Float]
    damping: float
    stiffness_factor: float


@dataclass(frozen=True)
class CombinedEstimate:
    """Several crossings of one bridge combined (median of the accepted refined estimates).

    Attributes
    ----------
    damping : float
        Median [-] of the crossings with status ``ok`` (NaN when none).
    spread : float
        1.4826 × median absolute deviation [-] (a robust standard deviation).
    mean, std : float
        Mean and sample standard deviation of the accepted estimates [-].
    n_used, n_low_confidence, n_rejected : int
    """

    damping: float
    spread: float
    mean: float
    std: float
    n_used: int
    n_low_confidence: int
    n_rejected: int
    estimates: tuple[float, ...] = field(default=())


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


@lru_cache(maxsize=16)
def _fe_beam(bridge: Bridge) -> FEBeam:
    """FE model and modes of a bridge model, kept for the next crossing of the same bridge."""
    return FEBeam(bridge)


class _BridgeResponse:
    """Step 4 for one beam model: ``w_b,i`` under the measured forces for any damping ratio."""

    def __init__(self, inv: ProfileInversion, bridge: Bridge, options: IdentificationOptions) -> None:
        self.beam = beam = _fe_beam(bridge)
        self.inv = inv
        self.wilson = WilsonTheta(inv.dt, options.theta)
        # the beam is loaded from the first sample at which a wheel is on it; before, at rest
        on = (inv.x >= 0.0) & (inv.x <= bridge.span)
        self.start = max(int(np.flatnonzero(on.any(axis=1))[0]) - 1, 0)
        x = inv.x[self.start :]
        # mode-major layout (n_modes, n): contiguous rows for lfilter and the modal sums
        self.phi = [np.ascontiguousarray(beam.modal_interpolation(x[:, i])[0].T) for i in range(2)]
        forces = inv.contact_force[self.start :] * on[self.start :]
        self.modal_force = -(forces[:, 0] * self.phi[0] + forces[:, 1] * self.phi[1])
        n_all = beam.circular_frequencies.size
        self.n_dyn = nd = n_all if options.n_modes == 0 else min(options.n_modes, n_all)
        om = beam.circular_frequencies
        # higher modes: static response p_j / ω_j² (mode-acceleration method)
        q_static = self.modal_force[nd:] / om[nd:, None] ** 2
        self.w_static_high = np.stack([np.einsum("mn,mn->n", p[nd:], q_static) for p in self.phi], axis=1)
        self._phi_dyn = [np.ascontiguousarray(p[:nd]) for p in self.phi]
        self._unit_xi = beam.modal_damping_ratios / bridge.damping_ratio  # ξ_j = ξ · c_j (Rayleigh)

    def modal_histories(self, xis: NDArray[Float]) -> NDArray[Float]:
        """Displacements of the dynamic modes for each damping ratio, (len(xis), n_dyn, n)."""
        nd = self.n_dyn
        om = np.tile(self.beam.circular_frequencies[:nd], xis.size)
        num, den = self.wilson.sdof_filters(om, np.outer(xis, self._unit_xi[:nd]).ravel())
        q = np.empty((xis.size, nd, self.modal_force.shape[1]))
        for g in range(xis.size):
            for j in range(nd):
                k = g * nd + j
                q[g, j] = scipy.signal.lfilter(num[k, 0], den[k], self.modal_force[j])
        return q

    def displacement(self, xi: float) -> NDArray[Float]:
        """``w_b,i`` (n, 2) [m] for damping ratio ``xi``."""
        q = self.modal_histories(np.array([xi]))[0]
        out = np.zeros((self.inv.x.shape[0], 2))
        out[self.start :] = self.w_static_high
        for i, p in enumerate(self._phi_dyn):
            out[self.start :, i] += np.einsum("mn,mn->n", p, q)
        return out

    def static_displacement(self) -> NDArray[Float]:
        """Quasi-static ``w_b,i`` (every mode by ``p_j / ω_j²``), (n, 2) [m]."""
        om = self.beam.circular_frequencies
        q = self.modal_force / om[:, None] ** 2
        out = np.zeros((self.inv.x.shape[0], 2))
        out[self.start :] = np.stack([np.einsum("mn,mn->n", p, q) for p in self.phi], axis=1)
        return out


class _Objective:
    """Step 5-6: ``r_error`` of a damping ratio for one inversion and beam model."""

    def __init__(self, inv: ProfileInversion, response: _BridgeResponse) -> None:
        self.inv = inv
        self.response = response
        self.front, self.rear, self.weight = inv.comparison()
        self.dv = inv.profile_difference(inv.w_v_corrected)
        # the bridge term at the compared positions is Σ_m (A_m q_m[f] − B_m q_m[r] − C_m q_m[r+1])
        r0 = response.start
        f_idx, r_idx = self.front - r0, self.rear - r0
        w = self.weight
        p1, p2 = response._phi_dyn
        self._a = p1[:, f_idx]
        self._b = (1.0 - w) * p2[:, r_idx]
        self._c = w * p2[:, r_idx + 1]
        sh = response.w_static_high
        self._static = sh[f_idx, 0] - ((1.0 - w) * sh[r_idx, 1] + w * sh[r_idx + 1, 1])
        # consecutive samples (constant speed) are gathered as slices, without copies
        self._f = _as_slice(f_idx)
        self._r = _as_slice(r_idx)
        self._r1 = _as_slice(r_idx + 1)

    def with_profile(self, w_v_corrected: NDArray[Float]) -> _Objective:
        """The same objective for another estimate of ``w_v`` (the suspension search)."""
        other = object.__new__(_Objective)
        other.__dict__.update(self.__dict__)
        other.dv = self.inv.profile_difference(w_v_corrected)
        return other

    def __call__(self, xi: float) -> float:
        return float(self.errors(np.array([xi]))[0])

    def errors(self, xis: NDArray[Float], *, chunk: int = 8) -> NDArray[Float]:
        """``r_error`` for each damping ratio of ``xis`` (evaluated in chunks)."""
        out = np.empty(xis.size)
        for s0 in range(0, xis.size, chunk):
            q = self.response.modal_histories(xis[s0 : s0 + chunk])
            bridge = (
                np.einsum("mf,gmf->gf", self._a, q[:, :, self._f])
                - np.einsum("mf,gmf->gf", self._b, q[:, :, self._r])
                - np.einsum("mf,gmf->gf", self._c, q[:, :, self._r1])
                + self._static
            )
            d = self.dv - bridge
            out[s0 : s0 + chunk] = np.einsum("gf,gf->g", d, d)
        return out

    def error_of(self, w_b: NDArray[Float]) -> float:
        wb2 = (1.0 - self.weight) * w_b[self.rear, 1] + self.weight * w_b[self.rear + 1, 1]
        d = self.dv - (w_b[self.front, 0] - wb2)
        return float(d @ d)


def _as_slice(idx: NDArray[np.intp]) -> slice | NDArray[np.intp]:
    if idx.size > 1 and np.all(np.diff(idx) == 1):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


def identify_damping(
    record: AxleRecord,
    vehicle: HalfCar,
    bridge: Bridge,
    *,
    initial_state: ArrayLike | None = None,
    options: IdentificationOptions | None = None,
) -> DampingEstimate:
    """Identify the bridge damping ratio from one crossing (paper section 3).

    Parameters
    ----------
    record : AxleRecord
        Axle accelerations and front-axle position, from before the front axle enters (at least
        10 suspension time constants) until the rear axle has left the bridge.
    vehicle : HalfCar
        The vehicle model (assumed known, paper 2.1).
    bridge : Bridge
        The bridge model (span, E, J, μ, stiffness factor, mesh); its damping ratio is ignored.
    initial_state : array_like, shape (4,), optional
        Known ``(y_s, θ_s, ẏ_s, θ̇_s)`` at the first sample; default: assumed as in paper 4.6.3
        (:data:`ASSUMED_STATE`), which the linear correction makes immaterial.
    options : IdentificationOptions, optional

    Returns
    -------
    DampingEstimate

    Raises
    ------
    DataError
        The record does not cover the crossing, or holds NaN/inf, or its shapes disagree.
    """
    opts = options or IdentificationOptions()
    inv = ProfileInversion(record, vehicle, bridge.span, initial_state, opts)
    response = _BridgeResponse(inv, bridge, opts)
    objective = _Objective(inv, response)
    return _estimate(objective, inv, opts)


def _estimate(objective: _Objective, inv: ProfileInversion, opts: IdentificationOptions) -> DampingEstimate:
    grid = np.array(opts.grid)
    err = objective.errors(grid)
    k = int(np.argmin(err))
    xi_grid = float(grid[k])
    at_edge = k in (0, grid.size - 1)
    xi_ref = xi_grid
    if opts.refine and not at_edge:
        res = scipy.optimize.minimize_scalar(
            objective,
            bounds=(float(grid[k - 1]), float(grid[k + 1])),
            method="bounded",
            options={"xatol": opts.refine_tol},
        )
        if res.fun <= err[k]:
            xi_ref = float(res.x)
    depth = float(1.0 - err.min() / err.max()) if err.max() > 0 else 0.0
    if at_edge:
        sharp = float("nan")
    else:
        h0, h1 = grid[k] - grid[k - 1], grid[k + 1] - grid[k]
        curv = 2.0 * (h0 * err[k + 1] - (h0 + h1) * err[k] + h1 * err[k - 1]) / (h0 * h1 * (h0 + h1))
        sharp = float(xi_grid**2 * curv / err[k]) if err[k] > 0 else float("inf")
    w_b = objective.response.displacement(xi_ref)
    w_s = objective.response.static_displacement()
    front = objective.front
    rms_tot = float(np.sqrt(np.mean(w_b[front, 0] ** 2)))
    dyn = float(np.sqrt(np.mean((w_b[front, 0] - w_s[front, 0]) ** 2)) / rms_tot) if rms_tot > 0 else 0.0
    status: Status = "ok"
    reasons = []
    if at_edge:
        reasons.append(f"minimum at the grid edge ({100 * xi_grid:.2f} %)")
    if depth < opts.min_depth:
        reasons.append(f"flat error curve (depth {depth:.3g} < {opts.min_depth:g})")
    if reasons:
        status = "low_confidence"
    xf = inv.x[:, 0]
    t = inv.record.time
    return DampingEstimate(
        damping=xi_grid,
        damping_refined=xi_ref,
        grid=grid,
        error=err,
        depth=depth,
        sharpness=sharp,
        dynamic_fraction=dyn,
        status=status,
        reason="; ".join(reasons),
        speed=inv.record.speed,
        enter_time=float(np.interp(0.0, xf, t)),
        exit_time=float(np.interp(inv.span + inv.vehicle.wheelbase, xf, t)),
    )


def error_surface(
    record: AxleRecord,
    vehicle: HalfCar,
    bridge: Bridge,
    *,
    kind: Literal["bridge", "suspension"],
    stiffness_grid: ArrayLike,
    damping_grid: ArrayLike = PAPER_GRID,
    initial_state: ArrayLike | None = None,
    options: IdentificationOptions | None = None,
) -> ErrorSurface:
    """``r_error`` over (damping, stiffness factor): paper 4.7.1 (bridge EJ) and 4.7.2 (K1).

    ``kind="bridge"`` multiplies the bridge model's ``EJ`` by each factor; ``kind="suspension"``
    multiplies the front suspension stiffness ``K1`` of the vehicle model (only step 3 changes).
    """
    if kind not in ("bridge", "suspension"):
        raise ConfigError(f"kind must be 'bridge' or 'suspension' (got {kind!r})")
    ks = finite_array("stiffness_grid", stiffness_grid, ndim=1)
    if ks.size < 1 or np.any(ks <= 0):
        raise ConfigError("stiffness_grid must hold positive factors")
    opts = options or IdentificationOptions()
    opts = dataclasses.replace(opts, grid=tuple(np.asarray(damping_grid, dtype=float).tolist()))
    grid = np.array(opts.grid)
    err = np.empty((grid.size, ks.size))
    if kind == "bridge":
        inv = ProfileInversion(record, vehicle, bridge.span, initial_state, opts)
        for j, f in enumerate(ks):
            scaled = dataclasses.replace(bridge, stiffness_factor=bridge.stiffness_factor * f)
            resp = _BridgeResponse(inv, scaled, opts)
            err[:, j] = _Objective(inv, resp).errors(grid)
    else:
        base = ProfileInversion(record, vehicle, bridge.span, initial_state, opts)
        resp = _BridgeResponse(base, bridge, opts)
        w_b = [resp.displacement(float(g)) for g in grid]
        obj0 = _Objective(base, resp)
        for j, f in enumerate(ks):
            inv_k = ProfileInversion(
                record, vehicle.with_stiffness_factor(factor_k1=float(f)), bridge.span, initial_state, opts
            )
            obj = obj0.with_profile(inv_k.w_v_corrected)
            err[:, j] = [obj.error_of(w) for w in w_b]
    i_min, j_min = np.unravel_index(int(np.argmin(err)), err.shape)
    return ErrorSurface(kind, grid, ks, err, float(grid[i_min]), float(ks[j_min]))


@dataclass(frozen=True, eq=False)
class ProfileEstimate:
    """The road profiles estimated under both wheels for one damping ratio (paper eq. 9, Fig. 8).

    Attributes
    ----------
    damping : float
        Damping ratio the bridge response was computed with [-].
    position : ndarray, shape (n, 2)
        Road position of the front and rear wheel [m] (0 = bridge entrance).
    wheel_displacement : ndarray, shape (n, 2)
        ``w_v`` after the linear correction of the rear wheel (paper 4.6.3) [m], up positive.
    bridge_displacement : ndarray, shape (n, 2)
        ``w_b`` under each wheel (step 4) [m].
    profile : ndarray, shape (n, 2)
        ``r = w_v − w_b`` [m]: the road under each wheel.
    """

    damping: float
    position: NDArray[Float]
    wheel_displacement: NDArray[Float]
    bridge_displacement: NDArray[Float]
    profile: NDArray[Float]


def estimated_profiles(
    record: AxleRecord,
    vehicle: HalfCar,
    bridge: Bridge,
    damping: float,
    *,
    initial_state: ArrayLike | None = None,
    options: IdentificationOptions | None = None,
) -> ProfileEstimate:
    """Steps 1-5 at one damping ratio: the two wheels' road profile estimates (paper eq. 9).

    At the bridge's true damping the two curves coincide over the bridge; the identification
    (:func:`identify_damping`) minimises their squared difference.
    """
    opts = options or IdentificationOptions()
    xi = in_open_interval("damping", damping, 0.0, 1.0)
    inv = ProfileInversion(record, vehicle, bridge.span, initial_state, opts)
    w_b = _BridgeResponse(inv, bridge, opts).displacement(xi)
    w_v = inv.w_v_corrected
    return ProfileEstimate(xi, inv.x, w_v, w_b, w_v - w_b)


def combine_estimates(estimates: Sequence[DampingEstimate]) -> CombinedEstimate:
    """Median and robust spread of several crossings' refined estimates (status ``ok`` only)."""
    ok = np.array([e.damping_refined for e in estimates if e.status == "ok"])
    n_low = sum(e.status == "low_confidence" for e in estimates)
    n_rej = sum(e.status == "rejected" for e in estimates)
    if ok.size == 0:
        nan = float("nan")
        return CombinedEstimate(nan, nan, nan, nan, 0, n_low, n_rej)
    med = float(np.median(ok))
    return CombinedEstimate(
        damping=med,
        spread=float(1.4826 * np.median(np.abs(ok - med))),
        mean=float(ok.mean()),
        std=float(ok.std(ddof=1)) if ok.size > 1 else 0.0,
        n_used=int(ok.size),
        n_low_confidence=n_low,
        n_rejected=n_rej,
        estimates=tuple(float(v) for v in ok),
    )

"""Vehicle-bridge interaction by the iterative procedure of Cantero et al. (paper section 2.3).

1. The half-car drives over the road profile plus the current bridge displacement under each
   wheel, ``w_v,i = r_i + w_b,i`` (eq. 4); Wilson-θ gives its motion and the contact forces
   ``R_i = P_i − F_t,i`` (eqs. 3, 5).
2. ``R_i`` are applied as moving forces to the FE beam (eq. 6); Wilson-θ gives ``w_b,i``.
3. Repeat until the relative change of ``w_b,i`` between two iterations is ≤ ``tolerance``
   (0.01 % in the paper), measured as ``max_t |Δw_b,i| / max_t |w_b,i|`` for each wheel.

The velocity under a wheel is the derivative along its path,
``d/dt w_b(x_i(t), t) = ∂w_b/∂t + v ∂w_b/∂x`` (SPEC §1).

The beam is solved in its modal coordinates (all modes kept, so it is the same recurrence as
Wilson-θ on the full FE system, only decoupled) and only from the sample before the front axle
enters, as it is at rest until then; the vehicle before that sample is solved once.
"""

from __future__ import annotations

import dataclasses
from typing import Literal

import numpy as np
import scipy
from numpy.typing import NDArray

from ..config.scenario import Scenario
from ..dynamics.recurrence import LinearStepIntegrator, make_integrator
from ..dynamics.wilson import WilsonTheta
from ..errors import ConfigError, ConvergenceError
from ..models.fe_beam import FEBeam
from ..models.measurement import add_noise
from ..models.vehicle_model import VehicleModel
from .crossing import Crossing

__all__ = ["ModalBeamSolver", "VehicleSolver", "simulate_crossing"]

Float = np.float64
Method = Literal["fast", "loop"]


class VehicleSolver:
    """Vehicle response to prescribed motion under the wheels (any registered vehicle model).

    Parameters
    ----------
    vehicle : VehicleModel
    wilson : LinearStepIntegrator
        Wilson-θ, Newmark or another registered integrator.
    method : {"fast", "loop"}
        ``"fast"``: the integrator's recurrence (:meth:`LinearStepIntegrator.recurrence`);
        ``"loop"``: Wilson-θ step by step (the reference).

    A model that declares ``simulation_substeps(dt)`` (``HalfCarAxles``: its axle hop) is
    integrated with that many steps per sample, the contact motion between the samples by the
    cubic Hermite of ``(w, ẇ)``; the states returned are those at the samples. Others (the
    paper's half-car): one step per sample.
    """

    def __init__(
        self, vehicle: VehicleModel, wilson: LinearStepIntegrator, *, method: Method = "fast"
    ) -> None:
        self.vehicle = vehicle
        self.wilson = wilson
        self.method = method
        self._mck = (vehicle.mass_matrix, vehicle.damping_matrix, vehicle.stiffness_matrix)
        #: integrator steps per sample: the model's ``simulation_substeps(dt)`` (a vehicle with
        #: stiff modes its sensors read directly, e.g. axle hop), else 1
        substeps = getattr(vehicle, "simulation_substeps", None)
        self.substeps = 1 if substeps is None else int(substeps(wilson.dt))
        self._step = wilson
        if self.substeps > 1:
            if not dataclasses.is_dataclass(wilson):
                raise ConfigError(f"{type(wilson).__name__} cannot take sub-steps (not a dataclass with dt)")
            self._step = dataclasses.replace(wilson, dt=wilson.dt / self.substeps)
        self._rec = self._step.recurrence(*self._mck) if method == "fast" else None

    def solve(
        self, w: NDArray[Float], w_rate: NDArray[Float], x0: NDArray[Float] | None = None
    ) -> NDArray[Float]:
        """State ``(q, q̇, q̈)`` (n, 3 n_dof) for contact motion ``w``, ``ẇ`` (n, 2) from ``x0``.

        ``x0 = None`` starts at rest in static equilibrium on the initial contact displacement.
        """
        ks = self.substeps
        if ks > 1:  # the contact motion between samples: the cubic Hermite of (w, ẇ)
            w, w_rate = _hermite_substeps(w, w_rate, self.wilson.dt, ks)
        load = self.vehicle.road_load(w, w_rate)
        m, c, k = self._mck
        if x0 is None:
            # at rest on the initial road height: K q = load (with ẇ = 0), zero velocity
            q0 = np.linalg.solve(k, self.vehicle.road_load(w[:1], np.zeros((1, 2)))[0])
            acc0 = np.linalg.solve(m, load[0] - k @ q0)
            x0 = np.concatenate([q0, np.zeros(q0.size), acc0])
        if self._rec is not None:
            return self._rec.run(load, x0)[::ks]
        nd = self.vehicle.n_dof
        res = _loop_reference(self._step).integrate(
            m, c, k, load, x0[:nd], x0[nd : 2 * nd], a0=x0[2 * nd :], method="loop"
        )
        return np.hstack([res.u, res.v, res.a])[::ks]


class ModalBeamSolver:
    """FE beam response to forces moving with the wheels, from rest (Wilson-θ).

    ``method="fast"``: every mode's Wilson-θ recurrence, from rest, is a 3rd-order IIR filter
    (:meth:`WilsonTheta.sdof_filters`) applied by :func:`scipy.signal.lfilter`.
    ``method="loop"``: the full FE system is integrated step by step with nodal loads (the
    reference). All modes are kept, so both are the same Wilson-θ solution.

    Parameters
    ----------
    beam : FEBeam
    wilson : LinearStepIntegrator
    positions : ndarray, shape (n, n_wheels)
        Road distance of each wheel at every sample [m]; at sample 0 no wheel may be on the beam.
    speed : float or ndarray, shape (n,)
        Wheel speed [m/s], constant or at every sample (for the convective term ``v ∂w/∂x``).
    method : {"fast", "loop"}
    """

    def __init__(
        self,
        beam: FEBeam,
        wilson: LinearStepIntegrator,
        positions: NDArray[Float],
        speed: float | NDArray[Float],
        *,
        method: Method = "fast",
    ) -> None:
        self.beam = beam
        self.wilson = wilson
        self.speed = speed
        self.method = method
        n_w = positions.shape[1]
        interp = [beam.modal_interpolation(positions[:, i]) for i in range(n_w)]
        # mode-major layout (n_modes, n): each mode's history is contiguous for lfilter
        self.phi = [np.ascontiguousarray(p.T) for p, _ in interp]
        self.dphi = [np.ascontiguousarray(d.T) for _, d in interp]
        if any(np.any(p[:, 0] != 0.0) for p in self.phi):
            raise ValueError("ModalBeamSolver: no wheel may be on the beam at the first sample")
        self.phi_mid = beam.modal_interpolation([beam.bridge.span / 2.0])[0][0]
        self._num, self._den = wilson.sdof_filters(beam.circular_frequencies, beam.modal_damping_ratios)

    def _filter(self, modal_force: NDArray[Float]) -> tuple[NDArray[Float], NDArray[Float]]:
        q = np.empty_like(modal_force)
        qd = np.empty_like(modal_force)
        for j in range(modal_force.shape[0]):
            q[j] = scipy.signal.lfilter(self._num[j, 0], self._den[j], modal_force[j])
            qd[j] = scipy.signal.lfilter(self._num[j, 1], self._den[j], modal_force[j])
        return q, qd

    def solve(self, forces: NDArray[Float]) -> tuple[NDArray[Float], NDArray[Float], NDArray[Float]]:
        """Response to downward wheel forces ``R`` (n, n_wheels) [N], from rest.

        Returns
        -------
        w : ndarray, shape (n, n_wheels)
            Bridge displacement under each wheel [m] (positive up).
        w_rate : ndarray, shape (n, n_wheels)
            Its derivative along the wheel path [m/s].
        w_mid : ndarray, shape (n,)
            Midspan displacement [m].
        """
        modal_force = -forces[:, 0] * self.phi[0]  # (n_modes, n)
        for i in range(1, len(self.phi)):
            modal_force -= forces[:, i] * self.phi[i]
        if self.method == "fast":
            q, qd = self._filter(modal_force)
        else:
            q, qd = self._solve_loop(modal_force)
        w = np.stack([np.einsum("mn,mn->n", p, q) for p in self.phi], axis=1)
        w_rate = np.stack(
            [
                np.einsum("mn,mn->n", p, qd) + self.speed * np.einsum("mn,mn->n", d, q)
                for p, d in zip(self.phi, self.dphi, strict=True)
            ],
            axis=1,
        )
        return w, w_rate, self.phi_mid @ q

    def _solve_loop(self, modal_force: NDArray[Float]) -> tuple[NDArray[Float], NDArray[Float]]:
        beam = self.beam
        phi = beam.mode_shapes
        m = beam.mass_matrix
        nodal = modal_force.T @ phi.T @ m  # nodal loads f = M Φ p, as Φ^T M Φ = I
        res = _loop_reference(self.wilson).integrate(
            m, beam.damping_matrix, beam.stiffness_matrix, nodal, method="loop"
        )
        return (res.u @ m @ phi).T, (res.v @ m @ phi).T  # Φ^{-1} = Φ^T M


def simulate_crossing(scenario: Scenario, *, method: Method = "fast") -> Crossing:
    """Simulate the drive of :class:`Scenario` and return the :class:`Crossing` with its truth.

    Parameters
    ----------
    scenario : Scenario
    method : {"fast", "loop"}
        ``"fast"`` (default) or ``"loop"`` (plain step-by-step Wilson-θ on the full FE
        system; same numbers, for verification).

    Raises
    ------
    ConvergenceError
        If the coupling has not converged within ``scenario.max_iterations``.
    ConfigError
        If the simulation would not fit in memory (:meth:`Scenario.check_simulation_size`).
    """
    sc = scenario
    sc.check_simulation_size()
    veh, bridge = sc.vehicle, sc.bridge
    dt = 1.0 / sc.sampling_rate
    wb, span, v = veh.wheelbase, bridge.span, sc.speed
    x_start = -sc.approach
    x_end = span + wb + sc.run_out
    if sc.acceleration == 0.0:
        n = int(np.ceil((x_end - x_start) / (v * dt) - 1e-9)) + 1
        t = np.arange(n, dtype=np.float64) * dt
        pos = x_start + v * t
        speed: float | NDArray[Float] = v
    else:  # constant acceleration a from v0 at x_start: x = x_start + v0 t + a t²/2
        acc_x = sc.acceleration
        v0 = sc.speed_at(x_start)
        n = int(np.ceil(sc.duration / dt - 1e-9)) + 1
        t = np.arange(n, dtype=np.float64) * dt
        pos = x_start + v0 * t + 0.5 * acc_x * t**2
        speed = (v0 + acc_x * t)[:, None]
    xw = np.stack([pos, pos - wb], axis=1)
    road = sc.road.build(x_start - wb - 1.0, x_end + 1.0)
    if sc.tyre_footprint > 0.0:  # the profile averaged over the contact patch (Simpson, 9 points)
        offsets = np.linspace(-0.5, 0.5, _FOOTPRINT_POINTS) * sc.tyre_footprint
        weights = _simpson_weights(_FOOTPRINT_POINTS)
        r = sum(wk * road(xw + o) for wk, o in zip(weights, offsets, strict=True))
        r_rate = speed * sum(wk * road.slope(xw + o) for wk, o in zip(weights, offsets, strict=True))
    else:
        r = road(xw)
        r_rate = speed * road.slope(xw)
    loads = np.array(veh.static_axle_loads(sc.gravity))
    wilson = make_integrator(sc.integrator, dt, theta=sc.theta)
    if method == "loop":
        _loop_reference(wilson)

    enter = int(np.searchsorted(pos, 0.0, side="left"))
    exit_ = min(int(np.searchsorted(pos - wb, span, side="right")), n - 1)
    i0 = max(enter - 1, 0)

    vsolver = VehicleSolver(veh, wilson, method=method)
    bsolver = ModalBeamSolver(
        FEBeam(bridge), wilson, xw[i0:], v if np.isscalar(speed) else np.ravel(speed)[i0:], method=method
    )
    state = vsolver.solve(r, r_rate)
    w_b = np.zeros((n, 2))
    w_rate = np.zeros((n, 2))
    mid = np.zeros(n)
    change = np.inf
    iterations = 0
    while True:
        forces = _contact_forces(veh, loads, state[i0:], r[i0:] + w_b[i0:], r_rate[i0:] + w_rate[i0:])
        w_new, wr_new, mid_new = bsolver.solve(forces)
        peak = np.maximum(np.abs(w_new).max(axis=0), np.finfo(float).tiny)
        change = float(np.max(np.abs(w_new - w_b[i0:]).max(axis=0) / peak))
        w_b[i0:], w_rate[i0:], mid[i0:] = w_new, wr_new, mid_new
        iterations += 1
        # vehicle on the updated profile (the sample i0 is unchanged: the beam is at rest there)
        state[i0:] = vsolver.solve(r[i0:] + w_b[i0:], r_rate[i0:] + w_rate[i0:], state[i0])
        if change <= sc.tolerance:
            break
        if iterations >= sc.max_iterations:
            raise ConvergenceError(
                f"vehicle-bridge coupling did not converge in {iterations} iterations "
                f"(last relative change of w_b {change:.3e} > tolerance {sc.tolerance:g}); "
                "raise max_iterations or check the scenario"
            )
    forces = _contact_forces(veh, loads, state, r + w_b, r_rate + w_rate)
    nd = veh.n_dof
    acc = veh.axle_accelerations(state[:, 2 * nd : 3 * nd])
    if sc.snr > 0.0:
        measured, sigma = add_noise(acc, sc.snr, seed=sc.noise_seed, reference=acc[enter : exit_ + 1])
    else:
        sigma = np.zeros(2)
        measured = acc.copy()
    return Crossing(
        scenario=sc,
        time=t,
        position=pos,
        acceleration=acc,
        measured_acceleration=measured,
        noise_sigma=sigma,
        contact_force=forces,
        bridge_displacement=w_b,
        midspan_displacement=mid,
        profile=r,
        body_state=state[:, : 2 * nd].copy(),
        enter_index=enter,
        exit_index=exit_,
        iterations=iterations,
        max_change=change,
    )


#: Points of the contact patch's average (composite Simpson rule).
_FOOTPRINT_POINTS = 9


def _simpson_weights(n: int) -> NDArray[Float]:
    """Composite Simpson weights of the mean over ``n`` (odd) equally spaced points."""
    w = np.ones(n)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return w / w.sum()


def _hermite_substeps(
    w: NDArray[Float], w_rate: NDArray[Float], dt: float, k: int
) -> tuple[NDArray[Float], NDArray[Float]]:
    """``w`` (n, m) [m] and ``ẇ`` [m/s] at ``k`` points per sample interval ``dt`` [s], ((n−1) k + 1, m):
    the cubic Hermite interpolant of the samples and its derivative (error ``O(Δt⁴)``, ``O(Δt³)``)."""
    s = (np.arange(k) / k)[None, :, None]  # (1, k, 1)
    w0, w1 = w[:-1, None], w[1:, None]
    d0, d1 = dt * w_rate[:-1, None], dt * w_rate[1:, None]
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    g00, g10, g01, g11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
    ws = (h00 * w0 + h10 * d0 + h01 * w1 + h11 * d1).reshape(-1, w.shape[1])
    wr = ((g00 * w0 + g10 * d0 + g01 * w1 + g11 * d1) / dt).reshape(-1, w.shape[1])
    return np.concatenate([ws, w[-1:]]), np.concatenate([wr, w_rate[-1:]])


def _loop_reference(integrator: LinearStepIntegrator) -> WilsonTheta:
    """The Wilson-θ integrator of ``method="loop"`` (the step-by-step reference)."""
    if not isinstance(integrator, WilsonTheta):
        raise ConfigError("method='loop' is the Wilson-θ reference; use integrator='wilson'")
    return integrator


def _contact_forces(
    veh: VehicleModel, loads: NDArray[Float], state: NDArray[Float], w: NDArray[Float], w_rate: NDArray[Float]
) -> NDArray[Float]:
    """``R_i = P_i − F_t,i`` (eqs. 3, 5) [N], (n, 2)."""
    nd = veh.n_dof
    return loads - veh.tyre_forces(state[:, :nd], state[:, nd : 2 * nd], w, w_rate)

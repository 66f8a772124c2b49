"""The approach-road mismatch of the calibration (:mod:`.fit`) and its Jacobian: the
half-car's with analytic sensitivities, any registered model's by forward differences."""

from __future__ import annotations

import numpy as np
import scipy
from numpy.typing import NDArray

from ...errors import DataError
from ...models.vehicle import STANDARD_GRAVITY, HalfCar
from ...models.vehicle_model import VehicleModel, with_factors
from ..record import AxleRecord
from .projection import cubic_at, drift_basis, first_order, integrate_body

__all__ = [
    "CALIBRATION_PARAMETERS",
    "DEFAULT_FIT",
    "FACTOR_BOUNDS",
    "ApproachProblem",
    "ModelApproachProblem",
]

Float = np.float64
#: Parameters the approach calibration can fit (log-factors on the configured vehicle), of any
#: registered model (each declares its own, ``calibration_fields``; ``kt1``, ``kt2``: the tyres of
#: ``half_car_axles``). ``"mass"`` is for identifiability studies only (the exact null direction
#: of the half-car, see the module doc).
CALIBRATION_PARAMETERS: tuple[str, ...] = (
    "k1", "k2", "c1", "c2", "inertia", "distance_factor", "mass", "kt1", "kt2",
)  # fmt: skip
#: What is fitted by default for the half-car: everything but the body mass (from the axle loads).
DEFAULT_FIT: tuple[str, ...] = ("k1", "k2", "c1", "c2", "inertia", "distance_factor")
#: Bounds of the fitted factors; a factor at its bound rejects the calibration (nominal fallback).
FACTOR_BOUNDS: dict[str, tuple[float, float]] = {
    "k1": (0.5, 2.0),
    "k2": (0.5, 2.0),
    "c1": (0.25, 4.0),
    "c2": (0.25, 4.0),
    "inertia": (0.5, 2.0),
    "mass": (0.5, 2.0),
    "distance_factor": (0.9, 1.1),
    "kt1": (0.5, 2.0),
    "kt2": (0.5, 2.0),
}


def _window_indices(
    x: NDArray[Float], window: tuple[float, float], wheelbase: float, settle: float, pad: int = 0
) -> tuple[int, int]:
    """The record's samples a problem integrates over: from ``settle`` [m] before the compared
    ``window`` to the rear wheel's last compared position at the smallest distance factor, with
    ``pad`` samples more on each side."""
    lo, hi = window
    f_min = FACTOR_BOUNDS["distance_factor"][0]
    i0 = max(int(np.searchsorted(x, lo - settle)) - 1 - pad, 0)
    i1 = min(int(np.searchsorted(x, hi + wheelbase / f_min)) + 8 + pad, x.size)
    return i0, i1


class _ApproachWindow:
    """What both approach problems share: the compared front samples of their positions ``x``
    and the drift basis, and the factors of log-factors."""

    fit: tuple[str, ...]
    x: NDArray[Float]

    def _compare(
        self, window: tuple[float, float], stride: int, dt: float, drift_cutoff: float, wheelbase: float
    ) -> tuple[NDArray[Float], NDArray[Float]]:
        """Set ``front`` (every ``stride``-th sample in ``window``), ``k_index`` and ``dxdk``;
        return the front samples' times [s] and the drift basis over them and the rear's."""
        lo, hi = window
        self.front = np.arange(int(np.searchsorted(self.x, lo)), int(np.searchsorted(self.x, hi)), stride)
        if self.front.size < 4 * (len(self.fit) + 8):
            raise DataError(f"too few approach samples ({self.front.size})")
        self.k_index = np.arange(self.x.size, dtype=float)
        self.dxdk = np.gradient(self.x)
        t_front = np.asarray(self.front * dt, dtype=Float)
        t_rear = np.interp(self.x[self.front] + wheelbase, self.x, self.k_index) * dt
        return t_front, drift_basis(t_front, drift_cutoff, [t_rear])

    def factors(self, p: NDArray[Float]) -> dict[str, float]:
        out = dict.fromkeys(CALIBRATION_PARAMETERS, 1.0)
        for n, v in zip(self.fit, p, strict=True):
            out[n] = float(np.exp(v))
        return out


class ApproachProblem(_ApproachWindow):
    """Residual and Jacobian of the approach mismatch for log-factors ``p``."""

    def __init__(
        self,
        record: AxleRecord,
        vehicle: HalfCar,
        fit: tuple[str, ...],
        window: tuple[float, float],
        *,
        stride: int,
        drift_cutoff: float,
        settle: float,
    ) -> None:
        self.vehicle = vehicle
        self.fit = fit
        self.dt = dt = 1.0 / record.sampling_rate
        x = record.position
        i0, i1 = _window_indices(x, window, vehicle.wheelbase, settle)
        acc = record.acceleration[i0:i1]
        self.x = x[i0:i1]
        t = vehicle.contact_matrix
        q_acc = np.asarray(np.linalg.solve(t, acc.T).T, dtype=np.float64)
        q, _ = integrate_body(q_acc, dt)
        self.z = q @ t.T
        self.f_mass = np.asarray(-np.linalg.solve(t.T, (q_acc * [vehicle.body_mass, 0.0]).T).T, dtype=Float)
        self.f_inertia = np.asarray(
            -np.linalg.solve(t.T, (q_acc * [0.0, vehicle.pitch_inertia]).T).T, dtype=Float
        )
        _, self.q_drift = self._compare(window, stride, dt, drift_cutoff, vehicle.wheelbase)
        self.n_drift = self.q_drift.shape[1]

    def _project(self, a: NDArray[Float]) -> NDArray[Float]:
        return a - self.q_drift @ (self.q_drift.T @ a)

    def evaluate(self, p: NDArray[Float], jacobian: bool = True) -> tuple[NDArray[Float], NDArray[Float]]:
        fac = self.factors(p)
        veh = self.vehicle
        kk = (veh.k1 * fac["k1"], veh.k2 * fac["k2"])
        cc = (veh.c1 * fac["c1"], veh.c2 * fac["c2"])
        mu, phi = fac["mass"], fac["inertia"]
        dt = self.dt
        w = np.empty_like(self.z)
        cols = {n: np.zeros_like(self.z) for n in self.fit}
        for i in range(2):
            force = mu * self.f_mass[:, i] + phi * self.f_inertia[:, i]
            e = first_order(kk[i], cc[i], force, dt)
            w[:, i] = self.z[:, i] - e
            if not jacobian:
                continue
            dk = kk[i] * first_order(kk[i], cc[i], e, dt, e0=e[0] / kk[i])
            kname, cname = (("k1", "c1"), ("k2", "c2"))[i]
            if kname in cols:
                cols[kname][:, i] = dk
            if cname in cols:
                cols[cname][:, i] = e - dk
            if "inertia" in cols:
                cols["inertia"][:, i] = -first_order(kk[i], cc[i], phi * self.f_inertia[:, i], dt)
            if "mass" in cols:
                cols["mass"][:, i] = -first_order(kk[i], cc[i], mu * self.f_mass[:, i], dt)
        lag = veh.wheelbase / fac["distance_factor"]
        s = np.interp(self.x[self.front] + lag, self.x, self.k_index)
        w2, dw2 = cubic_at(w[:, 1], s)
        r = self._project(w[self.front, 0] - w2)
        jac = np.empty((r.size, len(self.fit)))
        if not jacobian:
            return r, jac
        for j, n in enumerate(self.fit):
            if n == "distance_factor":
                jac[:, j] = dw2 * lag / np.interp(s, self.k_index, self.dxdk)
            else:
                jac[:, j] = cols[n][self.front, 0] - cubic_at(cols[n][:, 1], s)[0]
        return r, self._project(jac)


#: :meth:`ModelApproachProblem._projector`'s last bases, by (positions, model, factors): one
#: Jacobian's worth (a model per fitted factor and the optimum's) for each of a few fits.
_PROJECTORS: dict[tuple[object, ...], NDArray[Float]] = {}
_PROJECTORS_KEPT = 32


class ModelApproachProblem(_ApproachWindow):
    """The approach mismatch of any registered model (its ``wheel_motion`` from the assumed state,
    the drift and its ``transient_basis`` projected out), the Jacobian by forward differences in
    the log-factors. The half-car has the analytic :class:`ApproachProblem`.

    Records sampled faster than :data:`RATE` are decimated to it (zero-phase FIR anti-alias
    filter). Not slower: at 2048 Hz the fitted factors of noise-free honest data were off by up
    to 9e-4 (C2) instead of 1e-5, which moved ξ by 12 % (with axle sensors ξ is that sensitive to
    the suspension damping, ``docs/vehicle_axles.md``)."""

    #: Forward-difference step in the log-factors (relative 1e-6; w is linear in the data).
    _STEP = 1e-6
    #: Sampling rate of the fit [Hz] (records sampled slower are used as they are).
    RATE = 8192.0

    def __init__(
        self,
        record: AxleRecord,
        vehicle: VehicleModel,
        fit: tuple[str, ...],
        window: tuple[float, float],
        *,
        stride: int,
        drift_cutoff: float,
        settle: float,
    ) -> None:
        self.vehicle = vehicle
        self.fit = fit
        q = max(int(record.sampling_rate // self.RATE), 1)
        self.dt = dt = q / record.sampling_rate
        x = record.position
        i0, i1 = _window_indices(x, window, vehicle.wheelbase, settle, pad=64 * q)
        acc = record.acceleration[i0:i1]
        if q > 1:
            acc = scipy.signal.decimate(acc, q, ftype="fir", axis=0, zero_phase=True)
        self.acc = np.ascontiguousarray(acc)
        self.x = x[i0:i1:q]
        self.state0 = np.asarray(vehicle.assumed_state, dtype=Float)
        stride = max(stride // q, 1)
        self.t_front, self.drift = self._compare(window, stride, dt, drift_cutoff, vehicle.wheelbase)
        # what the projector depends on besides the model: the positions compared (the noise
        # draws of :func:`~.noise_bias.noise_bias` are problems at the same positions)
        self._geometry = (dt, self.x.tobytes(), self.front.tobytes(), self.drift.tobytes())
        self.n_drift = self._projector(vehicle, self.factors(np.zeros(len(fit)))).shape[1]

    def _difference(self, w: NDArray[Float], fac: dict[str, float]) -> NDArray[Float]:
        """``w_1(x_j) − w_2(x_j)`` at the front samples (..., n_front), ``w`` (..., n, 2)."""
        lag = self.vehicle.wheelbase / fac["distance_factor"]
        s = np.interp(self.x[self.front] + lag, self.x, self.k_index)
        w2, _ = cubic_at(np.moveaxis(w[..., 1], -1, 0), s)
        return np.asarray(w[..., self.front, 0] - np.moveaxis(w2, 0, -1), dtype=Float)

    def _projector(self, veh: VehicleModel, fac: dict[str, float]) -> NDArray[Float]:
        """Orthonormal basis of the nuisances for the model ``veh``: the drift and the model's
        transient (``transient_basis``, which depends on the fitted parameters: a variable
        projection, Golub and Pereyra 1973). The last few are kept (read-only), by model and
        positions: the noise draws evaluate the fit's optimum at the same ones."""
        key = (self._geometry, veh, tuple(sorted(fac.items())))
        kept = _PROJECTORS.get(key)
        if kept is None:
            if len(_PROJECTORS) >= _PROJECTORS_KEPT:
                _PROJECTORS.pop(next(iter(_PROJECTORS)))
            kept = self._nuisance_basis(veh, fac)
            if kept is self.drift:  # no transient: nothing computed
                return kept
            _PROJECTORS[key] = kept
            kept.flags.writeable = False
        return kept

    def _nuisance_basis(self, veh: VehicleModel, fac: dict[str, float]) -> NDArray[Float]:
        basis = getattr(veh, "transient_basis", None)
        cols = [self.drift]
        if basis is not None:
            h, _ = basis(self.x.size, self.dt)
            if h.shape[0]:
                cols.append(self._difference(h, fac).T)
        if len(cols) == 1:
            return self.drift
        q, r = np.linalg.qr(np.hstack(cols))
        d = np.abs(np.diag(r))
        return np.ascontiguousarray(q[:, d > 1e-10 * d.max()])

    def _residual(self, p: NDArray[Float]) -> NDArray[Float]:
        fac = self.factors(p)
        veh = with_factors(self.vehicle, fac)
        w = veh.wheel_motion(self.acc, self.dt, self.state0, STANDARD_GRAVITY).wheel_displacement
        r = self._difference(w, fac)
        q = self._projector(veh, fac)
        return r - q @ (q.T @ r)

    def evaluate(self, p: NDArray[Float], jacobian: bool = True) -> tuple[NDArray[Float], NDArray[Float]]:
        r = self._residual(p)
        jac = np.empty((r.size, len(self.fit)))
        if jacobian:
            for j in range(len(self.fit)):
                q = p.copy()
                q[j] += self._STEP
                jac[:, j] = (self._residual(q) - r) / self._STEP
        return r, jac

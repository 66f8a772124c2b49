"""Vehicle self-calibration on the approach road (issue 11), from the crossing's own record.

On the road before the bridge both wheels run over the same profile, so the total displacements
under the wheels (steps 1-3 of the paper) agree at every road position: ``w_v,1(x) = w_v,2(x)``.
With ``w_v,i = z_i − e_i`` (``z = T q`` the integrated body motion above axle ``i``, ``e_i`` the
tyre deflection of eq. 3, ``C_i ė_i + K_i e_i = F_t,i``, ``F_t = −T^{-T} diag(m_s, I_s) q̈`` from
eqs. 1, 2, 8) the mismatch

``d_j(p) = w_v,1(t_j) − w_v,2(t_j + lag_j)``,  ``lag_j``: when the rear axle reaches ``x_j``,

over the front samples ``x_j`` in ``[−margin − L_a, −margin]`` is minimised over
``p = ln(K1, K2, C1, C2, I_s, f_x)`` (``f_x``: true distance over odometry distance) by
``scipy.optimize.least_squares`` with the analytic Jacobian of the sensitivity equations
(``∂w/∂lnK = K G[e]``, ``∂w/∂lnC = e − K G[e]``, ``∂w/∂lnI = −G[F_I]``, ``G = 1/(K + C s)``).

Nuisances, projected out (variable projection, ``r = (I − Q Qᵀ) d``): the unknown initial body
state adds an affine function of each wheel's time (``1, t_1, t_2``), doubly integrated sensor
noise a random walk; ``Q`` spans ``1, t_1, t_2`` and ``cos(π k τ)`` below ``drift_cutoff`` (2 Hz).

Identifiability (``docs/calibration.md``): scaling ``m_s, I_s, K_i, C_i`` together leaves ``w_v``
unchanged, so ``m_s`` and the CG come from the weighed axle loads; the six others are determined
(condition ~100; weakest: the common damping level; covariance: :mod:`.uncertainty`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from ...errors import ConfigError
from ...models.measurement import lowpass as lowpass_filter
from ...models.vehicle import HalfCar
from ...models.vehicle_model import VehicleModel, calibration_fields, with_factors
from ..record import AxleRecord
from .approach_problem import (
    CALIBRATION_PARAMETERS,
    DEFAULT_FIT,
    FACTOR_BOUNDS,
    ApproachProblem,
    ModelApproachProblem,
)
from .noise_bias import noise_bias
from .uncertainty import group_wald, hac_covariance, wald_dof

__all__ = [
    "CALIBRATION_PARAMETERS",
    "DEFAULT_FIT",
    "FACTOR_BOUNDS",
    "TEST_GROUPS",
    "ApproachFit",
    "calibrate_vehicle",
    "default_fit",
    "supports_calibration",
]

Float = np.float64
FitStatus = Literal["ok", "ill_conditioned", "fallback"]


@dataclass(frozen=True, eq=False)
class ApproachFit:
    """Result of :func:`calibrate_vehicle`.

    Attributes
    ----------
    factors : dict of str to float
        Factor on the configured value for every name of :data:`CALIBRATION_PARAMETERS` (1.0 when
        not fitted, all 1.0 on fallback).
    vehicle : VehicleModel
        The calibrated vehicle (the configured one on fallback).
    fit : tuple of str
        The fitted parameters (column order of ``singular_vectors``).
    residual_rms, nominal_residual_rms : float
        RMS of the projected approach mismatch at the estimate / with the configured vehicle [m].
    noise_floor : float
        ``residual_rms · sqrt(n / (n − n_par − n_drift))`` [m]: the misfit check's reference.
    singular_values, singular_vectors : ndarray
        Of the projected Jacobian ``∂r/∂ln(factor)`` per √sample [m], descending; rows: the right
        singular vectors, same order. ``condition``: ``s_max / s_min``.
    approach_used : float
        Road compared [m].
    status : {"ok", "ill_conditioned", "fallback"}
    reason : str
    nfev : int
    covariance : ndarray
        Of the fitted ``ln(factor)`` (order of ``fit``): :mod:`.uncertainty`.
    wald_dof : float
        Effective degrees of freedom of ``covariance`` in the direction of the Wald statistic
        (:func:`~.uncertainty.wald_dof`; NaN on fallback).
    group_tests : dict of str to (float, float, tuple of str)
        Per group of :data:`TEST_GROUPS` with a fitted member, ``(W, ν, members)`` of the Wald
        test of that group alone (:func:`~.uncertainty.group_wald`): the odometry's
        distance factor and the vehicle's factors are tested apart (empty on fallback).
    """

    factors: dict[str, float]
    vehicle: VehicleModel
    fit: tuple[str, ...]
    residual_rms: float
    nominal_residual_rms: float
    noise_floor: float
    singular_values: NDArray[Float]
    singular_vectors: NDArray[Float]
    condition: float
    approach_used: float
    status: FitStatus
    reason: str
    nfev: int = 0
    covariance: NDArray[Float] = field(default_factory=lambda: np.zeros((0, 0)))
    wald_dof: float = math.nan
    group_tests: dict[str, tuple[float, float, tuple[str, ...]]] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status != "fallback"

    @property
    def distance_factor(self) -> float:
        return self.factors["distance_factor"]

    def weakest_combination(self, tol: float = 0.1) -> str:
        """The least identifiable combination of log-factors, e.g. ``"0.88 c2 + 0.46 c1"``."""
        if self.singular_vectors.size == 0 or not np.all(np.isfinite(self.singular_vectors)):
            return ""
        v = self.singular_vectors[-1]
        order = sorted(zip(v.tolist(), self.fit, strict=True), key=lambda t: -abs(t[0]))
        terms = [(c, n) for c, n in order if abs(c) >= tol]
        sign0 = np.sign(terms[0][0]) if terms else 1.0
        out = ""
        for i, (c, n) in enumerate(terms):
            sep = "" if i == 0 else (" − " if np.sign(c) != sign0 else " + ")
            out += f"{sep}{abs(c):.2f} {n}"
        return out


def supports_calibration(vehicle: VehicleModel) -> bool:
    """True when the vehicle's model declares what the approach calibration may fit."""
    return bool(calibration_fields(vehicle))


def default_fit(vehicle: VehicleModel) -> tuple[str, ...]:
    """What :func:`calibrate_vehicle` fits by default for this vehicle's model: its
    ``default_calibration`` and the odometry's distance factor."""
    return (*getattr(vehicle, "default_calibration", ()), "distance_factor")


def _fallback(vehicle: VehicleModel, fit: tuple[str, ...], reason: str, approach: float = 0.0) -> ApproachFit:
    nan = float("nan")
    return ApproachFit(
        factors=dict.fromkeys(CALIBRATION_PARAMETERS, 1.0),
        vehicle=vehicle,
        fit=fit,
        residual_rms=nan,
        nominal_residual_rms=nan,
        noise_floor=nan,
        singular_values=np.full(len(fit), nan),
        singular_vectors=np.full((len(fit), len(fit)), nan),
        condition=nan,
        approach_used=approach,
        status="fallback",
        reason=reason,
    )


def calibrate_vehicle(
    record: AxleRecord,
    vehicle: VehicleModel,
    *,
    approach_length: float = 40.0,
    min_approach_length: float = 30.0,
    margin: float = 3.0,
    fit: Sequence[str] | None = None,
    stride: int = 4,
    drift_cutoff: float = 2.0,
    lowpass: float = 0.0,
    max_condition: float = 1e4,
    xtol: float = 1e-8,
    max_nfev: int = 30,
    noise_sigma: ArrayLike | None = None,
    noise_lowpass: float = 0.0,
) -> ApproachFit:
    """Calibrate the vehicle model on the approach road before the bridge (see the module doc).

    Parameters
    ----------
    record : AxleRecord
        Positions 0 at the configured entrance; it must start ``min_approach_length + margin``
        (+ the suspension's settling distance) before it.
    vehicle : VehicleModel
        The configured vehicle, body mass and CG from the weighed axle loads; any registered
        model that declares its ``calibration_fields`` (the half-car's Jacobian is analytic,
        other models' by forward differences).
    approach_length : float
        Longest stretch compared [m] (the nearest to the bridge).
    min_approach_length : float
        Below this available length the result is ``fallback`` (the configured vehicle) [m].
    margin : float
        Road kept free before the configured entrance [m] (must exceed the entrance error).
    fit : sequence of str, optional
        Fitted parameters: the model's ``calibration_fields`` and ``distance_factor``; default
        :func:`default_fit`; empty: only evaluate the configured model's mismatch
        (``noise_floor`` for the misfit check).
    stride : int
        Every ``stride``-th front sample is a residual.
    drift_cutoff : float
        Cosines below this frequency are projected out too [Hz].
    lowpass : float
        Zero-phase low-pass of the accelerations [Hz] (0: none; the record may be filtered already).
    max_condition : float
        Above this Jacobian condition the status is ``ill_conditioned`` (estimate kept).
    xtol, max_nfev
        Solver tolerance on the log-factors and evaluation cap.
    noise_sigma : array_like, shape (2,), optional
        White-noise standard deviation of the accelerometers [m/s²] (before any low-pass): the
        least-squares estimate is moved by the noise's own pull on it (:mod:`.noise_bias`),
        which at SNR 10 biased the suspension damping by 1.3 standard errors. None or 0: not.
    noise_lowpass : float
        The low-pass the record went through before this call [Hz] (0: none; a ``lowpass`` of
        this call replaces it).
    """
    fit_t = default_fit(vehicle) if fit is None else tuple(fit)
    allowed = (*calibration_fields(vehicle), "distance_factor")
    bad = [n for n in fit_t if n not in allowed]
    if bad or len(set(fit_t)) != len(fit_t):
        raise ConfigError(
            f"fit must name distinct parameters of {type(vehicle).__name__}'s calibration, "
            f"{', '.join(map(repr, allowed))} (got {fit_t!r})"
        )
    x = record.position
    speed = float(np.max(np.gradient(x)) * record.sampling_rate)
    settle = vehicle.settling_time * speed + 4.0 * speed / record.sampling_rate
    start = float(x[0]) + settle
    hi = -margin
    available = hi - start
    if available < min_approach_length:
        return _fallback(
            vehicle,
            fit_t,
            f"too little approach road: {max(available, 0.0):.3g} m < {min_approach_length:.3g} m "
            f"(the record starts {-x[0]:.3g} m before the entrance)",
            max(available, 0.0),
        )
    if lowpass > 0.0:
        record = AxleRecord(
            lowpass_filter(record.acceleration, record.sampling_rate, lowpass),
            record.position,
            record.sampling_rate,
            record.t0,
        )
    lo = max(start, hi - approach_length)
    prob: ApproachProblem | ModelApproachProblem
    kw = {"stride": stride, "drift_cutoff": drift_cutoff, "settle": settle}
    if isinstance(vehicle, HalfCar) and type(vehicle) is HalfCar:  # the analytic Jacobian
        prob = ApproachProblem(record, vehicle, fit_t, (lo, hi), **kw)  # type: ignore[arg-type]
    else:
        prob = ModelApproachProblem(record, vehicle, fit_t, (lo, hi), **kw)  # type: ignore[arg-type]
    p0 = np.zeros(len(fit_t))
    r0, _ = prob.evaluate(p0, jacobian=False)
    rms0 = float(np.sqrt(np.mean(r0**2)))
    n = r0.size
    if not fit_t:
        floor0 = rms0 * float(np.sqrt(n / max(n - prob.n_drift, 1)))
        return ApproachFit(
            dict.fromkeys(CALIBRATION_PARAMETERS, 1.0), vehicle, (), rms0, rms0, floor0,
            np.zeros(0), np.zeros((0, 0)), float("nan"), hi - lo, "ok", "",
        )  # fmt: skip
    cache: dict[bytes, tuple[NDArray[Float], NDArray[Float]]] = {}

    def _eval(p: NDArray[Float]) -> tuple[NDArray[Float], NDArray[Float]]:
        key = p.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = prob.evaluate(p)
        return cache[key]

    lower = np.log([FACTOR_BOUNDS[nm][0] for nm in fit_t])
    upper = np.log([FACTOR_BOUNDS[nm][1] for nm in fit_t])
    res = scipy.optimize.least_squares(
        lambda p: _eval(p)[0],
        p0,
        jac=lambda p: _eval(p)[1],
        bounds=(lower, upper),
        method="trf",
        x_scale="jac",
        xtol=xtol,
        ftol=1e-10,
        gtol=1e-10,
        max_nfev=max_nfev,
    )
    r, jac = _eval(res.x)
    x_fit = res.x
    if noise_sigma is not None:
        step = noise_bias(
            lambda rec: type(prob)(rec, vehicle, fit_t, (lo, hi), **kw),  # type: ignore[arg-type]
            record,
            res.x,
            jac,
            noise_sigma,
            lowpass=lowpass if lowpass > 0.0 else noise_lowpass,
        )
        x_fit = np.clip(res.x + step, lower, upper)
    rms = float(np.sqrt(np.mean(r**2)))
    floor = rms * float(np.sqrt(n / max(n - len(fit_t) - prob.n_drift, 1)))
    _, sv, vt = np.linalg.svd(jac / np.sqrt(n), full_matrices=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
    fac = prob.factors(x_fit)
    near = np.minimum(np.abs(x_fit - lower), np.abs(x_fit - upper)) < 1e-6
    at_bound = [nm for j, nm in enumerate(fit_t) if near[j]]
    common = {"residual_rms": rms, "nominal_residual_rms": rms0, "noise_floor": floor}
    common["approach_used"] = hi - lo
    if at_bound:
        out = _fallback(vehicle, fit_t, f"factor(s) {', '.join(at_bound)} at their bounds", hi - lo)
        return dataclasses.replace(out, **common)  # type: ignore[arg-type]
    if not rms < rms0 * (1.0 + 1e-9):
        out = _fallback(vehicle, fit_t, "the fit did not reduce the approach mismatch", hi - lo)
        return dataclasses.replace(out, **common)  # type: ignore[arg-type]
    status: FitStatus = "ok"
    reason = ""
    if cond > max_condition:
        status, reason = "ill_conditioned", f"Jacobian condition {cond:.3g} > {max_condition:.3g}"
    cov = hac_covariance(jac, r)
    calibrated = with_factors(vehicle, fac)
    return ApproachFit(
        factors=fac,
        vehicle=calibrated,
        fit=fit_t,
        residual_rms=rms,
        nominal_residual_rms=rms0,
        noise_floor=floor,
        singular_values=sv,
        singular_vectors=vt,
        condition=cond,
        approach_used=hi - lo,
        status=status,
        reason=reason,
        nfev=int(res.nfev),
        covariance=cov,
        wald_dof=wald_dof(jac, r, x_fit, cov),
        group_tests=_group_tests(jac, r, x_fit, cov, fit_t),
    )


#: The calibration's two hypotheses, tested apart (:func:`calibrate_vehicle`'s ``group_tests``):
#: the odometry's scale, and the vehicle model (every other fitted factor). A real odometry error
#: must not bring in the vehicle's noisy refit, nor a tiny, well-determined odometry bias (0.02 %
#: at SNR 50 on axle sensors, σ 0.002 %) the vehicle's.
TEST_GROUPS = ("odometry", "vehicle")


def _group_tests(
    jac: NDArray[Float], r: NDArray[Float], x: NDArray[Float], cov: NDArray[Float], fit: tuple[str, ...]
) -> dict[str, tuple[float, float, tuple[str, ...]]]:
    groups = {
        "odometry": tuple(n for n in fit if n == "distance_factor"),
        "vehicle": tuple(n for n in fit if n != "distance_factor"),
    }
    out = {}
    for name in TEST_GROUPS:
        members = groups[name]
        if members:
            w, nu = group_wald(jac, r, x, cov, [fit.index(n) for n in members])
            out[name] = (w, nu, members)
    return out

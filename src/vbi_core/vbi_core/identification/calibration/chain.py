"""Identification with the vehicle calibrated on the approach road, the bridge located on the
bridge section and the fit checked (issue 11): the default chain of the pipeline and the CLI.

0. The positions smoothed: a penalised cubic B-spline ``x(t)``, its smoothing by GCV
   (:mod:`~.odometry`, issue 14; centimetre odometry noise otherwise biases the estimate and
   still passes the misfit check).
1. :func:`~.fit.calibrate_vehicle` on the approach road: ``K1, K2, C1, C2, I_s`` and the
   odometry distance factor ``f_x`` (body mass and CG from the configured, weighed axle loads),
   the noise's own pull on the least-squares fit removed (:mod:`~.noise_bias`).
2. Positions scaled by ``f_x`` (pivot at the configured entrance); the offset ``δ`` of the wheels
   against the bridge (entrance error plus ``v τ`` of an odometry lag) found with ξ on the bridge
   section (:func:`~.location.locate_bridge`): a scan at 0.75 m steps with ξ minimised at each
   step, then the minimum of that profile in δ, on the objective's own (for the likelihood:
   noise-weighted) mismatch.
3. The paper's grid search and refinement of ξ at ``δ`` on the drift-projected ``r_error`` (the
   default objective, the likelihood: the wheels moved to its joint minimum in ``(ξ, δ)`` and
   the position's share of ξ's variance in the interval, :func:`~.position_share.position_fit`).
4. Misfit check: ``bridge_rms / sqrt(noise_floor² + (1e-3 · signal_rms)²)`` above
   ``mismatch_threshold`` (1.5) → status ``model_mismatch``, the ratio in the reason.

Method, where its thresholds come from (the session-11 prototype study) and what it measures on
this code: ``docs/calibration.md``.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from ..._blas import one_blas_thread
from ...models.bridge import Bridge
from ...models.measurement import lowpass_along
from ...models.vehicle_model import VehicleModel
from ..estimate import DampingEstimate, _estimate
from ..inversion import ProfileInversion
from ..noise import estimate_noise_sigma, negligible_noise
from ..objectives import Objective, make_objective
from ..options import PAPER_GRID, IdentificationOptions
from ..record import AxleRecord
from ..response import BridgeResponse
from ..shared_steps import shared_steps
from ..uncertainty import MODEL_TOLERANCE
from .fit import ApproachFit, calibrate_vehicle, default_fit, supports_calibration
from .location import DriftProjectedRError, locate_bridge
from .odometry import smooth_record
from .options import (
    CALIBRATABLE,
    CALIBRATION_SIGNIFICANCE,
    MISMATCH_THRESHOLD,
    CalibrationOptions,
)
from .position_share import position_fit, profiled_shift
from .result import VehicleCalibration, calibrated_inputs
from .stiffness import Stage, refit_bridge_stiffness
from .uncertainty import calibration_variance, wald_critical

__all__ = [
    "CALIBRATABLE",
    "CALIBRATION_SIGNIFICANCE",
    "MISMATCH_THRESHOLD",
    "MODEL_TOLERANCE",
    "CalibrationOptions",
    "calibrated_inputs",
    "identify_calibrated",
]

Float = np.float64
#: The likelihood's Newton step in δ [m] below which the wheels stay (ξ: ≤ ~0.4 %/mm, docs/intervals.md)
_POSITION_MOVE = 1e-3
_NAMES = {"k1": "k1", "k2": "k2", "c1": "c1", "c2": "c2", "inertia": "inertia", "distance_factor": "distance"}


def _tested(fit: ApproachFit, significance: float) -> tuple[bool, bool, str]:
    """Whether the approach road rejects the configured vehicle, and the odometry's scale, each by
    the Wald test of its own factors (``fit.group_tests``) at ``significance`` / the number of
    tests (Bonferroni: under the configured ones both are rejected together at most at
    ``significance``); and what is kept, with why. An untestable (NaN) statistic rejects."""
    tests = fit.group_tests
    level = significance / max(len(tests), 1)
    rejected: dict[str, bool] = {}
    kept: list[str] = []
    for name, (w, nu, members) in tests.items():
        k = len(members)
        critical = wald_critical(k, nu, level)
        rejected[name] = not (math.isfinite(w) and w < critical)
        if rejected[name]:
            continue
        what = "configured vehicle" if name == "vehicle" else "odometry's scale"
        if nu < 2 * k:  # the covariance is too uncertain for the test to say much
            kept.append(
                f"the approach road cannot test the {what} (the fit's covariance has {nu:.3g} "
                f"effective degrees of freedom for {k} factors; Wald statistic {w:.3g}): it is used"
            )
        else:
            law = f"Hotelling T²({k}, ν {nu:.3g})" if math.isfinite(nu) else f"χ²({k})"
            kept.append(
                f"the approach road agrees with the {what} (Wald statistic of its fitted factors "
                f"{w:.3g} < {critical:.3g}, {law}, at level {level:g}): it is used"
            )
    return rejected.get("vehicle", True), rejected.get("odometry", True), "; ".join(kept)


def _calibration(
    fit: ApproachFit | None,
    copts: CalibrationOptions,
    reason: str,
    *,
    vehicle_used: bool = True,
    distance_used: bool = True,
) -> VehicleCalibration:
    """What the estimate reports of the calibration (``vehicle_used``, ``distance_used``: the
    fitted vehicle, odometry scale was used; what a good fit did not use is reported as the
    configured value's factor, 1, and ``reason`` says why)."""
    fixed = copts.fixed
    if fit is None or not copts.calibrate:
        status = "off" if not copts.calibrate else "nominal"
        return VehicleCalibration(
            approach_residual=math.nan if fit is None else fit.noise_floor,
            nominal_residual=math.nan if fit is None else fit.nominal_residual_rms,
            approach_length=0.0 if fit is None else fit.approach_used,
            status=status,  # type: ignore[arg-type]
            reason=reason,
            fixed=fixed,
        )
    f = dict(fit.factors)
    if fit.ok and not vehicle_used:  # a good fit, but the configured vehicle was used
        f.update((n, 1.0) for n in f if n != "distance_factor")
    if fit.ok and not distance_used:
        f["distance_factor"] = 1.0
    used = vehicle_used or distance_used
    return VehicleCalibration(
        k1_factor=f["k1"],
        k2_factor=f["k2"],
        c1_factor=f["c1"],
        c2_factor=f["c2"],
        inertia_factor=f["inertia"],
        kt1_factor=f.get("kt1", 1.0),
        kt2_factor=f.get("kt2", 1.0),
        distance_factor=f["distance_factor"],
        approach_residual=fit.noise_floor,
        nominal_residual=fit.nominal_residual_rms,
        approach_length=fit.approach_used,
        condition=fit.condition,
        weakest=fit.weakest_combination(),
        status="calibrated" if fit.ok and used else "nominal",
        reason="; ".join(filter(None, [fit.reason if used or not fit.ok else "", reason])),
        fixed=fixed,
    )


def _trimmed(record: AxleRecord, lo: float, hi: float) -> AxleRecord:
    x = record.position
    a = max(int(np.searchsorted(x, lo)) - 1, 0)
    b = min(int(np.searchsorted(x, hi)) + 1, x.size)
    return AxleRecord(
        record.acceleration[a:b], x[a:b], record.sampling_rate, record.time_at(a / record.sampling_rate)
    )


def identify_calibrated(
    record: AxleRecord,
    vehicle: VehicleModel,
    bridge: Bridge,
    *,
    options: IdentificationOptions | None = None,
    calibration: CalibrationOptions | None = None,
) -> DampingEstimate:
    """Damping of one crossing with the vehicle calibrated on the approach road (module doc).

    Parameters
    ----------
    record : AxleRecord
        Positions 0 at the configured entrance, from ``min_approach_length + max_offset`` (+ the
        suspension's settling distance) before it (less: the configured vehicle, calibration
        status ``nominal``) until the rear axle has left the bridge (``calibration.search_room``,
        3.5 m, more lets the position search look ``max_offset`` far; less narrows it).
    vehicle : VehicleModel
        Configured vehicle, any registered model that declares its ``calibration_fields`` (the
        fitted factors: its ``default_calibration`` and the odometry's; a model that declares
        none: status ``nominal`` with the reason), body mass and CG from its weighed axle loads.
    bridge : Bridge
    options : IdentificationOptions, optional
        ``lowpass`` filters the whole record once, before everything, along the distance
        travelled (:func:`~vbi_core.models.measurement.lowpass_along`: at a constant speed the
        same as in time).
    calibration : CalibrationOptions, optional

    Returns
    -------
    DampingEstimate
        With ``calibration`` filled in and status ``model_mismatch`` when the bridge section is
        not explained by the (calibrated) models.
    """
    # one BLAS thread: threads only cost (3× under load); steps 1-3 once (:mod:`..shared_steps`)
    with one_blas_thread(), shared_steps():
        return _identify_calibrated(record, vehicle, bridge, options, calibration)


def _identify_calibrated(
    record: AxleRecord,
    vehicle: VehicleModel,
    bridge: Bridge,
    options: IdentificationOptions | None,
    calibration: CalibrationOptions | None,
) -> DampingEstimate:
    opts = options or IdentificationOptions()
    copts = calibration or CalibrationOptions()
    record = smooth_record(record, knot_spacing=copts.odometry_knot_spacing)  # noisy odometry
    filtered, lk, fs = opts.lowpass, opts.likelihood, record.sampling_rate
    sigma = None
    if filtered > 0.0:  # the likelihood's σ̂ from above the signal, before the low-pass
        sigma = lk.noise_sigma or estimate_noise_sigma(record.acceleration, fs, band=lk.noise_band)
        if negligible_noise(sigma, record.acceleration):  # no noise to cut: not filtered
            filtered, opts = 0.0, dataclasses.replace(opts, lowpass=0.0)
        else:
            lk = dataclasses.replace(lk, noise_sigma=(float(sigma[0]), float(sigma[1])))
            acc = lowpass_along(record.acceleration, record.position, fs, filtered)
            record = AxleRecord(acc, record.position, fs, record.t0)
            opts = dataclasses.replace(opts, lowpass=0.0, likelihood=lk)
    fit: ApproachFit | None = None
    reason = ""
    noise_sigma = opts.likelihood.noise_sigma  # σ̂ for the noise's pull on the approach fit (.noise_bias)
    if noise_sigma is None:  # not low-passed: from the record itself (measured above when it was to be)
        if sigma is None:
            sigma = estimate_noise_sigma(record.acceleration, fs, band=lk.noise_band)
        noise_sigma = (float(sigma[0]), float(sigma[1]))
    if supports_calibration(vehicle):
        names = () if not copts.calibrate else tuple(n for n in default_fit(vehicle) if n not in copts.fixed)
        fit = calibrate_vehicle(
            record,
            vehicle,
            approach_length=copts.approach_length,
            min_approach_length=copts.min_approach_length,
            margin=copts.max_offset,
            fit=names,
            drift_cutoff=copts.drift_cutoff,
            noise_sigma=noise_sigma,
            noise_lowpass=filtered,
        )
        if not fit.ok:
            reason = "the configured vehicle is used"
    else:
        reason = (
            f"the vehicle model {type(vehicle).__name__} declares nothing the approach calibration can fit"
        )
    fitted = fit is not None and fit.ok and copts.calibrate
    use_vehicle = use_distance = fitted
    if fitted and fit is not None and copts.significance > 0.0 and fit.fit:
        # the calibrated vehicle (odometry) only when the data reject the configured one (its
        # scatter under noise would otherwise move ξ more than a true vehicle's configuration
        # error does); the two tested apart
        use_vehicle, use_distance, kept = _tested(fit, copts.significance)
        reason = "; ".join(filter(None, [reason, kept]))
    model: VehicleModel = fit.vehicle if use_vehicle and fit is not None else vehicle
    f_x = fit.distance_factor if use_distance and fit is not None else 1.0
    scaled = AxleRecord(record.acceleration, f_x * record.position, record.sampling_rate, record.t0)
    speed = float(np.max(np.gradient(scaled.position)) * scaled.sampling_rate)
    # the approach road too: with a varying speed the linear correction is fixed on it
    margin = copts.max_offset + model.settling_time * speed + max(copts.approach_length, 1.0)
    end = bridge.span + model.wheelbase + max(copts.search_room, copts.max_offset) + 0.5
    located = _trimmed(scaled, -margin, end)
    search: AxleRecord | None = None
    if "position" not in copts.fixed and copts.max_offset > 0.0:  # on a shorter approach: faster
        v = np.gradient(located.position)
        # the linear correction needs no approach at a steady speed, unless the model's free
        # vibration is fitted on it (ProfileInversion.uses_approach)
        basis = getattr(model, "transient_basis", None)
        free = basis is not None and basis(2, 1.0 / located.sampling_rate)[0].shape[0] > 0
        steady = float(np.ptp(v)) <= 1e-3 * float(np.mean(v)) and not free
        search = (
            _trimmed(located, -(margin - max(copts.approach_length, 1.0) + 10.0), end) if steady else located
        )

    def stage(b: Bridge) -> Stage:
        """The wheels located against bridge model ``b``, steps 1-4 and the projected r_error."""
        d = 0.0
        if search is not None:
            d, _ = locate_bridge(
                search, model, b, opts, copts.max_offset, copts.drift_cutoff, copts.scan_step
            )
        return placed(b, d)

    def placed(b: Bridge, d: float) -> Stage:
        """Steps 1-4 and the projected r_error with the wheels at offset ``d`` against ``b``."""
        final = AxleRecord(located.acceleration, located.position + d, located.sampling_rate, located.t0)
        inv = ProfileInversion(final, model, b.span, None, opts)
        response = BridgeResponse(inv, b, opts)
        return d, inv, response, DriftProjectedRError(inv, response, copts.drift_cutoff)

    coarse = opts.grid
    if opts.grid == PAPER_GRID and opts.refine and copts.grid_stride > 1:  # 0.5, 0.6, 0.8 … 6 %
        k = copts.grid_stride
        coarse = tuple(sorted({opts.grid[0], *opts.grid[k - 1 :: k], opts.grid[-1]}))
    final_opts = dataclasses.replace(opts, grid=coarse) if len(coarse) >= 3 else opts
    cal = _calibration(fit, copts, reason, vehicle_used=use_vehicle, distance_used=use_distance)

    def identify(st: Stage, b: Bridge) -> tuple[DampingEstimate, float, float, float, Stage]:
        """ξ by the configured objective (the paper's r_error in its drift-projected form; any
        other, e.g. the whitened likelihood, as it is), and the misfit check of the projected
        bridge mismatch: (estimate, its rms [m], the floor [m], their ratio, the stage used).

        With the likelihood and a searched position, the wheels are moved to the likelihood's
        own joint minimum in (ξ, δ) (one Newton step from the search's δ, which minimises the
        projected r_error: a noisier estimate of δ, 3-20 cm off at SNR 20 on the 35 m bridge where
        the likelihood's is 1-3 cm), and ξ's interval carries the position's share of its
        variance (:func:`~.position_share.position_fit`, docs/intervals.md)."""
        objective, est = first_estimate(st)
        pos = None
        if search is not None and math.isfinite(est.std):
            pos = position_fit(objective, st[1], st[2], est.damping_refined)
            if pos is not None and abs(pos.delta_step) > _POSITION_MOVE:
                st = placed(b, st[0] + pos.delta_step)
                objective, est = first_estimate(st)
        _, inv, response, projected = st
        if math.isfinite(est.std):
            # the variance ξ̂ owes to the calibration (:mod:`.uncertainty`) and to the
            # located position (:func:`~.position_share.position_fit`), as shares of the noise's
            # own, before the model-form floor (which the likelihood adds again, in quadrature,
            # after this widening): docs/intervals.md
            std = getattr(objective, "noise_std", est.std)
            share = 0.0
            if fitted and fit is not None and supports_calibration(model):
                xi = est.damping_refined
                # the configured vehicle kept: the shift the fitted one would make (its square)
                kept = None if use_vehicle else np.log([fit.factors[n] for n in fit.fit])
                var = calibration_variance(
                    objective, inv, model, fit.fit, fit.covariance, xi, position=pos, kept=kept
                )
                if var > 0.0 and std > 0.0:
                    share += var / std**2
            if pos is not None:
                share += pos.correlation / (1.0 - pos.correlation)
            loads = opts.likelihood.load_uncertainty > 0.0 and hasattr(objective, "position_shift")
            if loads and pos is not None:  # the loads' share (:mod:`..load_share`), wheels placed again
                objective.position_shift = functools.partial(profiled_shift, objective, pos)  # type: ignore[attr-defined]
            if share > 0.0 or (loads and pos is not None):
                objective.inflation = 1.0 + share  # type: ignore[attr-defined]
                est = _estimate(objective, inv, response, final_opts)
        xi = est.damping_refined
        rms = math.sqrt(projected(xi) / projected.front.size) if math.isfinite(xi) else math.nan
        w_b = response.displacement(xi)
        signal = float(np.sqrt(np.mean(w_b[projected.front, 0] ** 2)))
        floor = math.hypot(cal.approach_residual, MODEL_TOLERANCE * signal)
        return est, rms, floor, rms / floor if floor > 0 else math.nan, st

    def first_estimate(st: Stage) -> tuple[Objective, DampingEstimate]:
        _, inv, response, projected = st
        objective: Objective = (
            projected if opts.objective == "r_error" else make_objective(opts.objective, inv, response)
        )
        return objective, _estimate(objective, inv, response, final_opts)

    est, bridge_rms, floor, ratio, current = identify(stage(bridge), bridge)
    notes: list[str] = []
    stiffness = 1.0
    if math.isfinite(ratio) and ratio > copts.mismatch_threshold and "bridge_stiffness" not in copts.fixed:
        refit = refit_bridge_stiffness(stage, bridge, current, est.damping_refined)
        if refit is not None:
            again = identify(refit.stage, refit.bridge)
            if again[3] <= copts.mismatch_threshold:  # the stiffness explains the data
                stiffness = refit.factor
                est, bridge_rms, floor, ratio, current = again
                notes.append(
                    f"bridge EJ × {stiffness:.4f} of the configured model's, identified with ξ "
                    "(the configured bridge did not explain the data)"
                )
    delta = current[0]
    cal = dataclasses.replace(
        cal,
        position_offset=delta,
        entrance_offset=-delta / f_x,
        time_offset=0.0,
        bridge_residual=bridge_rms,
        misfit_ratio=ratio,
        bridge_stiffness_factor=stiffness,
    )
    status = est.status
    reasons = [est.reason] if est.reason else []
    reasons += notes
    if math.isfinite(ratio) and ratio > copts.mismatch_threshold:
        status = "model_mismatch"
        reasons.append(
            f"bridge-section mismatch {bridge_rms:.3g} m is {ratio:.3g}× the floor {floor:.3g} m "
            f"(approach noise floor and model tolerance; > {copts.mismatch_threshold:g}): the models "
            "do not explain the data"
        )
    # enter/exit times in the record's own (odometry) frame
    t = record.elapsed
    xb = f_x * record.position + delta
    return dataclasses.replace(
        est,
        status=status,
        reason="; ".join(reasons),
        calibration=cal,
        enter_time=record.time_at(float(np.interp(0.0, xb, t))),
        exit_time=record.time_at(float(np.interp(bridge.span + model.wheelbase, xb, t))),
    )

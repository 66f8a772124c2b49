"""Issue 11: the vehicle calibrated on the approach road, the bridge located, the misfit check.

Honest data (2× elements, Δt/2, decimated) from a perturbed vehicle and distorted odometry,
identified with the configured (nominal) vehicle.
"""

from __future__ import annotations

import dataclasses
import functools
import re
from pathlib import Path

import numpy as np
import pytest

from vbi_core import Bridge, RoadSpec, Scenario, simulate_crossing
from vbi_core.errors import ConfigError
from vbi_core.identification import AxleRecord, CalibrationOptions, IdentificationOptions, identify_calibrated
from vbi_core.identification.inversion import ProfileInversion
from vbi_core.identification.response import BridgeResponse
from vbi_core.io.bag_writer import write_drive_bag
from vbi_core.io.drive import drive_messages
from vbi_core.models.vehicle import HalfCar
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_bag

BRIDGE = Bridge.preset("15m")


def _honest(
    vehicle: HalfCar | None = None, bridge: Bridge = BRIDGE, approach: float = 37.0, **kw: float
) -> AxleRecord:
    """Record of a crossing simulated on a model twice as fine as the identifier's."""
    sc = Scenario(
        bridge=bridge,
        vehicle=vehicle or HalfCar(),
        road=RoadSpec(road_class="A", seed=5),
        approach=approach,
        run_out=4.0,
        **kw,  # type: ignore[arg-type]
    )
    fine = sc.replace(
        bridge=dataclasses.replace(bridge, n_elements=2 * bridge.n_elements), sampling_rate=2 * 8192.0
    )
    record, _ = AxleRecord.from_crossing(simulate_crossing(fine), approach=approach, run_out=4.0, decimate=2)
    return record


@pytest.fixture(scope="module")
def perturbed() -> AxleRecord:
    """K1 +5 %, C2 −20 %, pitch inertia +3 %; odometry reads 1 % short and the entrance is
    configured 1 m too early (the bridge is at odometry x = +1 m)."""
    car = HalfCar()
    true = dataclasses.replace(car, k1=1.05 * car.k1, c2=0.8 * car.c2, pitch_inertia=1.03 * car.pitch_inertia)
    rec = _honest(true, approach=38.0)
    return AxleRecord(rec.acceleration, rec.position / 1.01 + 1.0, rec.sampling_rate, rec.t0)


def test_calibration_recovers_the_perturbed_vehicle_odometry_and_entrance(perturbed: AxleRecord) -> None:
    est = identify_calibrated(perturbed, HalfCar(), BRIDGE)
    cal = est.calibration
    assert cal.status == "calibrated", cal.reason
    assert cal.k1_factor == pytest.approx(1.05, rel=5e-3)
    assert cal.k2_factor == pytest.approx(1.0, rel=5e-3)
    assert cal.c1_factor == pytest.approx(1.0, rel=0.05)
    assert cal.c2_factor == pytest.approx(0.8, rel=0.05)
    assert cal.inertia_factor == pytest.approx(1.03, rel=5e-3)
    assert cal.distance_factor == pytest.approx(1.01, rel=5e-4)
    assert cal.entrance_offset == pytest.approx(1.0, abs=0.02)
    assert cal.approach_length == pytest.approx(30.0, abs=4.0)
    assert np.isfinite(cal.condition)
    assert cal.weakest
    assert est.status == "ok", est.reason
    assert est.damping_refined == pytest.approx(0.03, rel=0.03)
    doc = est.to_dict()["calibration"]
    assert isinstance(doc, dict)
    for key in ("k1_factor", "k2_factor", "c1_factor", "c2_factor", "distance_factor", "approach_residual"):
        assert isinstance(doc[key], float)


def test_without_calibration_the_same_record_is_badly_off(perturbed: AxleRecord) -> None:
    est = identify_calibrated(perturbed, HalfCar(), BRIDGE, calibration=CalibrationOptions(calibrate=False))
    assert est.calibration.status == "off"
    assert abs(est.damping_refined / 0.03 - 1.0) > 0.1


def test_fixed_parameters_stay_at_their_configured_values(perturbed: AxleRecord) -> None:
    est = identify_calibrated(
        perturbed, HalfCar(), BRIDGE, calibration=CalibrationOptions(fixed=("c1", "c2", "position"))
    )
    cal = est.calibration
    assert cal.c1_factor == cal.c2_factor == 1.0
    assert cal.position_offset == 0.0
    assert cal.fixed == ("c1", "c2", "position")
    with pytest.raises(ConfigError, match="fixed must name"):
        CalibrationOptions(fixed=("mass",))


def test_a_stiffer_bridge_than_modelled_is_identified_with_its_stiffness() -> None:
    """EJ +5 % in the data, noise-free: no vehicle factor explains it; the joint (ξ, EJ) fit with
    the wheels located again finds both (paper 4.7.1), and the misfit check then passes."""
    rec = _honest(bridge=dataclasses.replace(BRIDGE, stiffness_factor=1.05), approach=36.0)
    est = identify_calibrated(rec, HalfCar(), BRIDGE)
    assert est.calibration.status == "calibrated"
    assert est.status == "ok", est.reason
    assert est.damping_refined == pytest.approx(BRIDGE.damping_ratio, rel=0.01)
    assert est.calibration.bridge_stiffness_factor == pytest.approx(1.05, rel=0.002)
    assert est.calibration.misfit_ratio < 1.5
    named = re.search(r"bridge EJ × ([0-9.]+)", est.reason)  # the reason names the factor found
    assert named is not None, est.reason
    assert float(named.group(1)) == pytest.approx(1.05, rel=0.002)
    # held at the configured EJ, the same data are a model mismatch
    fixed = identify_calibrated(
        rec, HalfCar(), BRIDGE, calibration=CalibrationOptions(fixed=("bridge_stiffness",))
    )
    assert fixed.status == "model_mismatch"
    assert "the floor" in fixed.reason
    assert fixed.calibration.misfit_ratio > 1.5
    assert fixed.calibration.bridge_stiffness_factor == 1.0


def test_a_heavier_bridge_than_modelled_is_a_model_mismatch() -> None:
    """Mass +15 % in the data: the frequencies drop as from a softer bridge, but the static
    deflection does not; no EJ factor explains both, and the estimate is not called ok."""
    heavy = dataclasses.replace(BRIDGE, mass_per_length=1.15 * BRIDGE.mass_per_length)
    est = identify_calibrated(_honest(bridge=heavy, approach=36.0), HalfCar(), BRIDGE)
    assert est.status == "model_mismatch", (est.status, est.reason, est.damping_refined)
    assert est.calibration.misfit_ratio > 1.5
    assert est.calibration.bridge_stiffness_factor == 1.0


def test_too_little_approach_road_falls_back_to_the_configured_vehicle() -> None:
    rec = _honest(approach=12.0)
    est = identify_calibrated(rec, HalfCar(), BRIDGE)
    assert est.calibration.status == "nominal"
    assert "too little approach road" in est.calibration.reason
    assert est.calibration.k1_factor == 1.0
    assert est.reason == ""  # the estimate is fine; the calibration says why it did not run
    assert est.damping_refined == pytest.approx(0.03, rel=0.03)


def test_braking_over_the_bridge_is_identified() -> None:
    rec = _honest(approach=36.0, acceleration=-2.0)
    est = identify_calibrated(rec, HalfCar(), BRIDGE)
    assert est.status == "ok", est.reason
    assert est.damping_refined == pytest.approx(0.03, rel=0.01)


def test_bag_path_and_record_path_give_the_same_calibration(tmp_path: Path) -> None:
    """A bag from the configured drive, through the assembler: the same calibration as the
    crossing's record (custom bridge and vehicle from the configuration)."""
    cfg = PipelineConfig.from_file(
        None, {"approach": 50.0, "bridge.preset": "25m", "speed": 25.0, "vehicle.k1": 2.2e6, "run_out": 4.0}
    )
    crossing = simulate_crossing(cfg.scenario)
    d = drive_messages(crossing, bridge_start=cfg.bridge_start)
    write_drive_bag(tmp_path / "bag", [d], namespace=cfg.namespace, storage=cfg.storage)
    ((c, from_bag),) = identify_bag(tmp_path / "bag", cfg)
    assert c.complete
    assert c.record is not None
    assert c.record.position[0] < -cfg.record_approach + 0.5
    record, _ = AxleRecord.from_crossing(crossing, approach=cfg.record_approach, run_out=3.5, measured=True)
    direct = identify_calibrated(
        record, cfg.scenario.vehicle, cfg.scenario.bridge, options=cfg.identification_options()
    )
    a, b = from_bag.calibration, direct.calibration
    assert a.status == b.status == "calibrated"
    for key in ("k1_factor", "k2_factor", "c1_factor", "c2_factor", "distance_factor"):
        assert getattr(a, key) == pytest.approx(getattr(b, key), rel=1e-3), key
    assert from_bag.damping_refined == pytest.approx(direct.damping_refined, rel=2e-3)
    assert from_bag.damping_refined == pytest.approx(0.03, rel=0.02)


def test_a_stiffness_scaled_response_equals_the_response_of_the_scaled_bridge() -> None:
    """``with_stiffness`` scales ω by √f and the static part by 1/f; an FE model solved again with
    EJ × f (its own eigen-solution) gives the same bridge displacement under the wheels."""
    rec = _honest(approach=36.0)
    opts = IdentificationOptions()
    inv = ProfileInversion(rec, HalfCar(), BRIDGE.span, None, opts)
    base = BridgeResponse(inv, BRIDGE, opts)
    for f in (0.85, 1.07):
        scaled = BridgeResponse(inv, dataclasses.replace(BRIDGE, stiffness_factor=f), opts)
        for xi in (0.01, 0.05):
            want = scaled.displacement(xi)
            np.testing.assert_allclose(
                base.with_stiffness(f).displacement(xi), want, rtol=0, atol=1e-8 * np.abs(want).max()
            )


def test_the_projected_r_error_of_a_scaled_bridge_is_that_of_the_objective_built_for_it() -> None:
    """``with_response`` (the EJ fit's objective per trial stiffness) reuses the record's profile
    difference: the same mismatch, bit for bit, as the objective built anew for that response."""
    from vbi_core.identification.calibration.location import DriftProjectedRError

    rec = _honest(approach=36.0)
    opts = IdentificationOptions()
    inv = ProfileInversion(rec, HalfCar(), BRIDGE.span, None, opts)
    base = BridgeResponse(inv, BRIDGE, opts)
    objective = DriftProjectedRError(inv, base)
    xis = np.array([0.01, 0.03, 0.05])
    for f in (0.9, 1.07):
        scaled = base.with_stiffness(f)
        fresh = DriftProjectedRError(inv, scaled)
        np.testing.assert_array_equal(objective.with_response(scaled).errors(xis), fresh.errors(xis))
    stiffer = objective.with_response(base.with_stiffness(1.07)).errors(xis)
    assert not np.array_equal(stiffer, objective.errors(xis))


def test_the_calibrated_chain_reports_the_accelerometer_noise_of_the_raw_record() -> None:
    """It low-passes the record once, first; the noise σ̂ comes from above the signal before that
    (the simulated σ, to the estimator's ~1 %), and an interval at SNR 20 is not degenerate."""
    sc = Scenario(bridge=Bridge.preset("25m"), speed=25.0, approach=50.0, run_out=4.0, snr=20.0, noise_seed=4)
    cr = simulate_crossing(sc)
    rec, _ = AxleRecord.from_crossing(cr, approach=45.0, run_out=3.5)
    est = identify_calibrated(rec, sc.vehicle, sc.bridge, options=IdentificationOptions(lowpass=100.0))
    np.testing.assert_allclose(est.noise, cr.noise_sigma, rtol=0.05)
    lo, hi = est.interval
    assert lo < est.damping_refined < hi
    assert (hi - lo) / est.damping_refined > 0.02
    with pytest.raises(ConfigError, match="noise_sigma"):
        dataclasses.replace(IdentificationOptions().likelihood, noise_sigma=(0.1, -1.0))


SNR20_BRIDGE = Bridge.preset("25m")


@functools.cache
def _snr20_crossing(k1_factor: float) -> AxleRecord:
    """The record of the Wald tests' crossing: 25 m bridge at 25 m/s, SNR 20, noise seed 3, the
    paper's half-car with K1 × ``k1_factor``."""
    true = dataclasses.replace(HalfCar(), k1=HalfCar().k1 * k1_factor)
    sc = Scenario(
        bridge=SNR20_BRIDGE, vehicle=true, speed=25.0, approach=50.0, run_out=4.0, snr=20.0, noise_seed=3
    )
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
    return rec


@pytest.mark.parametrize("k1_factor", [1.0, 1.03])
def test_the_calibrated_vehicle_is_used_only_when_the_approach_road_rejects_the_configured_one(
    k1_factor: float,
) -> None:
    """At SNR 20 the true vehicle's fitted factors scatter (C ±2 %) and would move ξ by several per
    cent: the Wald test keeps the configured vehicle then; a 3 % stiffer front axle is rejected by
    it (W in the hundreds) and calibrated."""
    rec = _snr20_crossing(k1_factor)
    opts = IdentificationOptions(lowpass=100.0)
    est = identify_calibrated(rec, HalfCar(), SNR20_BRIDGE, options=opts)
    cal = est.calibration
    if k1_factor == 1.0:
        assert cal.status == "nominal"
        assert "agrees with the configured vehicle" in cal.reason
        assert cal.k1_factor == cal.c1_factor == cal.distance_factor == 1.0
        always = identify_calibrated(
            rec, HalfCar(), SNR20_BRIDGE, options=opts, calibration=CalibrationOptions(significance=0.0)
        )
        assert always.calibration.status == "calibrated"
        assert always.calibration.c1_factor != 1.0
    else:
        assert cal.status == "calibrated"
        assert cal.k1_factor == pytest.approx(k1_factor, abs=0.01)
    assert est.interval[0] <= 0.03 <= est.interval[1]


def test_an_odometry_error_alone_calibrates_the_odometry_and_keeps_the_configured_vehicle() -> None:
    """The odometry's scale and the vehicle are tested apart: odometry reading 1 % short (its
    factor determined to ~0.03 %, W in the thousands) must not bring in the true vehicle's noisy
    refit at SNR 20 (C ±2 %), which a joint test of all the factors did."""
    rec = _snr20_crossing(1.0)
    short = AxleRecord(rec.acceleration, rec.position / 1.01, rec.sampling_rate, rec.t0)
    est = identify_calibrated(short, HalfCar(), SNR20_BRIDGE, options=IdentificationOptions(lowpass=100.0))
    cal = est.calibration
    assert cal.status == "calibrated"
    assert cal.distance_factor == pytest.approx(1.01, abs=1e-3)
    assert "agrees with the configured vehicle" in cal.reason
    assert cal.k1_factor == cal.k2_factor == cal.c1_factor == cal.c2_factor == cal.inertia_factor == 1.0
    assert est.interval[0] <= 0.03 <= est.interval[1]

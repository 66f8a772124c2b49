"""A vehicle that brakes or accelerates over the bridge: simulated sample by sample, identified as
well as at a constant speed (the linear correction generalised to a varying wheel lag)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vbi_core import AxleRecord, Bridge, ConfigError, RoadSpec, Scenario, identify_damping, simulate_crossing
from vbi_core.identification import IdentificationOptions, ProfileInversion, identify_calibrated


def _drive(acceleration: float, *, span: str = "25m", approach: float = 30.0) -> Scenario:
    return Scenario(
        bridge=Bridge.preset(span, damping_ratio=0.03),
        road=RoadSpec(road_class="A", seed=2),
        speed=20.0,
        acceleration=acceleration,
        approach=approach,
    )


def test_positions_and_speeds_follow_constant_acceleration_kinematics() -> None:
    sc = _drive(-2.0)
    cr = simulate_crossing(sc)
    # v² = v_bridge² + 2 a x at every sample, and x(t) is the integral of v(t) (closed forms)
    np.testing.assert_allclose(cr.speed**2, 20.0**2 - 4.0 * cr.position, rtol=1e-12)
    np.testing.assert_allclose(
        np.diff(cr.position) * sc.sampling_rate, 0.5 * (cr.speed[1:] + cr.speed[:-1]), rtol=1e-9
    )
    assert cr.speed[0] == pytest.approx(np.sqrt(400.0 + 4.0 * 30.0), rel=1e-12)
    assert sc.duration <= cr.time[-1] < sc.duration + 1.0 / sc.sampling_rate


@pytest.mark.parametrize("acceleration", [-2.0, 2.0])
def test_braking_or_accelerating_over_the_bridge_is_identified_within_one_percent(
    acceleration: float,
) -> None:
    # honest data: 2x elements and half the time step, decimated to the identifier's rate
    sc = _drive(acceleration)
    fine = sc.replace(
        bridge=dataclasses.replace(sc.bridge, n_elements=40), sampling_rate=2 * sc.sampling_rate
    )
    record, _ = AxleRecord.from_crossing(simulate_crossing(fine), decimate=2, pre_roll=1.0)
    est = identify_damping(record, sc.vehicle, sc.bridge)
    assert est.status == "ok"
    assert est.damping_refined == pytest.approx(0.03, rel=0.01)


def test_the_pipeline_s_low_pass_keeps_an_accelerating_crossing_consistent() -> None:
    # noise-free, a bridge of no preset, +2 m/s² at 20 m/s, the pipeline's 100 Hz low-pass: filtered
    # in time, the two wheels' road content (passed at speeds 0.2 m/s apart) was cut at different
    # wavenumbers and the chain said model_mismatch (misfit 1.83; ξ +0.34 %); filtered along the
    # distance, misfit 0.06, ξ within 0.01 %
    bridge = Bridge(
        span=18.0, youngs_modulus=3.5e10, second_moment=0.8, mass_per_length=26000.0, damping_ratio=0.024
    )
    sc = Scenario(
        bridge=bridge, road=RoadSpec(road_class="A", seed=5), speed=20.0, acceleration=2.0, approach=50.0
    )
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
    est = identify_calibrated(rec, sc.vehicle, sc.bridge, options=IdentificationOptions(lowpass=100.0))
    assert est.status == "ok"
    assert est.calibration.misfit_ratio < 0.5
    assert est.damping_refined == pytest.approx(0.024, rel=1e-3)


def test_the_paper_s_position_correction_fails_when_the_speed_varies(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # the reason for the generalised correction: applied as at constant speed (a linear function
    # of position), the braking drive's estimate is far off
    sc = _drive(-2.0)
    record, _ = AxleRecord.from_crossing(simulate_crossing(sc), pre_roll=1.0)
    # the paper's r_error: the whitened likelihood (second difference of the mismatch) is blind to
    # an error affine in position, which is what this correction error mostly is
    paper = IdentificationOptions(objective="r_error")
    good = identify_damping(record, sc.vehicle, sc.bridge, options=paper)
    no_approach = np.empty(0, dtype=np.intp)
    monkeypatch.setattr(ProfileInversion, "_approach_samples", lambda self: no_approach)
    bad = identify_damping(record, sc.vehicle, sc.bridge, options=paper)
    assert good.damping_refined == pytest.approx(0.03, rel=0.005)
    assert abs(bad.damping_refined - 0.03) > 0.1 * 0.03


def test_an_acceleration_that_would_stop_the_vehicle_is_rejected_by_the_simulation() -> None:
    with pytest.raises(ConfigError, match=r"acceleration -6 m/s\^2 changes the speed too much"):
        simulate_crossing(_drive(-6.0, approach=10.0))


def test_a_braking_drive_that_stops_after_the_bridge_is_rejected_by_the_simulation() -> None:
    # 12 m/s braking at 2 m/s² stops 36 m on: the 35 m bridge plus wheelbase and run-out is longer
    with pytest.raises(ConfigError, match=r"12 m/s at the bridge, 0 m/s at one end"):
        Scenario(bridge=Bridge.preset("35m"), speed=12.0, acceleration=-2.0).check_simulation_size()


def test_linear_correction_of_stacked_records_is_each_record_s_when_braking() -> None:
    """The approach-road least squares of the linear correction, for several records at once."""
    sc = _drive(-2.0, span="15m")
    rec, x0 = AxleRecord.from_crossing(simulate_crossing(sc), approach=20.0)
    inv = ProfileInversion(rec, sc.vehicle, sc.bridge.span, x0)
    assert not inv.steady
    rng = np.random.default_rng(2)
    w_v = inv.w_v + rng.standard_normal((3, *inv.w_v.shape)) * 1e-4
    together = inv.linear_correction(w_v)
    for j in range(3):
        np.testing.assert_allclose(together[j], inv.linear_correction(w_v[j]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        inv.profile_difference(together)[1], inv.profile_difference(together[1]), rtol=0, atol=1e-12
    )

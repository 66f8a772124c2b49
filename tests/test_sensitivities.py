"""Inputs the estimate is sensitive to (issue 14), after calibration: odometry lag and a wrong
bridge entrance are found and corrected, a wrong bridge stiffness is identified with ξ (within the
factors searched) or flagged, not called ok, centimetre odometry noise is smoothed away."""

from __future__ import annotations

import dataclasses
from functools import cache

import numpy as np
import pytest

from vbi_core import AxleRecord, Bridge, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import CalibrationOptions, DampingEstimate, identify_calibrated
from vbi_core.identification.calibration.odometry import noisy_odometry
from vbi_core.models.vehicle import HalfCar

SC = Scenario(
    bridge=Bridge.preset("25m", damping_ratio=0.03),
    road=RoadSpec(seed=1),
    speed=25.0,
    approach=50.0,
    run_out=4.0,
)


@cache
def _record() -> AxleRecord:
    return AxleRecord.from_crossing(simulate_crossing(SC), approach=45.0, run_out=3.5)[0]


def _identify(rec: AxleRecord, bridge: Bridge = SC.bridge) -> DampingEstimate:
    return identify_calibrated(rec, HalfCar(), bridge)


@pytest.mark.parametrize("lag", [0.005, 0.040])
def test_odometry_lagging_the_accelerometers_is_located_and_corrected(lag: float) -> None:
    rec = _record()
    pos = np.interp(rec.time - lag, rec.time, rec.position, left=np.nan)
    ok = np.isfinite(pos)
    first = int(np.flatnonzero(ok)[0])
    lagged = AxleRecord(rec.acceleration[ok], pos[ok], rec.sampling_rate, rec.t0 + first / rec.sampling_rate)
    est = _identify(lagged)
    assert est.status == "ok"
    assert est.damping_refined == pytest.approx(0.03, rel=0.01)
    assert est.calibration.entrance_offset == pytest.approx(-SC.speed * lag, abs=0.02)  # δ = −v τ


def test_a_bridge_entrance_half_a_metre_off_is_located_and_corrected() -> None:
    rec = _record()
    est = _identify(AxleRecord(rec.acceleration, rec.position + 0.5, rec.sampling_rate, rec.t0))
    assert est.status == "ok"
    assert est.damping_refined == pytest.approx(0.03, rel=0.01)
    assert est.calibration.entrance_offset == pytest.approx(0.5, abs=0.02)


def test_a_bridge_model_ten_percent_too_soft_is_identified_with_its_stiffness() -> None:
    est = _identify(_record(), dataclasses.replace(SC.bridge, stiffness_factor=1 / 1.1))
    assert est.status == "ok", est.reason
    assert est.damping_refined == pytest.approx(0.03, rel=0.01)
    assert est.calibration.bridge_stiffness_factor == pytest.approx(1.1, rel=0.002)


def test_a_bridge_model_forty_percent_too_soft_is_flagged_as_a_model_mismatch() -> None:
    """Beyond the EJ factors searched (0.8-1.25): not explained, not ok."""
    est = _identify(_record(), dataclasses.replace(SC.bridge, stiffness_factor=1 / 1.4))
    assert est.status == "model_mismatch"
    assert "do not explain the data" in est.reason


def test_centimetre_odometry_noise_is_smoothed_and_the_estimate_is_right() -> None:
    # issue 14: interpolated as it came, ±1 cm at 100 Hz gave 2.64 % for 3 % and said ok
    noisy = noisy_odometry(_record(), sigma=0.01, rate=100.0, seed=1)
    # the failure the smoothing removes (with the fitted vehicle always used: the Wald test of the
    # calibration alone keeps the configured vehicle here and gives 2.88 %)
    raw = identify_calibrated(
        noisy, HalfCar(), SC.bridge, calibration=CalibrationOptions(odometry_knot_spacing=0, significance=0.0)
    )
    assert abs(raw.damping_refined - 0.03) > 0.1 * 0.03
    est = _identify(noisy)
    assert est.status == "ok"
    assert est.damping_refined == pytest.approx(0.03, rel=0.002)  # measured: +0.01 %


@pytest.mark.parametrize(("rate", "bound"), [(100.0, 0.005), (10.0, 0.02)])
@pytest.mark.parametrize("sigma", [0.01, 0.02])
def test_odometry_noise_never_gives_a_wrong_ok(rate: float, bound: float, sigma: float) -> None:
    """Seeds 1-5, noise-free accelerations: every estimate within ``bound`` (relative) of 3 %,
    each ``ok`` within 0.2 %, most ``ok`` at 100 Hz, the others ``model_mismatch`` (measured over
    seeds 1-10: all within 0.12 % at 100 Hz and 1.2 % at 10 Hz, the ``ok`` ones within 0.03 %;
    interpolated as it came: ``ok`` at up to 36 % off)."""
    results = [
        _identify(noisy_odometry(_record(), sigma=sigma, rate=rate, seed=seed)) for seed in range(1, 6)
    ]
    errors = [abs(e.damping_refined / 0.03 - 1.0) for e in results]
    assert max(errors) <= bound, errors
    assert {e.status for e in results} <= {"ok", "model_mismatch"}
    assert all(err <= 0.002 for err, e in zip(errors, results, strict=True) if e.status == "ok"), errors
    if rate == 100.0:
        assert sum(e.status == "ok" for e in results) >= 3, [e.status for e in results]

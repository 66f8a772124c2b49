"""Inputs the estimate is sensitive to (issue 14), after calibration: odometry lag and a wrong
bridge entrance are found and corrected, a wrong bridge stiffness is identified with ξ (within the
factors searched) or flagged, not called ok."""

from __future__ import annotations

import dataclasses
from functools import cache

import numpy as np
import pytest

from vbi_core import AxleRecord, Bridge, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import DampingEstimate, identify_calibrated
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


@pytest.mark.xfail(
    strict=True,
    reason="issue 14, open: ±1 cm odometry noise at 100 Hz biases the estimate (2.64 % for 3 %) "
    "and it says ok",
)
def test_centimetre_odometry_noise_is_not_called_ok_when_it_biases_the_estimate() -> None:
    rec = _record()
    rng = np.random.default_rng(1)
    step = round(rec.sampling_rate / 100.0)
    t100 = rec.time[::step]
    x100 = np.interp(t100, rec.time, rec.position) + rng.normal(0.0, 0.01, t100.size)
    x100 = np.maximum.accumulate(x100 + np.arange(t100.size) * 1e-9)
    n = step * (t100.size - 1)
    noisy = AxleRecord(rec.acceleration[:n], np.interp(rec.time[:n], t100, x100), rec.sampling_rate, rec.t0)
    est = _identify(noisy)
    assert est.status != "ok" or abs(est.damping_refined - 0.03) <= 0.1 * 0.03

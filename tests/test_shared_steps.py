"""Steps 1-3 shared within one call of the calibrated chain (identification/shared_steps.py):
the same answer as computing them every time, and never another record's motion."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vbi_core import AxleRecord, Bridge, Scenario, simulate_crossing
from vbi_core.identification import identify_calibrated, inversion, likelihood
from vbi_core.identification.inversion import ProfileInversion
from vbi_core.identification.shared_steps import shared, shared_steps
from vbi_core.models.vehicle import HalfCar
from vbi_core.studies.vehicle_form import ISSUE_TRUCK


def _never_shared(key: object, compute: object) -> object:
    return compute()  # type: ignore[operator]


@pytest.mark.parametrize("vehicle", [HalfCar(), ISSUE_TRUCK], ids=["half_car", "half_car_axles"])
def test_the_chain_gives_bit_for_bit_the_answer_of_steps_computed_every_time(
    vehicle: object, monkeypatch: pytest.MonkeyPatch
) -> None:
    bridge = Bridge.preset("15m")
    sc = Scenario(bridge=bridge, vehicle=vehicle, speed=20.0, approach=60.0, run_out=5.0, snr=50.0)  # type: ignore[arg-type]
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=50.0, run_out=4.0)
    once = identify_calibrated(rec, sc.vehicle, bridge)
    monkeypatch.setattr(inversion, "shared", _never_shared)
    monkeypatch.setattr(likelihood, "shared", _never_shared)
    every = identify_calibrated(rec, sc.vehicle, bridge)
    assert once.damping_refined == every.damping_refined
    assert once.interval == every.interval
    assert once.status == every.status
    assert once.calibration is not None
    assert every.calibration is not None
    assert once.calibration.position_offset == every.calibration.position_offset


def test_two_records_of_one_shape_keep_their_own_motion() -> None:
    rng = np.random.default_rng(11)
    n = 4096
    position = np.linspace(-30.0, 20.0, n)
    a = AxleRecord(rng.standard_normal((n, 2)), position, 8192.0)
    b = AxleRecord(rng.standard_normal((n, 2)), position, 8192.0)
    car = HalfCar()
    alone = [ProfileInversion(r, car, 15.0).w_v for r in (a, b)]
    with shared_steps():
        inside = [ProfileInversion(r, car, 15.0).w_v for r in (a, b, a)]
    np.testing.assert_array_equal(inside[0], alone[0])
    np.testing.assert_array_equal(inside[1], alone[1])
    np.testing.assert_array_equal(inside[2], alone[0])
    # a vehicle changed by one field is another key
    stiffer = dataclasses.replace(car, k1=1.1 * car.k1)
    with shared_steps():
        ProfileInversion(a, car, 15.0)
        changed = ProfileInversion(a, stiffer, 15.0).w_v
    np.testing.assert_array_equal(changed, ProfileInversion(a, stiffer, 15.0).w_v)
    assert not np.array_equal(changed, alone[0])


def test_values_are_shared_only_inside_the_block() -> None:
    calls: list[int] = []
    with shared_steps():
        shared("k", lambda: calls.append(1))
        shared("k", lambda: calls.append(1))
        with shared_steps():  # a nested call has its own
            shared("k", lambda: calls.append(1))
    shared("k", lambda: calls.append(1))
    assert len(calls) == 3

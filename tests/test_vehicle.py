"""Half-car against the paper's stated frequencies and loads (Table 1, section 4.8)."""

from __future__ import annotations

import numpy as np
import pytest

from vbi_core import HalfCar


def test_table1_vehicle_has_paper_pitch_and_bounce_frequencies() -> None:
    pitch, bounce = HalfCar.paper().natural_frequencies()
    assert pitch == pytest.approx(2.39, abs=0.005)
    assert bounce == pytest.approx(3.18, abs=0.005)


def test_frequency_matched_vehicle_bounces_at_the_15m_bridge_frequency() -> None:
    pitch, bounce = HalfCar.frequency_matched().natural_frequencies()
    assert pitch == pytest.approx(4.61, abs=0.005)
    assert bounce == pytest.approx(5.66, abs=0.005)


def test_static_axle_loads_match_the_paper_with_g_9_806() -> None:
    p1, p2 = HalfCar.paper().static_axle_loads(9.806)
    assert p1 == pytest.approx(61778.0, abs=1.0)
    assert p2 == pytest.approx(114730.0, abs=1.0)
    assert p1 + p2 == pytest.approx(18000 * 9.806, rel=1e-12)


def test_contact_kinematics_follow_eq3_sign_convention() -> None:
    car = HalfCar.paper()
    # pure pitch θ = 0.01 rad lifts axle 1 by D1 θ and lowers axle 2 by D2 θ
    z = np.array([[0.0, 0.01]]) @ car.contact_matrix.T
    np.testing.assert_allclose(z, [[0.0195, -0.0105]], rtol=1e-12)


def test_static_deflection_under_equal_road_lift_is_rigid_body_translation() -> None:
    car = HalfCar.paper()
    load = car.road_load(np.array([[0.01, 0.01]]), np.zeros((1, 2)))[0]
    q = np.linalg.solve(car.stiffness_matrix, load)
    np.testing.assert_allclose(q, [0.01, 0.0], atol=1e-14)


def test_zero_body_mass_is_rejected_with_its_name() -> None:
    with pytest.raises(ValueError, match=r"vehicle\.body_mass must be in \[10, 1e\+06\] kg"):
        HalfCar(body_mass=0.0)


def test_axle_loads_give_body_mass_and_centre_of_gravity_by_static_balance() -> None:
    from vbi_core import Scenario

    # paper 2.1 inverted: the Table 1 vehicle's printed loads give back its mass and D1, D2
    car = HalfCar.from_axle_loads(61778.0, 114730.0, wheelbase=3.0, gravity=9.806)
    assert car.body_mass == pytest.approx(18000.0, rel=1e-4)
    assert (car.d1, car.d2) == pytest.approx((1.95, 1.05), rel=1e-4)
    # from a config file: the loads come back as the static axle loads, the rest stays
    sc = Scenario.from_dict(
        {
            "vehicle.front_axle_load": 50e3,
            "vehicle.rear_axle_load": 90e3,
            "vehicle.wheelbase": 4.2,
            "vehicle.k1": 1.5e6,
        }
    )
    assert isinstance(sc.vehicle, HalfCar)
    assert sc.vehicle.static_axle_loads(sc.gravity) == pytest.approx((50e3, 90e3), rel=1e-12)
    assert (sc.vehicle.wheelbase, sc.vehicle.k1, sc.vehicle.k2) == pytest.approx((4.2, 1.5e6, 5e6))


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"vehicle.front_axle_load": 5e4}, r"go together \(both > 0 N\)"),
        (
            {"vehicle.front_axle_load": 5e4, "vehicle.rear_axle_load": 5e4, "vehicle.d1": 2.0},
            r"give one or the other",
        ),
        ({"vehicle.front_axle_load": -1.0}, r"vehicle\.front_axle_load must be in \[0, 1e\+07\] N"),
    ],
)
def test_inconsistent_axle_loads_are_refused_with_the_reason(params: dict[str, float], message: str) -> None:
    from vbi_core import ConfigError, Scenario

    with pytest.raises(ConfigError, match=message):
        Scenario.from_dict(params)


def test_wheel_motion_of_stacked_records_is_each_record_s() -> None:
    """Leading axes of ``HalfCar.wheel_motion`` are independent records (the bootstrap's draws)."""
    car = HalfCar()
    rng = np.random.default_rng(5)
    acc = rng.standard_normal((3, 500, 2))
    x0 = np.array([1e-3, -2e-4, 0.01, 0.002])
    both = car.wheel_motion(acc, 1 / 8192, x0, 9.806)
    for j in range(3):
        one = car.wheel_motion(acc[j], 1 / 8192, x0, 9.806)
        for name in ("tyre_force", "contact_force", "body_state", "wheel_displacement"):
            np.testing.assert_allclose(getattr(both, name)[j], getattr(one, name), rtol=1e-13, atol=1e-13)

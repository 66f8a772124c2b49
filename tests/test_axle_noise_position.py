"""Axle sensors under noise: the bridge position (issue 24, noisy data).

With axle masses and sensors on the axles, steps 1-3 pass the accelerometer noise through the
body-on-suspension modes: the unweighted bridge mismatch swings in δ with the noise's narrowband
residue (the search found the wheels 0.4-2.9 m off at SNR 50 with the true vehicle configured).
The search now minimises the likelihood's mismatch (weighted by its noise's spectrum).
"""

from __future__ import annotations

from vbi_core import AxleRecord, Bridge, HalfCarAxles, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification.calibration.chain import identify_calibrated
from vbi_core.identification.calibration.options import CalibrationOptions

#: A bridge of no preset (f1 ≈ 3.9 Hz), ξ 2.4 %.
BRIDGE = Bridge(
    span=27.0, youngs_modulus=3.3e10, second_moment=2.2, mass_per_length=19000.0, damping_ratio=0.024
)


def _noisy(speed: float, road: int, noise: int) -> tuple[AxleRecord, HalfCarAxles]:
    truck = HalfCarAxles.two_axle_truck()
    sc = Scenario(
        bridge=BRIDGE, vehicle=truck, road=RoadSpec(road_class="A", seed=road), speed=speed,
        approach=60.0, run_out=5.0, snr=50.0, noise_seed=noise,
    )  # fmt: skip
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=50.0, run_out=4.0)
    return rec, truck


def test_axle_sensors_under_noise_find_the_bridge_by_the_noise_weighted_mismatch() -> None:
    # the true vehicle configured, the entrance where configured, 24 m/s: the unweighted search
    # found the wheels 0.84 m off (ξ 5.8 % for 2.4 %), the noise-weighted one 0.14 m
    rec, truck = _noisy(24.0, 9, 35)
    est = identify_calibrated(rec, truck, BRIDGE, calibration=CalibrationOptions(calibrate=False))
    assert abs(est.calibration.position_offset) < 0.4

"""Data and configurations a hostile tester met with its own simulator and bags (session 36): a
smooth approach road, a defect inside the identification of one crossing, an accelerating
drive's configuration, stamps with a driver's jitter, and a record without noise."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from corpus.bags import write_bag

from vbi_core import AxleRecord, Bridge, IdentificationOptions, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification.calibration.chain import identify_calibrated
from vbi_core.io.checks import sample_problems
from vbi_core.io.drive import DriveMessages
from vbi_core.models.vehicle_axles import HalfCarAxles
from vbi_core.pipeline import offline
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_bag


def test_a_smooth_approach_road_leaves_the_vehicle_as_configured_and_is_identified() -> None:
    """Nothing on the road excites the tyres: their calibrated stiffness has a standard error of
    5e4 in ln(factor). The calibration's share stepped ln(factor) by that and overflowed
    (OverflowError, a traceback and no JSON); the step is now at most 0.5."""
    sc = Scenario(
        bridge=Bridge.preset("25m", damping_ratio=0.02),
        vehicle=HalfCarAxles.two_axle_truck(),
        road=RoadSpec(kind="smooth"),
        speed=18.0,
        approach=60.0,
        run_out=5.0,
    )
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=50.0, run_out=4.0)
    est = identify_calibrated(rec, sc.vehicle, sc.bridge)
    assert est.status == "ok"
    assert est.damping_refined == pytest.approx(0.02, rel=0.01)  # measured: 2.0001 %


def test_a_defect_inside_one_crossing_s_identification_rejects_that_crossing_only(
    tmp_path: Path, cfg: PipelineConfig, drive: DriveMessages, monkeypatch: pytest.MonkeyPatch
) -> None:
    bag = write_bag(tmp_path / "bag", [drive], cfg)
    good = identify_bag(bag, cfg)
    assert [e.status for _, e in good] == ["ok"]

    def overflow(*args: object, **kwargs: object) -> None:
        raise OverflowError("math range error")

    monkeypatch.setattr(offline, "identify_calibrated", overflow)
    results = identify_bag(bag, cfg)
    assert [e.status for _, e in results] == ["rejected"]
    assert "the identification failed (OverflowError: math range error)" in results[0][1].reason


@pytest.mark.parametrize("sigma_us", [0.0, 10.0, 20.0, 30.0])
def test_stamps_with_a_driver_s_jitter_show_the_configured_rate_and_no_gaps(sigma_us: float) -> None:
    """Stamps taken by the driver (the sample's arrival) scatter about the sample clock: σ 12 µs
    gave 4 false gaps, 20 µs "stamps show 8265.7 Hz" (the mean of the steps under 1.5× the median
    is biased); a real gap is still counted."""
    fs, n = 8192.0, 40_000
    rng = np.random.default_rng(3)
    clock = 1_800_000_000_000_000_000 + np.round(np.arange(n) * 1e9 / fs).astype(np.int64)
    stamps = np.sort(clock + np.round(rng.normal(0.0, sigma_us * 1e3, n)).astype(np.int64))
    assert sample_problems("front", stamps, fs, n) == []
    gapped = np.delete(stamps, np.arange(20_000, 20_003))  # three samples lost
    assert sample_problems("front", gapped, fs, n) == [
        "3 front-axle sample(s) missing in 1 gap(s)",
        f"front axle: {n - 3} samples, expected {n}",
    ]
    slow = clock[0] + np.round((clock - clock[0]) * 1.002 + rng.normal(0.0, sigma_us * 1e3, n)).astype(
        np.int64
    )
    assert sample_problems("front", np.sort(slow), fs, n)[0].startswith("front-axle Imu stamps show 817")


def test_a_record_without_noise_is_not_low_passed_and_a_noisy_one_is() -> None:
    """Filtered at 100 Hz, a noise-free 12 m crossing at 30 m/s of a hostile tester's 4-DOF truck
    was model_mismatch (misfit 5.9; 0.11 unfiltered): a record whose σ̂ is below 3e-5 of its rms
    (noise-free synthetic data: 1e-6-1e-5; SNR 10⁴: 1e-4) has nothing to cut."""
    bridge = Bridge.preset("15m", damping_ratio=0.03)
    out = {}
    for snr in (0.0, 1000.0):
        sc = Scenario(bridge=bridge, speed=30.0, snr=snr, approach=50.0, run_out=4.0)
        rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
        out[snr] = [
            identify_calibrated(rec, sc.vehicle, bridge, options=IdentificationOptions(lowpass=lp))
            for lp in (0.0, 100.0)
        ]
    clean, noisy = out[0.0], out[1000.0]
    assert clean[1].damping_refined == clean[0].damping_refined  # not filtered: the same bits
    assert clean[1].interval == clean[0].interval
    assert noisy[1].damping_refined != noisy[0].damping_refined  # filtered
    assert noisy[1].damping_refined == pytest.approx(0.03, rel=0.02)


def test_an_uncalibrated_crossing_keeps_the_road_its_vehicle_needs_to_settle(tmp_path: Path) -> None:
    """``pre_roll`` (0.25 s) is what the suspension of a body-sensor truck of C/K = 0.025 s needs
    to settle (10 time constants): its uncalibrated crossings were rejected, "the record must start
    at least 5 m before the bridge … it starts at -5 m" (a hostile tester's bag with 100 m before
    the bridge). The record analysed now starts the settling time and 0.1 s before the entrance."""
    from vbi_core.io.bag_writer import write_drive_bag
    from vbi_core.io.drive import drive_messages

    truck = {
        "vehicle.model": "half_car_axles", "vehicle.body_mass": 16500.0, "vehicle.pitch_inertia": 85000.0,
        "vehicle.d1": 2.6, "vehicle.d2": 1.4, "vehicle.k1": 4e5, "vehicle.k2": 1e6, "vehicle.c1": 1e4,
        "vehicle.c2": 2e4, "vehicle.axle_mass1": 800.0, "vehicle.axle_mass2": 1200.0,
        "vehicle.kt1": 1.75e6, "vehicle.kt2": 3.5e6, "vehicle.sensors": "body",
    }  # fmt: skip
    cfg = PipelineConfig.from_file(
        None, {**truck, "bridge.preset": "25m", "speed": 20.0, "approach": 60.0, "calibrate": False}
    )
    assert cfg.scenario.vehicle.settling_time == pytest.approx(cfg.pre_roll)
    assert cfg.analysed_pre_roll == pytest.approx(cfg.pre_roll + 0.1)
    d = drive_messages(simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start)
    write_drive_bag(tmp_path / "bag", [d], namespace=cfg.namespace, storage=cfg.storage)
    ((c, est),) = identify_bag(tmp_path / "bag", cfg)
    assert est.status != "rejected", est.reason
    assert est.damping_refined == pytest.approx(0.03, rel=0.01)
    assert c.record is not None
    assert c.record.position[0] < -cfg.analysed_pre_roll * 20.0 + 0.01

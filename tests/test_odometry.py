"""A smooth x(t) from noisy odometry (issue 14): exact for a constant speed or acceleration,
centimetre noise averaged away, the odometry samples behind linearly interpolated positions
recovered, and the assembler's positions at the Imu stamps from the raw messages."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.interpolate
from corpus.bags import _odom

from vbi_core import AxleRecord, ConfigError, simulate_crossing
from vbi_core.identification.calibration import odometry
from vbi_core.identification.calibration.odometry import odometry_nodes, smooth_positions, smooth_record
from vbi_core.io.drive import DriveMessages
from vbi_core.io.messages import decode_imu, decode_odometry
from vbi_core.pipeline.config import PipelineConfig

FS = 8192.0
T = np.arange(0.0, 3.0, 1.0 / FS)


@pytest.mark.parametrize("acceleration", [0.0, -2.0, 2.0])
def test_a_constant_speed_or_acceleration_is_reproduced_exactly(acceleration: float) -> None:
    x = 20.0 * T + 0.5 * acceleration * T**2 - 45.0
    t_odom = T[::82]  # 100 Hz
    for t, xs in ((t_odom, x[::82]), (T, x)):
        smooth = smooth_positions(t, xs, T)
        assert smooth is not None
        assert float(np.max(np.abs(smooth - x))) <= 1e-9


def test_a_braking_crossing_record_is_unchanged(cfg: PipelineConfig) -> None:
    sc = cfg.scenario.replace(acceleration=-2.0)
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), pre_roll=1.0)
    np.testing.assert_allclose(smooth_record(rec).position, rec.position, rtol=0, atol=1e-9)


@pytest.mark.parametrize(("rate", "position_factor"), [(100.0, 0.3), (10.0, 0.8)])
def test_centimetre_noise_on_a_varying_speed_is_averaged(rate: float, position_factor: float) -> None:
    # 20 ± 0.31 m/s: acceleration up to 1 m/s², jerk up to 3.1 m/s³
    x = 20.0 * T - 0.1 * np.cos(np.pi * T)
    step = round(FS / rate)
    t_odom = T[::step]
    x_odom = x[::step] + np.random.default_rng(1).normal(0.0, 0.01, t_odom.size)
    linear = np.interp(T, t_odom, x_odom)
    smooth = smooth_positions(t_odom, x_odom, T)
    assert smooth is not None
    # measured (seeds 1-3): position rms 0.18× (100 Hz), 0.4-0.7× (10 Hz) the interpolation's;
    # speed error 0.015 m/s (1.7 m/s interpolated) at 100 Hz, 0.015-0.043 m/s (0.33) at 10 Hz
    assert np.std(smooth - x) < position_factor * np.std(linear - x)
    speed_error = np.std(np.gradient(smooth - x, T))
    assert speed_error < 0.05
    assert speed_error < 0.2 * np.std(np.gradient(linear - x, T))


def test_the_odometry_samples_behind_interpolated_positions_are_recovered() -> None:
    rng = np.random.default_rng(2)
    t_odom = np.arange(0.003, 2.9, 0.01)  # between the Imu samples
    x_odom = 20.0 * t_odom + rng.normal(0.0, 0.01, t_odom.size)
    x_odom = np.maximum.accumulate(x_odom)
    sel = (t_odom[0] <= T) & (t_odom[-1] >= T)
    tn, xn = odometry_nodes(T[sel], np.interp(T[sel], t_odom, x_odom))
    assert tn.size == t_odom.size  # the interior samples, the record's first and last
    np.testing.assert_allclose(tn[1:-1], t_odom[1:-1], atol=1e-9)
    np.testing.assert_allclose(xn[1:-1], x_odom[1:-1], atol=1e-9)
    smooth = 20.0 * T[sel] + 0.1 * T[sel]  # not piecewise linear: as it is
    assert odometry_nodes(T[sel], smooth)[0].size == smooth.size


def test_smoothing_off_or_impossible_keeps_the_positions() -> None:
    x = 20.0 * T
    assert smooth_positions(T, x, T, knot_spacing=0.0) is None
    assert smooth_positions(T[:5], x[:5], T[:5]) is None  # too few samples
    stop = np.minimum(x, 30.0) + 1e-9 * np.arange(T.size)  # the vehicle stops
    assert smooth_positions(T[::82], stop[::82], T) is None
    rec = AxleRecord(np.zeros((T.size, 2)), x, FS)
    assert smooth_record(rec, knot_spacing=0.0) is rec
    with pytest.raises(ConfigError, match="knot_spacing"):
        smooth_positions(T, x, T, knot_spacing=-1.0)


def test_the_assembler_places_the_imu_samples_on_the_smoothed_odometry(
    cfg: PipelineConfig, drive: DriveMessages
) -> None:
    noisy = _odom(drive, lambda st, x: x.__iadd__(np.random.default_rng(3).normal(0.0, 0.01, x.size)))
    st, x_true, _ = decode_odometry(drive.odom)
    rms = {}
    for h in (0.0, 0.05):
        asm = dataclasses.replace(cfg, odometry_knot_spacing=h).assembler()
        for axle, msgs in ((0, drive.front), (1, drive.rear)):
            asm.add_imu(axle, *decode_imu(msgs))
        asm.add_odometry(*decode_odometry(noisy.odom))
        (crossing,) = asm.poll() + asm.finish()
        assert crossing.complete, crossing.problems
        rec = crossing.record
        assert rec is not None
        truth = np.interp(rec.time * 1e9, st.astype(float), x_true) - cfg.bridge_start
        rms[h] = float(np.std(rec.position - truth))
    assert rms[0.05] < 0.2 * rms[0.0], rms  # measured: 0.8 mm against 8.3 mm


def _pspline_system(
    t: np.ndarray, x: np.ndarray, knot_spacing: float
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """BᵀB, Bᵀx, xᵀx and the third-difference penalty of a cubic P-spline (Eilers & Marx 1996)."""
    n_int = int(np.ceil((t[-1] - t[0]) / knot_spacing))
    step = (t[-1] - t[0]) / n_int
    knots = t[0] + step * np.arange(-3, n_int + 4)
    basis = scipy.interpolate.BSpline.design_matrix(t, knots, 3, extrapolate=True)
    d3 = np.diff(np.eye(n_int + 3), 3, axis=0)
    return (basis.T @ basis).toarray(), basis.T @ x, float(x @ x), d3.T @ d3 / step**5


@pytest.mark.parametrize("sigma", [1e-4, 1e-3, 1e-2])
@pytest.mark.parametrize("rate", [50.0, 100.0])
def test_gcv_over_all_smoothings_at_once_equals_solving_each(sigma: float, rate: float) -> None:
    rng = np.random.default_rng(int(rate + 1e4 * sigma))
    t = np.arange(0.0, 4.0, 1.0 / rate)
    x = 0.3 * np.sin(1.7 * t) + 0.05 * np.cos(5.0 * t) + rng.normal(0.0, sigma, t.size)
    system = _pspline_system(t, x, 0.05)
    fast = odometry._gcv_coefficients(*system, t.size)
    direct = odometry._gcv_coefficients_direct(*system, t.size)
    assert fast is not None
    assert direct is not None
    np.testing.assert_allclose(fast, direct, rtol=0, atol=1e-6 * float(np.max(np.abs(direct))))


def test_gcv_on_an_ill_conditioned_spline_solves_each_smoothing() -> None:
    t = np.arange(0.0, 2.0, 0.01)  # one sample per knot interval: BᵀB all but singular
    x = np.sin(t) + np.random.default_rng(3).normal(0.0, 1e-3, t.size)
    system = _pspline_system(t, x, 0.01)
    fast = odometry._gcv_coefficients(*system, t.size)
    direct = odometry._gcv_coefficients_direct(*system, t.size)
    assert fast is not None
    assert direct is not None
    np.testing.assert_array_equal(fast, direct)

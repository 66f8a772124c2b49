"""Measurement model: SNR noise statistics and the zero-phase 100 Hz low-pass."""

from __future__ import annotations

import numpy as np
import pytest

from vbi_core import add_noise, lowpass
from vbi_core.models.measurement import lowpass_along


def test_noise_has_std_of_signal_over_snr_per_channel() -> None:
    t = np.arange(200_000) / 8192
    sig = np.stack([np.sin(2 * np.pi * 3 * t), 5 * np.cos(2 * np.pi * 7 * t)], axis=1)
    noisy, sigma = add_noise(sig, 20.0, seed=1)
    np.testing.assert_allclose(sigma, sig.std(axis=0) / 20.0, rtol=1e-12)
    err = noisy - sig
    np.testing.assert_allclose(err.std(axis=0), sigma, rtol=0.01)
    for ch in range(2):
        assert abs(err[:, ch].mean()) < 4 * sigma[ch] / np.sqrt(t.size)


def test_noise_is_reproducible_from_its_seed() -> None:
    sig = np.sin(np.arange(1000) * 0.1)
    a, _ = add_noise(sig, 20.0, seed=5)
    b, _ = add_noise(sig, 20.0, seed=5)
    np.testing.assert_array_equal(a, b)


def test_lowpass_keeps_low_frequencies_without_phase_shift_and_removes_high() -> None:
    fs = 8192.0
    t = np.arange(2**15) / fs
    low = np.sin(2 * np.pi * 10 * t)
    high = np.sin(2 * np.pi * 800 * t)
    out = lowpass(low + high, fs, 100.0)
    mid = slice(2000, -2000)
    np.testing.assert_allclose(out[mid], low[mid], atol=1e-3)


def test_lowpass_is_minus_6_db_at_cutoff_after_two_passes() -> None:
    fs = 8192.0
    t = np.arange(2**15) / fs
    out = lowpass(np.sin(2 * np.pi * 100 * t), fs, 100.0)
    assert np.abs(out[4000:-4000]).max() == pytest.approx(0.5, abs=0.01)  # |H|² of Butterworth at fc


def test_lowpass_rejects_cutoff_above_nyquist() -> None:
    with pytest.raises(ValueError, match=r"cutoff must be < fs/2 = 50 Hz"):
        lowpass(np.zeros(100), 100.0, 60.0)


def _amplitude(signal: np.ndarray, phase: np.ndarray) -> float:
    """Least-squares amplitude of ``sin(phase)`` and ``cos(phase)`` in ``signal``."""
    basis = np.stack([np.sin(phase), np.cos(phase)], axis=1)
    coef = np.linalg.lstsq(basis, signal, rcond=None)[0]
    return float(np.hypot(*coef))


def test_lowpass_along_the_distance_cuts_a_road_wavenumber_alike_at_every_speed() -> None:
    # accelerating from 10 to 20 m/s in 1 s: a road wave at the distance cut-off k_c = f_c / v̄
    # keeps the two passes' |H|² = 1/2 where the vehicle is slow and where it is fast (closed
    # form of the order-4 Butterworth, twice); filtered in time the same wave is at ~0.8 f_c in
    # the slow window (|H|² ≈ 0.86) and ~1.2 f_c in the fast one (≈ 0.2)
    fs, fc = 8192.0, 100.0
    t = np.arange(int(fs)) / fs
    x = 10.0 * t + 5.0 * t**2
    k = fc / (x[-1] / t[-1])  # cycles per metre
    phase = 2.0 * np.pi * k * x
    road = np.stack([np.sin(phase), np.sin(phase)], axis=1)
    slow, fast = slice(1000, 2500), slice(5700, 7200)
    along = lowpass_along(road, x, fs, fc)
    timed = lowpass(road, fs, fc)
    for part in (slow, fast):
        assert _amplitude(along[part, 0], phase[part]) == pytest.approx(0.5, abs=0.02)
    assert _amplitude(timed[slow, 0], phase[slow]) > 0.75
    assert _amplitude(timed[fast, 0], phase[fast]) < 0.3


def test_lowpass_along_is_the_time_filter_at_a_constant_speed() -> None:
    rng = np.random.default_rng(4)
    signal = rng.standard_normal((4096, 2))
    x = 3.0 + 17.0 * np.arange(4096) / 8192.0
    np.testing.assert_array_equal(lowpass_along(signal, x, 8192.0, 100.0), lowpass(signal, 8192.0, 100.0))

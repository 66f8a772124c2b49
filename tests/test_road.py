"""Road profiles: ISO 8608 PSD level and slope, pothole geometry, footprint filter, files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from vbi_core import DataError, RoadProfile, iso8608_profile, iso8608_psd, load_profile, pothole
from vbi_core.models.road import ISO8608_CLASSES


@pytest.mark.parametrize("road_class", ["A", "C"])
def test_ensemble_psd_has_iso8608_level_and_slope(road_class: str) -> None:
    psds = []
    for seed in range(16):
        prof = iso8608_profile(road_class, 0.0, 400.0, seed=seed)
        freq, pxx = scipy.signal.welch(prof.elevation, fs=1.0 / prof.dx, nperseg=2**14)
        psds.append(pxx)
    mean = np.mean(psds, axis=0)
    band = (freq >= 0.05) & (freq <= 3.0)
    slope = np.polyfit(np.log(freq[band]), np.log(mean[band]), 1)[0]
    assert slope == pytest.approx(-2.0, abs=0.05)
    level = np.exp(np.mean(np.log(mean[band] / iso8608_psd(freq[band], road_class))))
    assert level == pytest.approx(1.0, abs=0.1)  # G_d(n0) = 16e-6 · 4^k m³


def test_class_values_are_the_geometric_means() -> None:
    assert ISO8608_CLASSES["A"] == pytest.approx(16e-6)
    assert ISO8608_CLASSES["B"] == pytest.approx(64e-6)
    assert ISO8608_CLASSES["C"] == pytest.approx(256e-6)
    assert ISO8608_CLASSES["H"] == pytest.approx(16e-6 * 4**7)


def test_same_seed_same_profile_other_seed_other_profile() -> None:
    a = iso8608_profile("A", -500.0, 1500.0, seed=7)
    b = iso8608_profile("A", -500.0, 1500.0, seed=7)
    c = iso8608_profile("A", -500.0, 1500.0, seed=8)
    np.testing.assert_array_equal(a.elevation, b.elevation)
    assert abs(np.corrcoef(a.elevation, c.elevation)[0, 1]) < 0.3


def test_band_limits_remove_content_outside_the_band() -> None:
    prof = iso8608_profile("C", 0.0, 2000.0, seed=1, n_min=0.5, n_max=1.0)
    spec = np.abs(np.fft.rfft(prof.elevation[: 2**18])) ** 2
    freq = np.fft.rfftfreq(2**18, prof.dx)
    outside = (freq < 0.4) | (freq > 1.1)
    assert spec[outside].sum() < 1e-3 * spec.sum()


def test_pothole_has_the_paper_geometry() -> None:
    prof = pothole(-5.0, 5.0, end=-0.5, dx=0.001)
    x = prof.x
    np.testing.assert_allclose(
        prof(np.array([-0.8, -0.75, -0.7, -0.65, -0.6, -0.55, -0.5])),
        [0.0, -0.01, -0.02, -0.02, -0.02, -0.01, 0.0],
        atol=1e-12,
    )
    assert prof.elevation.min() == pytest.approx(-0.02)
    assert not prof.elevation[(x < -0.8) | (x > -0.5)].any()


def test_footprint_filter_attenuates_a_cosine_by_the_boxcar_sinc() -> None:
    dx, b = 0.001, 0.24
    x = np.arange(0, 50, dx)
    for n_cyc in (1.0, 3.0):
        prof = RoadProfile(0.0, dx, np.cos(2 * np.pi * n_cyc * x))
        filt = prof.with_footprint(b)
        n_avg = 2 * round(b / (2 * dx)) + 1
        gain = np.sinc(n_cyc * n_avg * dx) / np.sinc(n_cyc * dx)  # discrete boxcar of n_avg samples
        mid = slice(1000, -1000)
        np.testing.assert_allclose(filt.elevation[mid], gain * prof.elevation[mid], atol=1e-9)


def test_profile_slope_is_the_derivative() -> None:
    dx = 0.002
    x = np.arange(0, 10, dx)
    prof = RoadProfile(0.0, dx, 0.01 * np.sin(2 * np.pi * 0.5 * x))
    xq = np.array([1.2345, 4.321])
    np.testing.assert_allclose(prof.slope(xq), 0.01 * np.pi * np.cos(np.pi * xq), rtol=1e-4)


def test_measured_profile_file_loads_and_resamples(tmp_path: Path) -> None:
    f = tmp_path / "profile.csv"
    f.write_text("# distance, elevation\n-10, 0.0\n0, 0.01\n10, 0.0\n")
    prof = load_profile(f, dx=0.5)
    assert prof.x0 == -10.0
    assert prof(np.array([-5.0, 0.0, 5.0])) == pytest.approx([0.005, 0.01, 0.005])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("0, 0\n1, nan\n2, 0\n", "row 2 holds NaN or inf"),
        ("0, 0\n2, 0\n1, 0\n", r"strictly increasing \(row 3: 1 m after 2 m\)"),
        ("0, 0\n1, 0, 5\n", "expected 2 columns"),
        ("0, 0\n1, abc\n", "not a number"),
        ("0, 0\n", "at least 2 rows"),
    ],
)
def test_bad_profile_file_is_rejected_with_the_reason(tmp_path: Path, text: str, message: str) -> None:
    f = tmp_path / "bad.txt"
    f.write_text(text)
    with pytest.raises(DataError, match=message):
        load_profile(f)


def test_missing_profile_file_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="cannot read road profile file"):
        load_profile(tmp_path / "nope.csv")


def test_unknown_road_class_lists_the_classes() -> None:
    with pytest.raises(ValueError, match="must be one of A, B, C, D, E, F, G, H"):
        iso8608_profile("Z", 0.0, 10.0, seed=1)

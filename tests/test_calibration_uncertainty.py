"""The calibration's uncertainty in ξ's interval (issue 12 on the default, calibrated chain)."""

from __future__ import annotations

import dataclasses
import functools
import math
from functools import cache
from typing import Any

import numpy as np
import pytest
import scipy.signal
import scipy.stats

from vbi_core import AxleRecord, Bridge, IdentificationOptions, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import identify_calibrated
from vbi_core.identification.calibration.uncertainty import (
    hac_covariance,
    hac_dof,
    wald_critical,
    wald_statistic,
)
from vbi_core.models.vehicle import HalfCar


@pytest.mark.parametrize("band", ["broad", "narrow"])
def test_the_sandwich_covariance_matches_the_scatter_of_least_squares_under_correlated_noise(
    band: str,
) -> None:
    """AR(1) residuals (φ = 0.95) and sensitivities broadband (as the calibration's, low-passed)
    or in a few frequency bins (where the fit depletes the residual, corrected by the leverage):
    the plain s²(JᵀJ)⁻¹ is several times too small; the sandwich from one residual, averaged
    over draws, matches the Monte-Carlo covariance of the coefficients."""
    rng = np.random.default_rng(7)
    n, phi = 4096, 0.95
    if band == "broad":
        sos = scipy.signal.butter(4, 0.05, output="sos")
        jac = scipy.signal.sosfiltfilt(sos, rng.standard_normal((n, 3)), axis=0)
    else:
        t = np.linspace(0.0, 1.0, n)
        jac = np.stack([np.sin(2 * np.pi * 3 * t), np.cos(2 * np.pi * 5 * t), t - 0.5], axis=1)
    coefs, hac, plain = [], [], []
    for _ in range(300):
        e = scipy.signal.lfilter([1.0], [1.0, -phi], rng.standard_normal(n))
        beta, *_ = np.linalg.lstsq(jac, e, rcond=None)
        r = e - jac @ beta
        coefs.append(beta)
        hac.append(hac_covariance(jac, r))
        plain.append(np.var(r) * np.linalg.inv(jac.T @ jac))
    empirical = np.cov(np.array(coefs).T)
    # 300 draws: the empirical variances are ±8 % (1 sd)
    np.testing.assert_allclose(np.diag(np.mean(hac, axis=0)), np.diag(empirical), rtol=0.2)
    assert np.all(np.diag(np.mean(plain, axis=0)) < np.diag(empirical) / 4)


@pytest.mark.parametrize("band", ["broad", "narrow"])
def test_the_wald_statistic_follows_hotellings_law_with_the_hac_degrees_of_freedom(band: str) -> None:
    """Under the null (β = 0) with AR(1) residuals, W of the HAC covariance is Hotelling's T² with
    Satterthwaite's ν (a few tens when the sensitivities lie in a few bins): its mean is
    k ν/(ν − k − 1), and the test at wald_critical rejects at its level, where χ²_k rejects
    far more often when ν is small."""
    rng = np.random.default_rng(11)
    n, phi, k, level = 4096, 0.95, 3, 0.1
    if band == "broad":
        sos = scipy.signal.butter(4, 0.05, output="sos")
        jac = scipy.signal.sosfiltfilt(sos, rng.standard_normal((n, k)), axis=0)
    else:
        t = np.linspace(0.0, 1.0, n)
        jac = np.stack([np.sin(2 * np.pi * 3 * t), np.cos(2 * np.pi * 5 * t), t - 0.5], axis=1)
    stats, dofs = [], []
    for _ in range(400):
        e = scipy.signal.lfilter([1.0], [1.0, -phi], rng.standard_normal(n))
        beta, *_ = np.linalg.lstsq(jac, e, rcond=None)
        r = e - jac @ beta
        cov = hac_covariance(jac, r)
        stats.append(wald_statistic(beta, cov))
        dofs.append(hac_dof(jac, r, np.linalg.solve(cov, beta)))
    w, nu = np.array(stats), np.array(dofs)
    assert np.all((nu > k) & (nu < n))
    # the T² mean has a heavy tail at ν ≈ 15: ±12 % between seeds of 400 draws
    np.testing.assert_allclose(np.mean(w), np.mean(k * nu / (nu - k - 1)), rtol=0.2)
    rejected = np.mean([wi > wald_critical(k, v, level) for wi, v in zip(w, nu, strict=True)])
    band_ = 3.0 * np.sqrt(level * (1 - level) / w.size)  # 3 binomial sd: ±0.045
    assert abs(rejected - level) < band_
    chi2 = np.mean(w > scipy.stats.chi2.isf(level, k))
    if band == "narrow":
        assert np.median(nu) < 40
        assert chi2 > level + band_
    assert wald_critical(k, float("nan"), level) == pytest.approx(scipy.stats.chi2.isf(level, k), rel=1e-12)
    assert wald_critical(k, k - 1.0, level) == np.inf


@cache
def _crossing(speed: float) -> tuple[AxleRecord, np.ndarray]:
    sc = Scenario(
        bridge=Bridge.preset("35m", damping_ratio=0.03),
        road=RoadSpec(road_class="A", seed=1),
        speed=speed,
        approach=50.0,
        run_out=4.0,
    )
    fine = sc.replace(
        bridge=dataclasses.replace(sc.bridge, n_elements=2 * sc.bridge.n_elements), sampling_rate=2 * 8192.0
    )
    cr = simulate_crossing(fine)
    rec, _ = AxleRecord.from_crossing(cr, approach=45.0, run_out=3.5, decimate=2)
    return rec, np.std(cr.acceleration[cr.window][::2], axis=0) / 20.0


def test_the_calibrated_interval_covers_the_truth_at_snr_20() -> None:
    """35 m, SNR 20, honest data: without the calibration's uncertainty the likelihood's interval
    covered 3 % in 14 of 30 such runs (measured); with it, about 90 %."""
    covered = n = 0
    for speed in (15.0, 25.0):
        rec, sigma = _crossing(speed)
        for seed in range(6):
            acc = (
                rec.acceleration
                + np.random.default_rng(500 + seed).standard_normal(rec.acceleration.shape) * sigma
            )
            est = identify_calibrated(
                dataclasses.replace(rec, acceleration=acc),
                HalfCar(),
                Bridge.preset("35m", damping_ratio=0.03),
                options=IdentificationOptions(lowpass=100.0),
            )
            covered += est.interval[0] <= 0.03 <= est.interval[1]
            n += 1
    # a 99.9 % binomial band around 90 % of 12 runs: 7 or more; 47 % coverage gives ≤ 7 in 69 %
    assert covered >= scipy.stats.binom.ppf(0.001, n, 0.9), covered


def test_noise_free_crossings_keep_a_narrow_ok_interval() -> None:
    rec, _ = _crossing(25.0)
    est = identify_calibrated(rec, HalfCar(), Bridge.preset("35m", damping_ratio=0.03))
    assert est.status == "ok"
    assert est.damping_refined == pytest.approx(0.03, rel=1e-3)
    assert est.interval[1] - est.interval[0] < 0.01 * 0.03


def test_a_configured_vehicle_the_approach_road_keeps_adds_the_square_of_the_shift_its_fit_would_make(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Kept by the Wald test, the configured vehicle's share of ξ's variance is ``(gᵀ p̂)²``, a
    quadratic form in the fitted log-factors ``p̂`` (zero when the fit found the configured
    factors), not ``gᵀ C g`` whatever the fit found (docs/intervals.md: 97.9-98.6 % coverage of a
    90 % interval for a right vehicle before, 95.1-96.5 % after)."""
    from vbi_core.identification.calibration import chain, uncertainty

    calls: list[tuple[tuple[Any, ...], dict[str, Any], float]] = []
    original = uncertainty.calibration_variance

    def spy(*args: Any, **kwargs: Any) -> float:
        value = original(*args, **kwargs)
        calls.append((args, kwargs, value))
        return value

    monkeypatch.setattr(chain, "calibration_variance", spy)
    rec, sigma = _crossing(25.0)
    acc = rec.acceleration + np.random.default_rng(900).standard_normal(rec.acceleration.shape) * sigma
    est = identify_calibrated(
        dataclasses.replace(rec, acceleration=acc), HalfCar(), Bridge.preset("35m", damping_ratio=0.03)
    )
    assert "agrees with the configured vehicle" in est.calibration.reason
    args, kwargs, value = calls[-1]
    p = np.asarray(kwargs["kept"])
    assert p.shape == (len(args[3]),)
    assert np.all(p != 0.0)
    assert value > 0.0
    again = functools.partial(original, *args, position=kwargs["position"])
    assert again(kept=2.0 * p) == pytest.approx(4.0 * value, rel=1e-9)
    assert again(kept=0.0 * p) == 0.0
    assert again(kept=None) != pytest.approx(value, rel=1e-3)  # the fit's covariance: another share


def test_a_trial_vehicle_that_settles_slower_than_the_bridge_window_gets_the_whole_record(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The calibration's share steps each factor by its standard error (up to e^0.5): a damper
    C × 1.65 settles later than the bridge window (the configured vehicle's settling time + 0.1 s
    before the entrance) allows. That rejected a whole crossing, "the record must start at least
    20.4 m before the bridge" of a bag with 100 m (a hostile tester's body-sensor truck, C/K =
    0.025 s, at SNR 50); the share is now taken on the whole record."""
    from vbi_core.identification.calibration import chain, uncertainty
    from vbi_core.models.vehicle_axles import HalfCarAxles

    calls: list[tuple[tuple[Any, ...], dict[str, Any]]] = []
    original = uncertainty.calibration_variance

    def spy(*args: Any, **kwargs: Any) -> float:
        calls.append((args, kwargs))
        return original(*args, **kwargs)

    monkeypatch.setattr(chain, "calibration_variance", spy)
    car = HalfCarAxles(
        body_mass=16500.0, pitch_inertia=85000.0, d1=2.6, d2=1.4, k1=4e5, k2=1e6, c1=1e4, c2=2e4,
        axle_mass1=800.0, axle_mass2=1200.0, kt1=1.75e6, kt2=3.5e6, sensors="body",
    )  # fmt: skip
    bridge = Bridge.preset("35m", damping_ratio=0.01)
    sc = Scenario(bridge=bridge, vehicle=car, speed=20.0, approach=60.0, run_out=5.0, snr=50.0, noise_seed=1)
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=40.0, run_out=3.5)
    identify_calibrated(rec, car, bridge, options=IdentificationOptions(lowpass=100.0))
    assert calls, "the chain took no calibration share"
    args, kwargs = calls[-1]
    objective, inv, vehicle, fit, cov = args[:5]
    i = fit.index("c1")
    wide = np.array(cov, dtype=float)
    wide[i, :] = wide[:, i] = 0.0
    wide[i, i] = 0.25  # a standard error of 0.5 in ln(C1): the step e^0.5
    assert 10.0 * 1.65 * vehicle.c1 / vehicle.k1 > vehicle.settling_time + 0.1  # beyond the window
    value = original(objective, inv, vehicle, fit, wide, *args[5:], **kwargs)
    assert math.isfinite(value)
    assert value > 0.0

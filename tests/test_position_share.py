"""The bridge position under noise: found by the likelihood, its uncertainty in ξ's interval
(issue 22, the part left short).

Under noise the position search's polish (Gauss-Newton in (ξ, δ)) stopped near the scan's
nearest offset: with the configured entrance 1 m off (between the scan's 1.5 m steps) it found
−1.44 m or −0.02 m for −1 m and ξ 15-25 % off, ``ok``, the interval excluding the truth. Now the
polish minimises the mismatch profiled over ξ, the likelihood moves the wheels to its own joint
minimum in (ξ, δ), and ξ's interval carries the position's share of its variance
(``docs/intervals.md``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from vbi_core import AxleRecord, Bridge, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import IdentificationOptions, identify_calibrated
from vbi_core.identification.calibration import chain, uncertainty
from vbi_core.identification.calibration.options import CalibrationOptions
from vbi_core.identification.calibration.position_share import (
    MAX_POSITION_SHARE,
    PositionFit,
    profiled_shift,
    stencil_fit,
)
from vbi_core.models.vehicle_model import VehicleModel, with_factors


def _quadratic_stencil(cov: np.ndarray, centre: tuple[float, float], hu: float, hd: float) -> np.ndarray:
    """ℓ = ½ (x − m)ᵀ Σ⁻¹ (x − m), ``x = (u, δ)``, on the 3 × 3 stencil around ``centre``."""
    p = np.linalg.inv(cov)
    e = np.empty((3, 3))
    for i, dd in enumerate((-hd, 0.0, hd)):
        for j, du in enumerate((-hu, 0.0, hu)):
            x = np.array([centre[0] + du, centre[1] + dd])
            e[i, j] = 0.5 * x @ p @ x
    return e


@pytest.mark.parametrize("rho", [0.0, 0.3, -0.6, 0.9])
def test_the_stencil_gives_the_marginal_variance_and_the_joint_minimum_of_a_quadratic_likelihood(
    rho: float,
) -> None:
    # a Gaussian likelihood in (ln ξ, δ) with known covariance: the marginal variance of ln ξ is
    # Σ_uu, the conditional one (δ known) 1/(Σ⁻¹)_uu = Σ_uu (1 − ρ²), the minimum at 0
    su, sd = 0.04, 0.03
    cov = np.array([[su**2, rho * su * sd], [rho * su * sd, sd**2]])
    centre = (0.01, -0.02)  # the stencil off the minimum: δ̂ 2 cm off, ξ̂ 1 % off
    hu = su * math.sqrt(1.0 - rho**2)  # the conditional standard error, as position_fit takes it
    fit = stencil_fit(_quadratic_stencil(cov, centre, hu, 0.05), hu, 0.05, conditional_var=hu**2)
    assert fit is not None
    conditional = 1.0 / np.linalg.inv(cov)[0, 0]
    assert fit.correlation == pytest.approx(rho**2, abs=1e-9)
    # the interval's widening 1 + ρ²/(1 − ρ²) turns the conditional variance into the marginal one
    assert conditional * (1.0 + fit.correlation / (1.0 - fit.correlation)) == pytest.approx(
        cov[0, 0], rel=1e-9
    )
    assert centre[1] + fit.delta_step == pytest.approx(0.0, abs=1e-9)  # Newton: exact on a quadratic
    assert fit.delta_std == pytest.approx(sd, rel=1e-9)


def test_a_likelihood_flat_in_the_position_gives_the_largest_share() -> None:
    e = _quadratic_stencil(np.diag([0.04**2, 1e6]), (0.0, 0.0), 0.04, 0.05)
    e[0, :] = e[2, :] = e[1, :]  # ℓ does not change with δ
    fit = stencil_fit(e, 0.04, 0.05)
    assert fit is not None
    assert fit.correlation == MAX_POSITION_SHARE
    assert fit.delta_step == 0.0
    assert stencil_fit(-e, 0.04, 0.05) is None  # not convex in ln ξ: nothing to say


XI = 0.022


@pytest.mark.parametrize("seed", [11, 12])
def test_an_entrance_off_between_the_scan_steps_is_found_under_noise(seed: int) -> None:
    # a bridge of no preset (31 m, f1 ≈ 3.4 Hz), ξ 2.2 %, 13 m/s, SNR 20; the configured entrance
    # 1 m before the true one: the odometry's positions 1 m ahead of the bridge's coordinates.
    # The previous code: offset −0.022 / −1.436 m, ξ −14.7 / −24.9 %, both `ok`, the truth outside.
    bridge = Bridge(
        span=31.0, youngs_modulus=3.5e10, second_moment=2.6, mass_per_length=21000.0, damping_ratio=XI
    )
    sc = Scenario(
        bridge=bridge,
        road=RoadSpec(road_class="A", seed=seed),
        speed=13.0,
        approach=50.0,
        snr=20.0,
        noise_seed=seed,
    )
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
    rec = dataclasses.replace(rec, position=rec.position + 1.0)
    est = identify_calibrated(rec, sc.vehicle, sc.bridge, options=IdentificationOptions(lowpass=100.0))
    assert est.calibration.position_offset == pytest.approx(-1.0, abs=0.05)
    assert est.damping_refined == pytest.approx(XI, rel=0.05)
    lo, hi = est.interval
    assert lo <= XI <= hi, (lo, hi)


class _Quadratic:
    """An objective whose ℓ is ``Q(d) = ‖d‖²``."""

    @staticmethod
    def nll_of_differences(d: np.ndarray) -> np.ndarray:
        return np.asarray(np.sum(np.asarray(d) ** 2, axis=-1))


def test_a_mismatch_change_moves_the_joint_minimum_as_least_squares_does() -> None:
    # d(u, δ) = u a + δ b + r: ℓ = ‖d + Δ‖² is least squares in (u, δ), whose minimum moves by
    # −(AᵀA)⁻¹ Aᵀ Δ (A = [a b]) with δ free and by −aᵀΔ/aᵀa with δ held
    rng = np.random.default_rng(5)
    a, b, delta = rng.standard_normal((3, 200))
    b += 0.8 * a  # ln ξ and δ correlated
    mat = np.stack([a, b], axis=1)
    fit = PositionFit(0.5, 0.0, 0.01, hessian=2.0 * mat.T @ mat, tangents=mat.T)
    free = -np.linalg.lstsq(mat, delta, rcond=None)[0][0]
    held = -(a @ delta) / (a @ a)
    assert profiled_shift(_Quadratic(), fit, delta) == pytest.approx(free - held, rel=1e-9)
    assert profiled_shift(_Quadratic(), dataclasses.replace(fit, hessian=None), delta) == 0.0


def test_the_calibration_share_follows_the_wheels_placed_again(monkeypatch: pytest.MonkeyPatch) -> None:
    # ξ̂'s first-order sensitivity to the calibrated suspension, which ξ's interval carries, must
    # be that of the whole chain, whose position search takes up part of a vehicle error as a
    # shift of the wheels: compared with identifying again with the vehicle perturbed (K1 up,
    # K2 down by h: δ̂ moves by ~0.1 m, ξ̂ by 1.4 % of itself). With δ held the sensitivity was
    # 11× too small (3.0e-5 for 3.4e-4; noise-free, a bridge of no preset, 27 m/s).
    bridge = Bridge(
        span=31.0, youngs_modulus=3.5e10, second_moment=2.6, mass_per_length=21000.0, damping_ratio=XI
    )
    sc = Scenario(bridge=bridge, road=RoadSpec(road_class="A", seed=3), speed=27.0, approach=50.0)
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
    seen: dict[str, Any] = {}
    variance = uncertainty.calibration_variance

    def spy(
        objective: Any,
        inv: Any,
        model: Any,
        fit: Any,
        cov: Any,
        xi: float,
        *,
        position: Any = None,
        kept: Any = None,
    ) -> float:
        seen.update(objective=objective, inv=inv, model=model, xi=xi, position=position)
        return variance(objective, inv, model, fit, cov, xi, position=position, kept=kept)

    monkeypatch.setattr(chain, "calibration_variance", spy)
    chain.identify_calibrated(rec, sc.vehicle, bridge, calibration=CalibrationOptions(significance=0.0))
    model: VehicleModel = seen["model"]
    xi = float(seen["xi"])
    h = 2e-3
    cov = h**2 * np.array([[1.0, -1.0], [-1.0, 1.0]])  # ln K1 = −ln K2, each of standard error h
    predicted = math.sqrt(
        spy(seen["objective"], seen["inv"], model, ("k1", "k2"), cov, xi, position=seen["position"])
    )
    off = CalibrationOptions(calibrate=False)
    again = [
        chain.identify_calibrated(rec, v, bridge, calibration=off).damping_refined
        for v in (model, with_factors(model, {"k1": math.exp(h), "k2": math.exp(-h)}))
    ]
    assert predicted == pytest.approx(abs(again[1] - again[0]), rel=0.15)


def test_a_narrow_basin_of_the_position_between_the_scan_steps_is_found_noise_free() -> None:
    # the 35 m bridge at 10 m/s, noise-free, the configured entrance 1 m before the real one:
    # the profiled mismatch's basin around the true offset is ±0.6 m wide (the road's roughness);
    # at 1.5 m steps the scan's points missed it and its best (−1.5 m) led to +1.337 m, 4.35 %
    # model_mismatch for 3 % (the likelihood's noise-weighted mismatch; regeneration of issue 22)
    from vbi_core.studies.model_error import ModelErrorCase

    res = ModelErrorCase(span="35m", speed=10.0, perturbation="entrance-1", refinement=1).run()
    assert res.entrance_offset == pytest.approx(-1.0, abs=0.01)
    assert res.after == pytest.approx(0.03, rel=1e-3)
    assert res.after_status == "ok"

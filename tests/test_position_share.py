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

import numpy as np
import pytest

from vbi_core import AxleRecord, Bridge, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import IdentificationOptions, identify_calibrated
from vbi_core.identification.calibration.position_share import MAX_POSITION_SHARE, stencil_fit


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

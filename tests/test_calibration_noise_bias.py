"""The sensor noise's pull on the approach calibration (issue 22, the 35 m / 29 m/s / SNR-10 runs).

The approach fit minimised the unweighted mismatch, whose noise share falls as the suspension
damping rises: at SNR 10 the fitted C1, C2 came out 1.3-1.4 standard errors high on average, the
position search turned that into a shift of the wheels (δ −0.26 m) and ξ into +8 %, `ok`.
``noise_bias`` moves the least-squares estimate by the noise's expected pull
(``identification/calibration/noise_bias.py``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from vbi_core import AxleRecord, Bridge, HalfCarAxles, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification.calibration.approach_problem import ModelApproachProblem
from vbi_core.identification.calibration.fit import calibrate_vehicle
from vbi_core.identification.calibration.noise_bias import noise_bias
from vbi_core.models.measurement import lowpass
from vbi_core.models.vehicle import HalfCar
from vbi_core.models.vehicle_model import with_factors


class _Regression:
    """``r(p) = ỹ − x̃ p`` with ``x̃, ỹ`` the record's two channels (a regression on a noisy
    regressor: least squares is attenuated by ``Σx²/(Σx² + nσ²)``)."""

    def __init__(self, record: AxleRecord) -> None:
        self.x, self.y = record.acceleration[:, 0], record.acceleration[:, 1]

    def evaluate(self, p: np.ndarray, jacobian: bool = True) -> tuple[np.ndarray, np.ndarray]:
        return self.y - self.x * p[0], -self.x[:, None]


def test_the_noise_step_turns_least_squares_into_the_corrected_estimator() -> None:
    # the classical answer for a noisy regressor: Σx̃ỹ / (Σx̃² − nσ²) (the corrected score)
    rng = np.random.default_rng(3)
    n, sigma, slope = 4000, 0.5, 2.0
    x = np.sin(np.linspace(0.0, 40.0, n))
    acc = np.stack([x, slope * x], axis=1) + sigma * rng.standard_normal((n, 2))
    record = AxleRecord(acc, np.linspace(0.0, 100.0, n), 100.0)
    xt, yt = acc[:, 0], acc[:, 1]
    p_ls = np.array([xt @ yt / (xt @ xt)])
    assert p_ls[0] == pytest.approx(slope / (1.0 + 2.0 * sigma**2), rel=0.05)  # attenuated by a third
    step = noise_bias(_Regression, record, p_ls, -xt[:, None], (sigma, sigma))
    corrected = xt @ yt / (xt @ xt - n * sigma**2)
    assert p_ls[0] + step[0] == pytest.approx(corrected, rel=0.01)
    assert p_ls[0] + step[0] == pytest.approx(slope, rel=0.05)
    assert np.all(noise_bias(_Regression, record, p_ls, -xt[:, None], (0.0, 0.0)) == 0.0)


#: A truck of its own (no preset), and a bridge of no preset.
TRUCK = HalfCar(
    body_mass=14500.0, pitch_inertia=42000.0, d1=2.1, d2=1.2, k1=1.6e6, k2=4.1e6, c1=8.0e3, c2=1.6e4
)


def test_the_suspension_damping_is_not_pulled_up_by_the_noise() -> None:
    # SNR 5 (σ from the on-bridge signal, as the benchmarks add it), 20 noise draws on one drive
    # at 27 m/s, the configured vehicle true: the mean of (fitted − true) / its standard error
    # of ln C1 and ln C2 together was +0.88 without the noise step (−0.14 with it; the mean of
    # 40 such values, correlated in pairs, scatters by about 0.12)
    bridge = Bridge(span=29.0, youngs_modulus=3.4e10, second_moment=2.3, mass_per_length=20000.0)
    sc = Scenario(
        bridge=bridge, vehicle=TRUCK, road=RoadSpec(road_class="A", seed=4), speed=27.0, approach=55.0
    )
    cr = simulate_crossing(sc)
    rec, _ = AxleRecord.from_crossing(cr, approach=45.0, run_out=3.5)
    sigma = np.std(cr.acceleration[cr.window], axis=0) / 5.0
    rng = np.random.default_rng(8)
    z = []
    for _ in range(20):
        noisy = rec.acceleration + rng.standard_normal(rec.acceleration.shape) * sigma
        filtered = dataclasses.replace(rec, acceleration=lowpass(noisy, rec.sampling_rate, 100.0))
        fit = calibrate_vehicle(filtered, TRUCK, noise_sigma=sigma, noise_lowpass=100.0)
        assert fit.ok
        sd = np.sqrt(np.diag(fit.covariance))
        z += [math.log(fit.factors[n]) / sd[fit.fit.index(n)] for n in ("c1", "c2")]
    assert abs(float(np.mean(z))) < 0.4, np.round(z, 2)


def test_a_noise_draw_at_the_fit_s_positions_reuses_its_nuisance_basis_bit_for_bit() -> None:
    """The noise draws evaluate the fit's optimum again on records at the same positions: the
    4-DOF model's nuisance basis (drift and transient, a QR per model) is computed once per model
    and positions, read-only, and is what the computation gives."""
    truck = HalfCarAxles.two_axle_truck()
    sc = Scenario(bridge=Bridge.preset("15m"), vehicle=truck, speed=25.0, approach=40.0, run_out=4.0)
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=35.0, run_out=3.5)
    fit, window, settle = ("k1", "c1", "kt1"), (-30.0, -1.0), truck.settling_time * 25.0
    prob = ModelApproachProblem(rec, truck, fit, window, stride=4, drift_cutoff=2.0, settle=settle)
    noise = np.random.default_rng(2).standard_normal(rec.acceleration.shape)
    noisy = AxleRecord(noise, rec.position, rec.sampling_rate)
    draw = ModelApproachProblem(noisy, truck, fit, window, stride=4, drift_cutoff=2.0, settle=settle)
    fac = prob.factors(np.array([0.01, -0.02, 0.03]))
    veh = with_factors(truck, fac)
    q = prob._projector(veh, fac)
    assert draw._projector(veh, fac) is q
    np.testing.assert_array_equal(q, prob._nuisance_basis(veh, fac))
    assert not q.flags.writeable
    other = prob.factors(np.array([0.01, -0.02, 0.04]))
    assert not np.array_equal(prob._projector(with_factors(truck, other), other), q)

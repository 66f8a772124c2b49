"""Wilson-θ against known properties: stability limits, optimal θ, accuracy order, fast = loop."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from vbi_core import WILSON_THETA, WilsonTheta


def spectral_radius(theta: float, omega_dt: float, xi: float = 0.0) -> float:
    a, _, _ = WilsonTheta(1.0, theta).operator([[1.0]], [[2 * xi * omega_dt]], [[omega_dt**2]])
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def principal_root(theta: float, omega_dt: float) -> complex:
    a, _, _ = WilsonTheta(1.0, theta).operator([[1.0]], [[0.0]], [[omega_dt**2]])
    ev = np.linalg.eigvals(a)
    return complex(ev[np.argmax(np.abs(ev.imag))])


def test_theta_1_is_linear_acceleration_with_critical_step_2_sqrt3() -> None:
    # linear acceleration = Newmark β = 1/6, γ = 1/2: Ω_cr = 1/sqrt(γ/2 − β) = 2√3
    crit = 2.0 * np.sqrt(3.0)
    assert spectral_radius(1.0, crit * 0.999) <= 1.0 + 1e-12
    assert spectral_radius(1.0, crit * 1.001) > 1.0 + 1e-4


def test_paper_theta_is_unconditionally_stable() -> None:
    radii = [spectral_radius(WILSON_THETA, om) for om in np.logspace(-3, 6, 300)]
    assert max(radii) <= 1.0 + 1e-9


def test_theta_below_the_known_bound_is_unstable_at_large_steps() -> None:
    # Wilson-θ is unconditionally stable for θ ≥ (1 + √3)/2 ≈ 1.366 only
    assert spectral_radius(1.36, 1e4) > 1.0 + 1e-3
    assert spectral_radius(1.37, 1e4) < 1.0


def test_paper_theta_minimises_the_spectral_radius_at_infinite_step() -> None:
    # θ = 1.420815 is the optimum of ρ(Ω → ∞) (Hilber 1976, Hughes 1987 §9.3)
    rho_opt = spectral_radius(WILSON_THETA, 1e7)
    for theta in (1.40, 1.41, 1.43, 1.44):
        assert spectral_radius(theta, 1e7) > rho_opt
    assert rho_opt == pytest.approx(0.521, abs=0.002)


def test_free_vibration_period_and_decay_match_the_principal_root() -> None:
    """A simulated free vibration shows the period elongation and algorithmic damping of λ."""
    ratio = 0.05  # Δt / T
    omega = 2 * np.pi
    dt = ratio
    n = 4000
    res = WilsonTheta(dt).integrate(
        [[1.0]], [[0.0]], [[omega**2]], np.zeros((n, 1)), [1.0], [0.0], method="loop"
    )
    u = res.u[:, 0]
    # period from upward zero crossings (linear interpolation), decay from successive peaks
    idx = np.flatnonzero((u[:-1] < 0) & (u[1:] >= 0))
    t_cross = (idx - u[idx] / (u[idx + 1] - u[idx])) * dt
    period = float(np.mean(np.diff(t_cross)))
    lam = principal_root(WILSON_THETA, omega * dt)
    omega_bar = abs(np.angle(lam)) / dt
    assert period == pytest.approx(2 * np.pi / omega_bar, rel=1e-4)
    assert period / 1.0 - 1.0 == pytest.approx(0.0180, abs=5e-4)  # elongation at Δt/T = 0.05
    xi_bar = -np.log(abs(lam)) / abs(np.angle(lam))
    amp = np.abs(np.fft.rfft(u[:1000])).max() / np.abs(np.fft.rfft(u[-1000:])).max()
    assert np.log(amp) / (omega_bar * (n - 1000) * dt) == pytest.approx(xi_bar, rel=0.05)
    assert xi_bar == pytest.approx(0.00252, abs=1e-4)


def test_sdof_error_is_second_order_in_the_time_step() -> None:
    omega, xi = 2 * np.pi * 3.0, 0.05
    omega_d = omega * np.sqrt(1 - xi**2)
    t_end = 1.0
    errors = []
    for n in (200, 400, 800):
        dt = t_end / n
        res = WilsonTheta(dt).integrate(
            [[1.0]], [[2 * xi * omega]], [[omega**2]], np.zeros((n + 1, 1)), [1.0], [0.0]
        )
        t = np.arange(n + 1) * dt
        exact = np.exp(-xi * omega * t) * (np.cos(omega_d * t) + xi * omega / omega_d * np.sin(omega_d * t))
        errors.append(np.abs(res.u[:, 0] - exact).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(orders, 2.0, atol=0.1)


def test_harmonic_forcing_steady_state_amplitude_converges_to_exact() -> None:
    omega, xi, w_f = 10.0, 0.1, 7.0
    dt = 1e-3
    t = np.arange(20000) * dt
    f = np.sin(w_f * t)[:, None]
    res = WilsonTheta(dt).integrate([[1.0]], [[2 * xi * omega]], [[omega**2]], f)
    amp_exact = 1.0 / np.sqrt((omega**2 - w_f**2) ** 2 + (2 * xi * omega * w_f) ** 2)
    assert np.abs(res.u[-5000:, 0]).max() == pytest.approx(amp_exact, rel=1e-3)


def test_fast_recurrence_reproduces_the_step_by_step_loop() -> None:
    rng = np.random.default_rng(42)
    n = 5
    a = rng.standard_normal((n, n))
    m = a @ a.T + n * np.eye(n)
    b = rng.standard_normal((n, n))
    k = 1e4 * (b @ b.T + n * np.eye(n))
    c = 1e-3 * k + 0.2 * m
    f = np.cumsum(rng.standard_normal((3000, n)), axis=0)
    u0 = rng.standard_normal(n) * 1e-3
    wil = WilsonTheta(1 / 8192)
    loop = wil.integrate(m, c, k, f, u0, np.zeros(n), method="loop")
    fast = wil.integrate(m, c, k, f, u0, np.zeros(n))
    for name in ("u", "v", "a"):
        ref = getattr(loop, name)
        np.testing.assert_allclose(getattr(fast, name), ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_bad_load_shape_is_rejected() -> None:
    with pytest.raises(ValueError, match=r"f must have shape \(n_steps, 2\)"):
        WilsonTheta(0.01).integrate(np.eye(2), np.eye(2), np.eye(2), np.zeros((10, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        WilsonTheta(0.01).integrate(np.eye(2), np.eye(2), np.eye(2), np.full((10, 2), np.nan))


def test_sdof_filters_equal_the_recurrence_from_rest() -> None:
    wil = WilsonTheta(1 / 8192)
    omega = np.array([2 * np.pi * 3.0, 2 * np.pi * 90.0, 2 * np.pi * 5000.0])
    xi = np.array([0.03, 0.1, 5.0])  # light, moderate, overdamped
    num, den = wil.sdof_filters(omega, xi)
    rng = np.random.default_rng(3)
    f = np.cumsum(rng.standard_normal(20000))
    f[0] = 0.0
    for j in range(omega.size):
        ref = wil.recurrence([[1.0]], [[2 * xi[j] * omega[j]]], [[omega[j] ** 2]]).run(
            f[:, None], np.zeros(3)
        )
        for row in (0, 1):
            out = scipy.signal.lfilter(num[j, row], den[j], f)
            np.testing.assert_allclose(out, ref[:, row], rtol=0, atol=1e-9 * np.abs(ref[:, row]).max())


def test_newmark_average_acceleration_has_no_numerical_damping_and_known_phase() -> None:
    from vbi_core.dynamics.newmark import Newmark

    for om_dt in (0.01, 0.3, 2.0, 50.0):
        a, _, _ = Newmark(1.0).operator([[1.0]], [[0.0]], [[om_dt**2]])
        ev = np.linalg.eigvals(a)
        lam = ev[np.argmax(np.abs(ev.imag))]
        assert abs(lam) == pytest.approx(1.0, abs=1e-12)
        # trapezoidal rule: tan(Ω̄/2) = Ω/2
        assert abs(np.angle(lam)) == pytest.approx(2 * np.arctan(om_dt / 2), rel=1e-10)

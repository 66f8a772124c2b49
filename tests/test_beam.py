"""FE beam against closed forms: frequencies, static influence line, Rayleigh damping."""

from __future__ import annotations

import numpy as np
import pytest

from vbi_core import BRIDGE_PRESETS, Bridge, FEBeam


@pytest.mark.parametrize(("preset", "f1_paper"), [("15m", 5.66), ("25m", 4.09), ("35m", 3.01)])
def test_default_mesh_first_frequency_within_0_1_percent_of_closed_form(preset: str, f1_paper: float) -> None:
    bridge = Bridge.preset(preset)
    fe = FEBeam(bridge).natural_frequencies()
    span, e, j, mu = BRIDGE_PRESETS[preset]
    closed = [n**2 * np.pi / (2 * span**2) * np.sqrt(e * j / mu) for n in (1, 2, 3)]
    np.testing.assert_allclose(fe[:3], closed, rtol=1e-3)
    assert fe[0] == pytest.approx(f1_paper, abs=0.006)


def test_frequency_error_converges_at_fourth_order_under_mesh_refinement() -> None:
    exact = Bridge.preset("25m").analytical_frequency(3)
    errs = [abs(FEBeam(Bridge.preset("25m", n_elements=n)).natural_frequencies()[2] - exact) for n in (4, 8)]
    order = np.log2(errs[0] / errs[1])
    assert 3.7 < order < 4.3


def test_point_load_deflection_matches_influence_line_everywhere() -> None:
    bridge = Bridge.preset("15m", n_elements=10)
    fe = FEBeam(bridge)
    ei, span = bridge.flexural_rigidity, bridge.span
    a = 4.3  # load position, not on a node
    n_a, _ = fe.interpolation_matrix([a])
    u = np.linalg.solve(fe.stiffness_matrix, n_a[0])  # unit upward load
    x = np.linspace(0.0, span, 61)
    n_x, _ = fe.interpolation_matrix(x)
    b = span - a
    xx = np.minimum(x, a)  # closed form for x <= a, mirrored beyond
    left = b * xx * (span**2 - b**2 - xx**2) / (6 * ei * span)
    xr = span - np.maximum(x, a)
    right = a * xr * (span**2 - a**2 - xr**2) / (6 * ei * span)
    closed = np.where(x <= a, left, right)
    peak = np.abs(closed).max()
    # exact (to rounding) outside the loaded element, where the true deflection is cubic;
    # inside it the cubic interpolant misses the jump in the third derivative at the load
    le = span / bridge.n_elements
    loaded = (x > np.floor(a / le) * le) & (x < np.ceil(a / le) * le)
    np.testing.assert_allclose((n_x @ u)[~loaded], closed[~loaded], rtol=0, atol=1e-9 * peak)
    np.testing.assert_allclose((n_x @ u)[loaded], closed[loaded], rtol=0, atol=1e-4 * peak)


def test_moving_load_flexibility_is_the_influence_line_and_the_sum_of_the_skipped_modes() -> None:
    """``FEBeam.moving_loads``: with every mode the flexibility is the closed-form influence
    coefficient of a simply supported beam (points outside the loaded elements); without the first
    modes it is the rest of the modal sum Σ φ_j(a) φ_j(b) / ω_j², and the mode shapes are ``N Φ``."""
    bridge = Bridge.preset("15m", n_elements=10)
    fe = FEBeam(bridge)
    ei, span = bridge.flexural_rigidity, bridge.span
    le = span / bridge.n_elements
    x_load = np.linspace(-1.0, span + 1.0, 57)  # partly off the beam
    x_load = x_load[np.abs(x_load / le - np.round(x_load / le)) > 0.05]  # off the nodes
    x = np.stack([x_load, np.clip(span - x_load, -1.0, None) * 0.7], axis=1)
    _, flex0 = fe.moving_loads(x, 0)
    # closed form δ(p, q) for a unit load at p, deflection at q (both on the beam)
    p, q = x[:, 0], x[:, 1]
    on = (p >= 0) & (p <= span) & (q >= 0) & (q <= span)
    a, z = np.maximum(p, q), np.minimum(p, q)
    closed = z * (span - a) * (2 * span * a - a**2 - z**2) / (6 * ei * span)
    same_element = np.floor(p / le) == np.floor(q / le)
    ok = on & ~same_element
    assert ok.sum() > 20
    np.testing.assert_allclose(flex0[ok, 0, 1], closed[ok], rtol=1e-8, atol=0)
    np.testing.assert_allclose(flex0[:, 0, 1], flex0[:, 1, 0], rtol=0, atol=0)
    assert np.all(flex0[~on, 0, 1] == 0.0)
    phi_all = [fe.interpolation_matrix(x[:, i])[0] @ fe.mode_shapes for i in range(2)]
    w2 = fe.circular_frequencies**2
    for skip in (0, 3, 6):
        phi, flex = fe.moving_loads(x, skip)
        for i in range(2):
            np.testing.assert_allclose(phi[i], phi_all[i][:, :skip].T, rtol=0, atol=1e-14)
            for k in range(2):
                modal = np.sum(phi_all[i][:, skip:] * phi_all[k][:, skip:] / w2[skip:], axis=1)
                np.testing.assert_allclose(flex[:, i, k], modal, rtol=0, atol=1e-12 * np.abs(closed).max())


def test_rayleigh_damping_gives_xi_in_modes_1_and_2() -> None:
    fe = FEBeam(Bridge.preset("35m", damping_ratio=0.025))
    phi = fe.mode_shapes
    modal_c = phi.T @ fe.damping_matrix @ phi
    om = fe.circular_frequencies
    xi = np.diag(modal_c) / (2 * om)
    np.testing.assert_allclose(xi[:2], 0.025, rtol=1e-10)
    assert xi[2] > 0.025  # β term grows with frequency
    np.testing.assert_allclose(xi, fe.modal_damping_ratios, rtol=1e-8)


def test_shape_functions_interpolate_nodal_values_and_vanish_off_the_beam() -> None:
    fe = FEBeam(Bridge.preset("15m", n_elements=6))
    n, dn = fe.interpolation_matrix([-1.0, 0.0, 2.5, 15.0, 16.0])
    assert not n[0].any()
    assert not n[4].any()
    assert not dn[0].any()
    assert not n[1].any()
    assert not n[3].any()
    # node 1 (x = 2.5) deflection DOF is free DOF index 1 (index 0 is the rotation at x = 0)
    np.testing.assert_allclose(n[2], np.eye(n.shape[1])[1], atol=1e-14)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("span", -15.0, r"bridge\.span must be in \[1, 500\] m \(got -15.0\)"),
        ("damping_ratio", 0.0, r"bridge\.damping_ratio must be in \(0, 1\)"),
        ("damping_ratio", 1.2, r"bridge\.damping_ratio must be in \(0, 1\)"),
        ("n_elements", 1, r"bridge\.n_elements must be an integer in \[2, 2000\]"),
        ("mass_per_length", float("nan"), r"bridge\.mass_per_length must be finite"),
    ],
)
def test_nonsensical_bridge_is_rejected_naming_parameter_and_range(
    field: str, value: float, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        Bridge(**{field: value})  # type: ignore[arg-type]


def test_unknown_bridge_preset_lists_the_allowed_ones() -> None:
    with pytest.raises(ValueError, match="'15m', '25m', '35m'"):
        Bridge.preset("20m")

"""The six-step identification: each step against the simulator's truth, the estimate against
the true damping (same and finer discretisation), initial-condition independence, bad input."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.interpolate

from vbi_core import (
    AxleRecord,
    Bridge,
    DataError,
    IdentificationOptions,
    RoadSpec,
    Scenario,
    combine_estimates,
    error_surface,
    identify_damping,
    simulate_crossing,
)
from vbi_core.cli import main
from vbi_core.identification import DampingEstimate, ProfileInversion
from vbi_core.identification.profiles import estimated_profiles


@pytest.fixture(scope="module")
def crossing_25m():  # type: ignore[no-untyped-def]
    sc = Scenario(bridge=Bridge.preset("25m", damping_ratio=0.03), speed=20.0, approach=20.0)
    return simulate_crossing(sc)


def test_steps_1_to_3_recover_the_true_forces_body_motion_and_wheel_displacements(crossing_25m) -> None:  # type: ignore[no-untyped-def]
    cr = crossing_25m
    rec, state0 = AxleRecord.from_crossing(cr, measured=False)
    inv = ProfileInversion(rec, cr.scenario.vehicle, cr.scenario.bridge.span, state0)
    start = cr.enter_index - round(0.25 * cr.sampling_rate)
    sl = slice(start, start + rec.n_samples)
    np.testing.assert_allclose(inv.motion(rec.acceleration).body_state, cr.body_state[sl], rtol=0, atol=1e-9)
    r_true = cr.contact_force[sl]
    # Wilson-θ satisfies the equation of motion at t + θΔt, so at the samples only to O(Δt²)
    np.testing.assert_allclose(inv.contact_force, r_true, rtol=0, atol=1e-5 * np.abs(r_true).max())
    w_true = (cr.profile + cr.bridge_displacement)[sl]
    settled = slice(round(0.1 * cr.sampling_rate), None)  # the w_v ODE has forgotten its start
    np.testing.assert_allclose(inv.w_v[settled], w_true[settled], rtol=0, atol=2e-7)  # of ~2 mm


def test_profile_difference_equals_the_rear_spline_through_every_sample(crossing_25m) -> None:  # type: ignore[no-untyped-def]
    cr = crossing_25m
    rec, state0 = AxleRecord.from_crossing(cr, pre_roll=1.0)
    inv = ProfileInversion(rec, cr.scenario.vehicle, cr.scenario.bridge.span, state0)
    rng = np.random.default_rng(11)
    w_v = np.cumsum(rng.normal(0.0, 1e-5, (3, rec.n_samples, 2)), axis=1)  # 3 records, rough
    front = np.flatnonzero((inv.x[:, 0] >= 0.0) & (inv.x[:, 0] <= inv.span))
    for w in (w_v, w_v[0]):
        rear = scipy.interpolate.CubicSpline(inv.x[:, 1], w[..., 1], axis=-1)(inv.x[front, 0])
        np.testing.assert_allclose(
            inv.profile_difference(w), w[..., front, 0] - rear, rtol=0, atol=1e-12 * float(np.abs(w).max())
        )


def test_linear_correction_removes_wrong_initial_conditions(crossing_25m) -> None:  # type: ignore[no-untyped-def]
    cr = crossing_25m
    rec, state0 = AxleRecord.from_crossing(cr, measured=False)
    span = cr.scenario.bridge.span
    good = ProfileInversion(rec, cr.scenario.vehicle, span, state0)
    bad = ProfileInversion(rec, cr.scenario.vehicle, span, state0 + np.array([5e-3, 1e-3, 0.05, -0.02]))
    d_good = good.profile_difference(good.w_v_corrected)
    d_bad_raw = bad.profile_difference(bad.w_v)
    d_bad = bad.profile_difference(bad.w_v_corrected)
    assert np.abs(d_bad_raw - d_good).max() > 1e-3  # the drift is millimetres
    np.testing.assert_allclose(d_bad, d_good, rtol=0, atol=1e-10)


@pytest.mark.parametrize(
    ("span", "speed", "damping"), [("15m", 10.0, 0.03), ("25m", 20.0, 0.01), ("35m", 30.0, 0.05)]
)
def test_estimate_is_the_true_damping_on_noise_free_data(span: str, speed: float, damping: float) -> None:
    sc = Scenario(bridge=Bridge.preset(span, damping_ratio=damping), speed=speed, approach=20.0)
    rec, state0 = AxleRecord.from_crossing(simulate_crossing(sc))
    est = identify_damping(rec, sc.vehicle, sc.bridge, initial_state=state0)
    assert est.status == "ok"
    assert est.damping == pytest.approx(damping, abs=1e-9)
    assert est.damping_refined == pytest.approx(damping, abs=2e-5)  # measured ≤ 0.4 % of ξ
    assert est.error[np.argmin(est.error)] < 1e-3 * est.error.max()


@pytest.mark.parametrize("fine", [False, True], ids=["same-model", "finer-discretisation"])
def test_off_grid_damping_is_found_by_the_refinement(fine: bool) -> None:
    """ξ = 2.34 % lies between the grid points 2.3 % and 2.4 %: only the refinement finds it
    (measured 0.023400 on both data; the grid value is 0.4e-3 off)."""
    sc = Scenario(bridge=Bridge.preset("25m", damping_ratio=0.0234), speed=20.0, approach=10.0)
    data = sc
    if fine:
        data = sc.replace(
            bridge=Bridge.preset("25m", damping_ratio=0.0234, n_elements=40), sampling_rate=16384.0
        )
    rec, _ = AxleRecord.from_crossing(simulate_crossing(data), decimate=2 if fine else 1)
    est = identify_damping(rec, sc.vehicle, sc.bridge)
    assert est.status == "ok"
    assert est.damping == pytest.approx(0.023)
    assert est.damping_refined == pytest.approx(0.0234, abs=2e-5)


def test_off_grid_damping_is_found_by_the_refinement_of_an_objective_without_its_own_minimum() -> None:
    """The bounded scalar refinement between the paper grid's neighbours gives the estimate of an
    objective that has no fine minimum of its own (the paper's r_error; the default likelihood's
    estimate is its own fine minimum, the test above). A 20 m bridge of its own at ξ = 1.87 %,
    between the grid points 1.8 % and 1.9 %, 17 m/s, noise-free: the simulated truth within 2e-5
    (a 25th of half the grid step; measured 0.0186992), where the grid gives 1.9 %. Without the
    refinement the estimate stays on the grid (a mutation once no test caught, issue 22)."""
    bridge = Bridge(span=20.0, second_moment=0.35, mass_per_length=21000.0, damping_ratio=0.0187)
    sc = Scenario(bridge=bridge, speed=17.0, approach=10.0)
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc))
    est = identify_damping(rec, sc.vehicle, sc.bridge, options=IdentificationOptions(objective="r_error"))
    assert est.status == "ok", est.reason
    assert est.damping == pytest.approx(0.019, abs=1e-12)
    assert est.damping_refined == pytest.approx(0.0187, abs=2e-5)


def test_profile_estimates_match_the_road_at_the_true_damping_only() -> None:
    """Paper Fig. 8, r = w_v − w_b: at the true damping each wheel's estimate is the simulated
    road under it and the two agree at the same road position; at a wrong damping they do not
    (measured 1.6e-7 m at the truth, ≥ 3e-5 m at 1 % and 5 %; |w_b| ≈ 1.4 mm)."""
    sc = Scenario(bridge=Bridge.preset("25m", damping_ratio=0.0234), speed=20.0, approach=10.0)
    cr = simulate_crossing(sc)
    rec, state0 = AxleRecord.from_crossing(cr)
    start = cr.enter_index - round(0.25 * cr.sampling_rate)
    road = cr.profile[start : start + rec.n_samples]
    for xi in (0.0234, 0.01, 0.05):
        pe = estimated_profiles(rec, sc.vehicle, sc.bridge, xi, initial_state=state0)
        on = (pe.position[:, 1] >= 0) & (pe.position[:, 0] <= sc.bridge.span)  # both on the bridge
        to_truth = np.abs(pe.profile[on] - road[on]).max()
        rear_at_front = np.interp(pe.position[on, 0], pe.position[:, 1], pe.profile[:, 1])
        between = np.abs(pe.profile[on, 0] - rear_at_front).max()
        if xi == 0.0234:
            assert to_truth < 1e-6
            assert between < 1e-6
        else:
            assert to_truth > 1e-5
            assert between > 2e-5
        np.testing.assert_allclose(pe.profile, pe.wheel_displacement - pe.bridge_displacement)


def test_estimate_holds_on_data_from_a_finer_discretisation() -> None:
    """Simulated with 2× elements and Δt/2, measured at 8192 Hz; identified with the default model."""
    model = Scenario(bridge=Bridge.preset("15m", damping_ratio=0.03), speed=15.0, approach=20.0)
    fine = model.replace(
        bridge=Bridge.preset("15m", damping_ratio=0.03, n_elements=40), sampling_rate=16384.0
    )
    rec, state0 = AxleRecord.from_crossing(simulate_crossing(fine), decimate=2)
    assert rec.sampling_rate == 8192.0
    est = identify_damping(rec, model.vehicle, model.bridge, initial_state=state0)
    assert est.damping_refined == pytest.approx(0.03, abs=1e-4)


def test_estimate_holds_on_data_from_another_integrator() -> None:
    """Simulated with Newmark's average acceleration (no algorithmic damping); identified with Wilson-θ."""
    model = Scenario(bridge=Bridge.preset("35m", damping_ratio=0.02), speed=25.0, approach=20.0)
    rec, state0 = AxleRecord.from_crossing(simulate_crossing(model.replace(integrator="newmark")))
    est = identify_damping(rec, model.vehicle, model.bridge, initial_state=state0)
    assert est.damping_refined == pytest.approx(0.02, abs=1e-4)


def test_assumed_initial_conditions_give_the_same_estimate_as_known(crossing_25m) -> None:  # type: ignore[no-untyped-def]
    cr = crossing_25m
    rec, state0 = AxleRecord.from_crossing(cr)
    sc = cr.scenario
    known = identify_damping(rec, sc.vehicle, sc.bridge, initial_state=state0)
    assumed = identify_damping(rec, sc.vehicle, sc.bridge)
    assert assumed.damping_refined == pytest.approx(known.damping_refined, abs=1e-6)


def test_dynamic_modes_truncation_changes_the_estimate_negligibly(crossing_25m) -> None:  # type: ignore[no-untyped-def]
    cr = crossing_25m
    rec, state0 = AxleRecord.from_crossing(cr)
    sc = cr.scenario
    every = identify_damping(
        rec, sc.vehicle, sc.bridge, initial_state=state0, options=IdentificationOptions(n_modes=0)
    )
    default = identify_damping(rec, sc.vehicle, sc.bridge, initial_state=state0)
    assert default.damping_refined == pytest.approx(every.damping_refined, abs=1e-5)
    np.testing.assert_allclose(default.error, every.error, rtol=0, atol=1e-4 * every.error.max())


def test_grid_that_misses_the_truth_gives_low_confidence_at_the_edge(crossing_25m) -> None:  # type: ignore[no-untyped-def]
    cr = crossing_25m
    rec, _ = AxleRecord.from_crossing(cr)
    opts = IdentificationOptions(grid=(0.04, 0.045, 0.05, 0.055, 0.06))
    est = identify_damping(rec, cr.scenario.vehicle, cr.scenario.bridge, options=opts)
    assert est.status == "low_confidence"
    assert "grid edge" in est.reason
    assert est.damping == 0.04


def test_bridge_stiffness_surface_has_its_minimum_at_the_true_values(crossing_25m) -> None:  # type: ignore[no-untyped-def]
    cr = crossing_25m
    rec, state0 = AxleRecord.from_crossing(cr)
    surf = error_surface(
        rec,
        cr.scenario.vehicle,
        cr.scenario.bridge,
        kind="bridge",
        stiffness_grid=[0.95, 0.98, 1.0, 1.02, 1.05],
        damping_grid=[0.02, 0.025, 0.03, 0.035, 0.04],
        initial_state=state0,
    )
    assert surf.error.shape == (5, 5)
    assert (surf.damping, surf.stiffness_factor) == (0.03, 1.0)
    # underestimating the stiffness costs more than overestimating it (paper 4.7.1)
    assert surf.error[2, 0] > surf.error[2, 4]


def test_suspension_stiffness_surface_has_its_minimum_at_the_true_values(crossing_25m) -> None:  # type: ignore[no-untyped-def]
    cr = crossing_25m
    rec, state0 = AxleRecord.from_crossing(cr)
    surf = error_surface(
        rec,
        cr.scenario.vehicle,
        cr.scenario.bridge,
        kind="suspension",
        stiffness_grid=[0.98, 0.99, 1.0, 1.01, 1.02],
        damping_grid=[0.02, 0.025, 0.03, 0.035, 0.04],
        initial_state=state0,
    )
    assert (surf.damping, surf.stiffness_factor) == (0.03, 1.0)


def _estimate(xi: float, status: str = "ok") -> DampingEstimate:
    g = np.array([0.01, 0.02])
    return DampingEstimate(xi, xi, g, g, 0.5, 1.0, 0.1, status, "", 20.0, 0.0, 1.0)  # type: ignore[arg-type]


def test_combining_crossings_takes_the_median_of_accepted_estimates() -> None:
    ests = [
        _estimate(0.030),
        _estimate(0.031),
        _estimate(0.029),
        _estimate(0.050),
        _estimate(0.2, "low_confidence"),
    ]
    comb = combine_estimates(ests)
    assert comb.damping == pytest.approx(0.0305)
    assert comb.n_used == 4
    assert comb.n_low_confidence == 1
    assert comb.spread == pytest.approx(1.4826 * 0.001)
    assert np.isnan(combine_estimates([_estimate(0.1, "rejected")]).damping)


def test_combining_speeds_reduces_the_spread_of_noisy_estimates() -> None:
    ests = []
    for v in (12.0, 16.0, 20.0, 24.0, 28.0):
        sc = Scenario(
            bridge=Bridge.preset("35m", damping_ratio=0.03),
            speed=v,
            approach=20.0,
            snr=20.0,
            noise_seed=int(v),
        )
        rec, _ = AxleRecord.from_crossing(simulate_crossing(sc))
        ests.append(
            identify_damping(rec, sc.vehicle, sc.bridge, options=IdentificationOptions(lowpass=100.0))
        )
    comb = combine_estimates(ests)
    assert comb.n_used == 5
    xi = np.array([e.damping_refined for e in ests])
    # the median and the robust spread of these estimates, not their mean or the first one
    assert comb.damping == float(np.median(xi))
    assert comb.spread == pytest.approx(1.4826 * np.median(np.abs(xi - np.median(xi))), rel=1e-12)
    # the median is closer to the truth than the typical single crossing
    assert abs(comb.damping - 0.03) <= np.median(np.abs(xi - 0.03))
    assert comb.damping == pytest.approx(0.03, abs=0.003)


def _record(n: int = 4000, **changes: Any) -> AxleRecord:
    fs = 1000.0
    kw: dict[str, object] = {
        "acceleration": np.zeros((n, 2)),
        "position": -10.0 + 20.0 * np.arange(n) / fs,
        "sampling_rate": fs,
    }
    kw.update(changes)
    return AxleRecord(**kw)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"acceleration": np.full((4000, 2), np.nan)}, "acceleration has 8000 non-finite"),
        ({"acceleration": np.zeros((3999, 2))}, "same length"),
        ({"acceleration": np.zeros((4000, 3))}, "2 columns"),
        ({"position": np.r_[np.arange(2000.0), np.arange(2000.0)]}, "position must increase strictly"),
        ({"sampling_rate": -1.0}, "sampling_rate must be > 0"),
    ],
)
def test_malformed_records_are_rejected_with_the_reason(changes: dict[str, Any], message: str) -> None:
    with (
        pytest.raises(DataError, match=message)
        if "sampling" not in message
        else pytest.raises(ValueError, match=message)
    ):
        _record(**changes)


def test_record_that_misses_part_of_the_crossing_is_rejected() -> None:
    sc = Scenario()
    short = _record(n=1000)  # ends at 10 m: the rear axle never leaves the 15 m bridge
    with pytest.raises(DataError, match="incomplete crossing"):
        identify_damping(short, sc.vehicle, sc.bridge)
    late = _record(acceleration=np.zeros((4000, 2)), position=0.01 + 20.0 * np.arange(4000) / 1000.0)
    with pytest.raises(DataError, match="must start at least"):
        identify_damping(late, sc.vehicle, sc.bridge)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"grid": (0.0, 0.01, 0.02)}, r"grid value must be in \(0, 1\)"),
        ({"grid": (0.01, 1.5, 2.0)}, r"grid value must be in \(0, 1\)"),
        ({"grid": (0.03, 0.02, 0.01)}, "strictly increasing"),
        ({"grid": (0.01, 0.02)}, "at least 3"),
        ({"lowpass": -5.0}, "lowpass must be >= 0"),
    ],
)
def test_bad_options_are_rejected(kw: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        IdentificationOptions(**kw)  # type: ignore[arg-type]


def test_bridge_model_with_nonpositive_properties_is_rejected() -> None:
    with pytest.raises(ValueError, match=r"bridge\.second_moment must be in \[1e-06, 10000\] m\^4"):
        Bridge(second_moment=-1.0)


def test_cli_identify_reads_a_crossing_and_reports(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "c.npz"
    simulate_crossing(Scenario(bridge=Bridge.preset("25m"), approach=10.0, road=RoadSpec(seed=2))).save(out)
    assert main(["identify", str(out), "--known-ic"]) == 0
    text = capsys.readouterr().out
    assert "estimate    xi = 3.00" in text
    assert main(["identify", str(out), "--json", "--grid", "0.02", "0.04", "0.001"]) == 0
    import json

    doc = json.loads(capsys.readouterr().out)
    assert doc["estimate"]["damping"] == pytest.approx(0.03)
    assert len(doc["estimate"]["grid"]) == 21


def test_cli_identify_bad_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["identify", str(tmp_path / "missing.npz")]) == 2
    assert "not a vbi crossing file" in capsys.readouterr().err

"""The beam under moving loads and the coupled crossing, against closed forms and refinement."""

from __future__ import annotations

import numpy as np
import pytest

from vbi_core import (
    Bridge,
    ConvergenceError,
    FEBeam,
    HalfCar,
    RoadSpec,
    Scenario,
    WilsonTheta,
    simulate_crossing,
)
from vbi_core.dynamics.reference import midspan_influence_line, moving_force_deflection
from vbi_core.simulation.interaction import ModalBeamSolver, VehicleSolver


@pytest.mark.parametrize("damping", [1e-9, 0.05])
@pytest.mark.parametrize("speed", [20.0, 60.0])
def test_moving_constant_force_matches_frybas_series_within_0_01_percent(
    damping: float, speed: float
) -> None:
    """Measured ≤ 0.004 % of the peak; a 10 % error of the damping (0.39 % of the peak at 20 m/s)
    would show at this tolerance."""
    bridge = Bridge.preset("25m", damping_ratio=damping)
    fs = 8192.0
    t = np.arange(int(bridge.span / speed * fs) + 2) / fs
    x = (t * speed - 1.0 / fs * speed)[:, None]  # the first sample is just before the entrance
    solver = ModalBeamSolver(FEBeam(bridge), WilsonTheta(1 / fs), x, speed)
    force = 100e3
    on = (x[:, 0] >= 0) & (x[:, 0] <= bridge.span)
    _, _, mid = solver.solve(np.where(on, force, 0.0)[:, None])
    ref = moving_force_deflection(bridge, force, speed, np.clip(t - 1 / fs, 0, None), bridge.span / 2)
    peak = np.abs(ref[on]).max()
    tol = 1e-4 * peak
    assert np.abs(-mid[on] - ref[on]).max() < tol
    if damping > 0.01:  # the check can see a 10 % damping error
        off = Bridge.preset("25m", damping_ratio=1.1 * damping)
        ref_off = moving_force_deflection(off, force, speed, np.clip(t - 1 / fs, 0, None), bridge.span / 2)
        assert np.abs(-mid[on] - ref_off[on]).max() > 10 * tol


def test_slow_crossing_on_smooth_road_follows_the_static_influence_line() -> None:
    bridge = Bridge.preset("15m", damping_ratio=0.03)
    sc = Scenario(bridge=bridge, road=RoadSpec(kind="smooth"), speed=1.0, approach=5.0, sampling_rate=1024.0)
    cr = simulate_crossing(sc)
    p1, p2 = sc.vehicle.static_axle_loads(sc.gravity)

    static = p1 * midspan_influence_line(bridge, cr.position) + p2 * midspan_influence_line(
        bridge, cr.position - sc.vehicle.wheelbase
    )
    peak = static.max()
    assert np.abs(-cr.midspan_displacement - static).max() < 0.01 * peak
    assert -cr.midspan_displacement.min() == pytest.approx(peak, rel=0.01)


def test_fast_path_reproduces_step_by_step_integration(short_scenario: Scenario) -> None:
    sc = short_scenario.replace(approach=4.0)
    fast = simulate_crossing(sc)
    loop = simulate_crossing(sc, method="loop")
    assert fast.iterations == loop.iterations
    for name in ("acceleration", "contact_force", "bridge_displacement", "midspan_displacement"):
        ref = getattr(loop, name)
        np.testing.assert_allclose(getattr(fast, name), ref, rtol=0, atol=1e-8 * np.abs(ref).max())


def test_coupling_converges_to_the_paper_criterion(short_scenario: Scenario) -> None:
    cr = simulate_crossing(short_scenario)
    assert 2 <= cr.iterations <= 10
    assert cr.max_change <= 1e-4


def test_coupling_that_cannot_converge_in_time_raises_with_the_numbers(short_scenario: Scenario) -> None:
    with pytest.raises(ConvergenceError, match=r"did not converge in 1 iterations \(last relative change"):
        simulate_crossing(short_scenario.replace(max_iterations=1))


def test_stiffening_bridge_converges_to_the_vehicle_on_the_road_alone(short_scenario: Scenario) -> None:
    sc = short_scenario
    dt = 1 / sc.sampling_rate
    diffs = []
    for factor in (10.0, 100.0, 1000.0):
        # EJ × factor through J (stiffness_factor is limited to [0.01, 100] by the parameter table)
        stiff = Bridge.preset("15m", second_moment=factor * Bridge.preset("15m").second_moment)
        cr = simulate_crossing(sc.replace(bridge=stiff))
        x = np.stack([cr.position, cr.position - sc.vehicle.wheelbase], axis=1)
        prof = sc.road.build(cr.position[0] - 4.0, cr.position[-1] + 1.0)
        state = VehicleSolver(sc.vehicle, WilsonTheta(dt)).solve(prof(x), sc.speed * prof.slope(x))
        alone = sc.vehicle.axle_accelerations(state[:, 4:])
        diffs.append(np.abs(cr.acceleration - alone).max() / np.abs(alone).max())
    assert diffs[2] < 5e-3
    # the bridge's part falls like its flexibility, 1/factor
    assert 5.0 < diffs[1] / diffs[2] < 20.0
    assert 5.0 < diffs[0] / diffs[1] < 20.0


def test_refining_time_step_and_mesh_changes_axle_accelerations_little(short_scenario: Scenario) -> None:
    """Half the time step and twice the elements: < 0.1 % of the peak on the bridge (measured 0.002 %)."""
    base = simulate_crossing(short_scenario)
    fine_sc = short_scenario.replace(
        sampling_rate=2 * short_scenario.sampling_rate,
        bridge=Bridge.preset("15m", n_elements=2 * short_scenario.bridge.n_elements),
    )
    fine = simulate_crossing(fine_sc)
    w = base.window
    coarse_acc = base.acceleration[w]
    fine_acc = fine.acceleration[::2][w]
    np.testing.assert_allclose(fine.time[::2][w], base.time[w], atol=1e-12)
    rel = np.abs(fine_acc - coarse_acc).max() / np.abs(coarse_acc).max()
    assert rel < 1e-3
    # bridge displacement under the wheels converges too
    wb_rel = (
        np.abs(fine.bridge_displacement[::2][w] - base.bridge_displacement[w]).max()
        / np.abs(base.bridge_displacement[w]).max()
    )
    assert wb_rel < 1e-3


def test_crossing_carries_its_truth_consistently(short_scenario: Scenario) -> None:
    cr = simulate_crossing(short_scenario.replace(snr=20.0, noise_seed=4))
    veh = short_scenario.vehicle
    assert isinstance(veh, HalfCar)
    w = cr.window
    assert cr.position[cr.enter_index] >= 0 > cr.position[cr.enter_index - 1]
    assert cr.position[cr.exit_index] - veh.wheelbase > short_scenario.bridge.span
    # contact forces balance the body's inertia, m ÿ = Σ (R_i − P_i) (eqs. 1, 5, 8); Wilson-θ
    # enforces the equation of motion at t + θΔt, so at the samples only to O(Δt²)
    p = np.array(veh.static_axle_loads(short_scenario.gravity))
    body_acc = np.linalg.solve(veh.contact_matrix, cr.acceleration.T).T
    dyn = (cr.contact_force - p).sum(axis=1)
    np.testing.assert_allclose(veh.body_mass * body_acc[:, 0], dyn, rtol=0, atol=1e-3 * np.abs(dyn).max())
    noise = cr.measured_acceleration[w] - cr.acceleration[w]
    np.testing.assert_allclose(cr.noise_sigma, cr.acceleration[w].std(axis=0) / 20.0, rtol=1e-12)
    np.testing.assert_allclose(noise.std(axis=0), cr.noise_sigma, rtol=0.05)
    np.testing.assert_allclose(cr.initial_state, cr.body_state[cr.enter_index])


def test_frequency_matched_vehicle_excites_the_15m_bridge_more() -> None:
    base = Scenario(road=RoadSpec(kind="smooth", pothole=True), approach=10.0)
    plain = simulate_crossing(base)
    matched = simulate_crossing(base.replace(vehicle=HalfCar.frequency_matched()))
    dyn = [
        np.abs(c.midspan_displacement - np.convolve(c.midspan_displacement, np.ones(401) / 401, "same"))[
            c.window
        ].max()
        for c in (plain, matched)
    ]
    assert dyn[1] > dyn[0]

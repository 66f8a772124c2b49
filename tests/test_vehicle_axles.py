"""The 4-DOF half-car with axle masses (issue 24): its matrices against the quarter-car's closed
forms, its simulation against the closed-form frequency response on a rigid road, steps 1-3
against the simulated truth, and the configuration keys."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from vbi_core import HalfCar, HalfCarAxles
from vbi_core.cli import main as vbi
from vbi_core.config.scenario import Scenario
from vbi_core.dynamics.recurrence import make_integrator
from vbi_core.errors import ConfigError
from vbi_core.identification.calibration.chain import identify_calibrated
from vbi_core.identification.calibration.fit import calibrate_vehicle
from vbi_core.identification.estimate import identify_damping
from vbi_core.identification.inversion import ProfileInversion, _interp
from vbi_core.identification.options import IdentificationOptions
from vbi_core.identification.record import AxleRecord
from vbi_core.io.bag_writer import write_drive_bag
from vbi_core.io.drive import drive_messages
from vbi_core.models.bridge import Bridge
from vbi_core.models.vehicle_model import with_factors
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_bag
from vbi_core.simulation.interaction import VehicleSolver, simulate_crossing

# a vehicle of its own (not the preset): each axle's series stiffness that of a 2-DOF truck
TRUCK = HalfCarAxles(
    body_mass=15800.0,
    pitch_inertia=61000.0,
    d1=2.1,
    d2=1.3,
    k1=3.1e6,
    k2=9.0e6,
    c1=12e3,
    c2=24e3,
    axle_mass1=650.0,
    axle_mass2=1050.0,
    kt1=3.2e6,
    kt2=6.6e6,
)


def _decoupled(**kw: float) -> HalfCarAxles:
    """Dynamic index 1 (``I = m D1 D2``): the body's ends move independently, two quarter-cars."""
    base = dict(body_mass=12000.0, d1=2.0, d2=1.5, k1=8e5, k2=1.2e6, axle_mass1=800.0, axle_mass2=1200.0)
    base.update(kw)
    return HalfCarAxles(pitch_inertia=base["body_mass"] * base["d1"] * base["d2"], **base)  # type: ignore[arg-type]


def _quarter_car_frequencies(ms: float, mu: float, k: float, kt: float) -> tuple[float, float]:
    """Roots of ``ms mu ω⁴ − (ms (k + kt) + mu k) ω² + k kt = 0`` [Hz] (Wong 2008, §7.2)."""
    a, b, c = ms * mu, -(ms * (k + kt) + mu * k), k * kt
    disc = np.sqrt(b * b - 4 * a * c)
    w2 = sorted([(-b - disc) / (2 * a), (-b + disc) / (2 * a)])
    return float(np.sqrt(w2[0]) / (2 * np.pi)), float(np.sqrt(w2[1]) / (2 * np.pi))


def test_natural_frequencies_are_the_two_quarter_cars_when_the_dynamic_index_is_one() -> None:
    car = _decoupled()
    ms1 = car.body_mass * car.d2 / car.wheelbase  # the body's share above axle 1
    ms2 = car.body_mass * car.d1 / car.wheelbase
    expected = sorted(
        [
            *_quarter_car_frequencies(ms1, car.axle_mass1, car.k1, car.kt1),
            *_quarter_car_frequencies(ms2, car.axle_mass2, car.k2, car.kt2),
        ]
    )
    np.testing.assert_allclose(car.natural_frequencies(), expected, rtol=1e-10)


def test_static_loads_carry_body_and_axle_weights_and_axle_loads_invert_them() -> None:
    g = 9.81
    p1, p2 = TRUCK.static_axle_loads(g)
    total = (TRUCK.body_mass + TRUCK.axle_mass1 + TRUCK.axle_mass2) * g
    assert p1 + p2 == pytest.approx(total, rel=1e-12)
    # moments about the front axle: body at d1, rear axle at L
    assert p2 * TRUCK.wheelbase == pytest.approx(
        (TRUCK.body_mass * TRUCK.d1 + TRUCK.axle_mass2 * TRUCK.wheelbase) * g, rel=1e-12
    )
    back = HalfCarAxles.from_axle_loads(
        p1, p2, wheelbase=TRUCK.wheelbase, gravity=g, axle_mass1=TRUCK.axle_mass1, axle_mass2=TRUCK.axle_mass2
    )
    assert back.body_mass == pytest.approx(TRUCK.body_mass, rel=1e-12)
    assert back.d1 == pytest.approx(TRUCK.d1, rel=1e-12)


def _phasor(car: HalfCarAxles, f: float) -> np.ndarray:
    """Closed form: ``q = Im(Q e^{iωt})`` for ``w = Im(1 mm e^{iωt})`` under both wheels,
    ``Q = (K + iωC − ω²M)⁻¹ f(W, iωW)``."""
    w = 2 * np.pi * f
    load = car.road_load(np.array([[1e-3, 1e-3]]), np.array([[1j * w * 1e-3, 1j * w * 1e-3]]))[0]
    return np.asarray(
        np.linalg.solve(car.stiffness_matrix + 1j * w * car.damping_matrix - w * w * car.mass_matrix, load)
    )


@pytest.mark.parametrize("f", [1.3, 4.0, 11.0, 20.0])
def test_simulated_response_on_a_rigid_road_is_the_closed_form_transfer_function(f: float) -> None:
    car, fs = TRUCK, 8192.0
    exact = _phasor(car, f)
    om, dt = 2 * np.pi * f, 1.0 / fs
    t = np.arange(int(3.0 * fs)) * dt
    ww = np.stack([1e-3 * np.sin(om * t)] * 2, axis=1)
    wr = np.stack([1e-3 * om * np.cos(om * t)] * 2, axis=1)
    # started on the steady state, so that only the integrator's error remains
    x0 = np.concatenate([exact.imag, om * exact.real, -(om**2) * exact.imag])
    basis = np.stack([np.sin(om * t), np.cos(om * t)], axis=1)
    for integrator in ("newmark", "wilson"):
        q = VehicleSolver(car, make_integrator(integrator, dt)).solve(ww, wr, x0)[:, :4]
        coef = np.linalg.lstsq(basis, q, rcond=None)[0]
        np.testing.assert_allclose(coef[0] + 1j * coef[1], exact, rtol=0, atol=1e-3 * np.abs(exact).max())


def _hop(car: HalfCarAxles) -> tuple[np.ndarray, float, float, np.ndarray]:
    """The closed-form steady state on a rigid road at 20 Hz (the rear axle hops at 19.7 Hz),
    sampled at 8192 Hz for 1 s: (its phasor, ω [rad/s], Δt [s], the sample times [s])."""
    fs, f = 8192.0, 20.0
    dt = 1.0 / fs
    return _phasor(car, f), 2 * np.pi * f, dt, np.arange(int(1.0 * fs)) * dt


@pytest.mark.parametrize("integrator", ["wilson", "newmark"])
def test_simulated_axle_acceleration_at_the_hop_frequency_is_the_closed_form(integrator: str) -> None:
    # what the axle sensors read, at 20 Hz (the rear axle hops at 19.7 Hz): −ω² Q_a of the closed
    # form. One step per sample at 8192 Hz leaves (ωΔt)²-sized errors (Wilson-θ 4e-4, Newmark
    # 1.8e-4 of the amplitude), which steps 1-3 turn into tyre forces (S − m_a ÿ_a)
    car = TRUCK
    exact, om, dt, t = _hop(car)
    ww = np.stack([1e-3 * np.sin(om * t)] * 2, axis=1)
    wr = np.stack([1e-3 * om * np.cos(om * t)] * 2, axis=1)
    x0 = np.concatenate([exact.imag, om * exact.real, -(om**2) * exact.imag])
    solver = VehicleSolver(car, make_integrator(integrator, dt))
    acc = car.axle_accelerations(solver.solve(ww, wr, x0)[:, 8:])
    coef = np.linalg.lstsq(np.stack([np.sin(om * t), np.cos(om * t)], axis=1), acc, rcond=None)[0]
    expected = -(om**2) * exact[2:]
    np.testing.assert_array_less(np.abs(coef[0] + 1j * coef[1] - expected) / np.abs(expected), 5e-5)
    # the paper's half-car keeps one step per sample (its committed studies are unchanged)
    assert VehicleSolver(HalfCar.paper(), make_integrator(integrator, dt)).substeps == 1


def test_steps_1_3_on_exact_samples_of_the_hop_recover_the_road_to_fourth_order() -> None:
    # the closed-form steady state on a rigid road at 20 Hz, its axle accelerations sampled
    # exactly at 8192 Hz: the linear-acceleration rule alone leaves (ωΔt)²/12 of the axle motion
    # (9.8e-5 of the road here: w = y_a − F_t/K_t is small beside y_a at the hop)
    car = dataclasses.replace(TRUCK, sensors="axle")
    exact, om, dt, t = _hop(car)
    acc = np.imag(-(om**2) * exact[2:] * np.exp(1j * om * t)[:, None])
    motion = car.wheel_motion(acc, dt, np.concatenate([exact.imag, om * exact.real]), 9.81)
    err = motion.wheel_displacement - 1e-3 * np.sin(om * t)[:, None]
    # its harmonic part (an affine drift from the initial state is the linear correction's)
    basis = np.stack([np.sin(om * t), np.cos(om * t), np.ones_like(t), t], axis=1)
    coef = np.linalg.lstsq(basis, err, rcond=None)[0]
    np.testing.assert_array_less(np.abs(coef[0] + 1j * coef[1]), 1e-5 * 1e-3)


def _crossing(car: HalfCarAxles, span_preset: str, speed: float, **kw: object) -> tuple[AxleRecord, Bridge]:
    bridge = dataclasses.replace(Bridge.preset(span_preset), damping_ratio=0.021)
    sc = Scenario(bridge=bridge, vehicle=car, speed=speed, approach=60.0, run_out=5.0, **kw)  # type: ignore[arg-type]
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=40.0, run_out=4.0)
    return rec, bridge


@pytest.mark.parametrize("sensors", ["axle", "body"])
def test_steps_1_to_3_recover_the_damping_from_another_integrators_data(sensors: str) -> None:
    # honest data: Newmark's average acceleration simulates, the identification knows nothing of it
    car = dataclasses.replace(TRUCK, sensors=sensors)
    rec, bridge = _crossing(car, "25m", 17.0, integrator="newmark")
    est = identify_damping(rec, car, bridge, options=IdentificationOptions(objective="r_error"))
    assert est.damping_refined == pytest.approx(0.021, rel=0.01)


def test_the_body_s_free_vibration_is_fitted_on_the_approach_not_assumed(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # axle sensors: a wrong initial body state would leave a 1-4 Hz free vibration in the forces
    rec, bridge = _crossing(TRUCK, "15m", 14.0)
    est = identify_damping(rec, TRUCK, bridge, options=IdentificationOptions(objective="r_error"))
    assert est.damping_refined == pytest.approx(0.021, rel=0.01)
    monkeypatch.setattr(HalfCarAxles, "transient_basis", None)  # the mutant: nothing fitted
    off = identify_damping(rec, TRUCK, bridge, options=IdentificationOptions(objective="r_error"))
    assert abs(off.damping_refined / 0.021 - 1.0) > 0.05


def test_configuration_keys_build_the_model_and_bad_sensors_are_named() -> None:
    sc = Scenario.from_dict(
        {
            "vehicle.model": "half_car_axles",
            "vehicle.axle_mass1": 650.0,
            "vehicle.axle_mass2": 1050.0,
            "vehicle.kt1": 3.2e6,
            "vehicle.kt2": 6.6e6,
            "vehicle.ct1": 100.0,
            "vehicle.k1": 3.1e6,
            "vehicle.sensors": "body",
            "vehicle.front_axle_load": 70000.0,
            "vehicle.rear_axle_load": 110000.0,
            "vehicle.wheelbase": 3.4,
        }
    )
    car = sc.vehicle
    assert isinstance(car, HalfCarAxles)
    assert (car.sensors, car.ct1, car.ct2, car.kt2) == ("body", 100.0, 0.0, 6.6e6)
    p1, p2 = car.static_axle_loads(sc.gravity)
    assert p1 == pytest.approx(70000.0, rel=1e-12)
    assert p2 == pytest.approx(110000.0, rel=1e-12)
    with pytest.raises(ConfigError, match=r"vehicle.sensors.*'axle', 'body'"):
        Scenario.from_dict({"vehicle.model": "half_car_axles", "vehicle.sensors": "roof"})
    with pytest.raises(ConfigError, match=r"vehicle\.model must be one of 'half_car', 'half_car_axles'"):
        Scenario.from_dict({"vehicle.model": "quarter_car"})


AXLE_CONFIG = """/**:
  ros__parameters:
    speed: 21.0
    approach: 70.0
    bridge:
      span: 22.0
      youngs_modulus: 3.5e10
      second_moment: 1.2
      mass_per_length: 21000.0
      damping_ratio: 0.026
    vehicle:
      model: half_car_axles
      body_mass: 15800.0
      pitch_inertia: 61000.0
      d1: 2.1
      d2: 1.3
      k1: 3.1e6
      k2: 9.0e6
      c1: 12000.0
      c2: 24000.0
      axle_mass1: 650.0
      axle_mass2: 1050.0
      kt1: 3.2e6
      kt2: 6.6e6
      sensors: {sensors}
"""


@pytest.mark.parametrize("sensors", ["axle", "body"])
def test_a_bag_of_a_4dof_vehicle_with_epoch_stamps_is_identified_as_the_api_does(
    sensors: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    conf = tmp_path / "vehicle.yaml"
    conf.write_text(AXLE_CONFIG.format(sensors=sensors))
    cfg = PipelineConfig.from_file(conf)
    assert isinstance(cfg.scenario.vehicle, HalfCarAxles)
    assert cfg.scenario.vehicle.sensors == sensors
    crossing = simulate_crossing(cfg.scenario.replace(integrator="newmark"))
    drive = drive_messages(crossing, bridge_start=cfg.bridge_start, t0_ns=1_800_000_000 * 10**9)
    write_drive_bag(tmp_path / "bag", [drive], namespace=cfg.namespace)
    assert vbi(["identify", str(tmp_path / "bag"), "--config", str(conf), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    (row,) = out["crossings"]
    ((_, api),) = identify_bag(tmp_path / "bag", cfg)
    est = row["estimate"]
    assert est["damping_refined"] == pytest.approx(api.damping_refined, rel=1e-12)
    assert est["damping_refined"] == pytest.approx(0.026, rel=0.05)


def test_the_transient_basis_is_the_free_vibration_that_steps_1_3_give() -> None:
    # closed form (the body's modes) against the recurrence of wheel_motion from unit states
    n, dt = 4000, 1.0 / 8192.0
    w, force = TRUCK.transient_basis(n, dt)
    for k, j in enumerate((0, 1, 4, 5)):
        state = np.zeros(8)
        state[j] = 1.0
        m = TRUCK.wheel_motion(np.zeros((n, 2)), dt, state, 9.81)
        np.testing.assert_allclose(m.wheel_displacement, w[k], rtol=0, atol=1e-10 * np.abs(w[k]).max())
        np.testing.assert_allclose(m.tyre_force, force[k], rtol=0, atol=1e-10 * np.abs(force[k]).max())
    assert dataclasses.replace(TRUCK, sensors="body").transient_basis(n, dt)[0].shape == (0, n, 2)


@pytest.mark.parametrize("sensors", ["axle", "body"])
def test_the_approach_calibration_finds_suspension_and_tyres_of_a_4dof_vehicle(sensors: str) -> None:
    truth = dataclasses.replace(TRUCK, sensors=sensors)
    wrong = {"k1": 1.05, "k2": 0.95, "c1": 0.8, "c2": 1.2, "kt1": 1.1, "kt2": 0.9}
    rec, bridge = _crossing(truth, "15m", 19.0, integrator="newmark")
    fit = calibrate_vehicle(rec, with_factors(truth, wrong))
    assert fit.ok
    assert set(fit.fit) == {"k1", "k2", "c1", "c2", "inertia", "kt1", "kt2", "distance_factor"}
    for name, factor in wrong.items():  # the fit undoes the configuration's error
        tol = 0.01 if name[0] == "k" else 0.1
        assert fit.factors[name] * factor == pytest.approx(1.0, abs=tol), name
    est = identify_calibrated(rec, with_factors(truth, wrong), bridge)
    assert est.calibration.status == "calibrated"
    assert est.calibration.kt1_factor * wrong["kt1"] == pytest.approx(1.0, abs=0.01)
    assert est.damping_refined == pytest.approx(0.021, rel=0.03)


@pytest.mark.parametrize(("sensors", "ct"), [("axle", 0.0), ("body", 300.0)])
def test_the_noise_transfer_is_the_steady_state_of_steps_1_3(sensors: str, ct: float) -> None:
    # the likelihood's closed-form noise floor (Laplace domain) against the time-domain inversion
    car = dataclasses.replace(TRUCK, sensors=sensors, ct1=ct)
    fs = 8192.0
    t = np.arange(int(20.0 * fs)) / fs
    tail = t > 16.0  # the body's free vibration from the start has died out
    for f in (3.0, 12.0):
        om = 2 * np.pi * f
        g = car.noise_transfer(np.array([1j * om]))[0]
        for ch in (0, 1):
            acc = np.zeros((t.size, 2))
            acc[:, ch] = np.cos(om * t)
            w = car.wheel_motion(acc, 1.0 / fs, np.zeros(8), 9.81).wheel_displacement[tail]
            tt = t[tail]
            basis = np.stack([np.cos(om * tt), np.sin(om * tt), np.ones_like(tt), tt], axis=1)
            coef = np.linalg.lstsq(basis, w, rcond=None)[0]  # w = Re(G e^{iωt}) + a drift
            np.testing.assert_allclose(coef[0] - 1j * coef[1], g[:, ch], rtol=5e-4, atol=0)


def test_the_tyre_footprint_averages_the_road_as_the_closed_form_sinc(tmp_path: Path) -> None:
    # a sine of wavelength λ averaged over a patch of length l keeps sin(π l/λ)/(π l/λ) of it
    lam, length, amp = 0.8, 0.3, 2e-3
    x = np.arange(-150.0, 150.0, 0.002)
    (tmp_path / "sine.txt").write_text(
        "\n".join(f"{a:.4f} {amp * np.sin(2 * np.pi * a / lam):.9e}" for a in x)
    )
    base = Scenario.from_dict(
        {"road.kind": "file", "road.file": str(tmp_path / "sine.txt"), "approach": 20.0, "run_out": 1.0}
    )
    point = simulate_crossing(base.replace(speed=25.0))
    patch = simulate_crossing(base.replace(speed=25.0, tyre_footprint=length))
    ratio = np.abs(patch.profile).max() / np.abs(point.profile).max()
    expected = np.sin(np.pi * length / lam) / (np.pi * length / lam)
    assert ratio == pytest.approx(expected, rel=2e-3)


def test_the_cached_transient_basis_is_the_computed_one_read_only_and_per_model() -> None:
    """Every stage of a crossing asks for the body's free vibration again: it is computed once per
    model, length and step, bit for bit what the computation gives, and cannot be changed."""
    truck = HalfCarAxles.two_axle_truck()
    w, force = truck.transient_basis(512, 1.0 / 8192.0)
    w_ref, force_ref = truck._transient_basis(512, 1.0 / 8192.0)
    np.testing.assert_array_equal(w, w_ref)
    np.testing.assert_array_equal(force, force_ref)
    assert truck.transient_basis(512, 1.0 / 8192.0)[0] is w
    with pytest.raises(ValueError, match="read-only"):
        w[0, 0, 0] = 1.0
    stiffer = with_factors(truck, {"k1": 1.01})
    assert not np.array_equal(stiffer.transient_basis(512, 1.0 / 8192.0)[0], w)


def _direct_drift(inv: ProfileInversion, w_v: np.ndarray) -> np.ndarray:
    """The approach-road drift fit of :meth:`ProfileInversion.linear_correction` computed from
    scratch (every bracket searched again), as before the fit's geometry was kept."""
    approach, xf, xr = inv._approach_samples(), inv.x[:, 0], inv.x[:, 1]
    ends, t = np.array([0.0, inv.span]), inv.record.elapsed
    delta = _interp(ends, xf, w_v[..., 0]) - _interp(ends, xr, w_v[..., 1])
    x_app = xf[approach]
    d_app = w_v[..., approach, 0] - _interp(x_app, xr, w_v[..., 1])
    g_cols = [np.ones(x_app.size), t[approach], np.interp(x_app, xr, t)]
    g_cols += [hk[approach, 0] - _interp(x_app, xr, hk[:, 1]) for hk in inv.transient]
    h_cols = [np.ones(2), *inv._support_times()]
    h_cols += [_interp(ends, xf, hk[:, 0]) - _interp(ends, xr, hk[:, 1]) for hk in inv.transient]
    g, hm = np.stack(g_cols, axis=1), np.stack(h_cols, axis=1)
    kkt = np.block([[2.0 * g.T @ g, hm.T], [hm, np.zeros((2, 2))]])
    rhs = np.concatenate([2.0 * d_app @ g, delta], axis=-1)
    sol = np.linalg.lstsq(kkt, rhs.reshape(-1, g.shape[1] + 2).T, rcond=None)[0][: g.shape[1]]
    return np.asarray(sol.T.reshape(*rhs.shape[:-1], g.shape[1]))


def test_the_kept_drift_fit_geometry_gives_the_direct_fit_s_coefficients_bit_for_bit() -> None:
    """The position search and the bootstrap correct many records at the same positions: the
    fit's geometry (brackets, G, the KKT matrix) is computed once, the coefficients unchanged."""
    rec, bridge = _crossing(TRUCK, "15m", 25.0)
    inv = ProfileInversion(rec, TRUCK, bridge.span)
    assert inv.uses_approach
    assert inv.transient.shape[0] == 4
    noise = np.random.default_rng(5).standard_normal((3, *inv.w_v.shape)) * 1e-4
    for w_v in (inv.w_v, inv.w_v + noise):  # one record, then three stacked
        np.testing.assert_array_equal(inv._drift_coefficients(w_v), _direct_drift(inv, w_v))
    assert inv._drift_system() is inv._drift_system()

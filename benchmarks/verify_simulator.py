"""Prints the simulator's verification results against closed forms, as a markdown table.

    .venv/bin/python benchmarks/verify_simulator.py

Each row: the check, its goal, and the number measured now. The same checks, with pass/fail
thresholds, are in tests/ (test_beam, test_vehicle, test_wilson, test_road, test_interaction).
"""

from __future__ import annotations

import numpy as np
import scipy.signal

from vbi_core import (
    WILSON_THETA,
    Bridge,
    FEBeam,
    HalfCar,
    RoadSpec,
    Scenario,
    WilsonTheta,
    iso8608_profile,
    iso8608_psd,
    simulate_crossing,
)
from vbi_core.dynamics.reference import midspan_influence_line, moving_force_deflection
from vbi_core.simulation.interaction import ModalBeamSolver, VehicleSolver

rows: list[tuple[str, str, str]] = []


def row(check: str, goal: str, measured: str) -> None:
    rows.append((check, goal, measured))


def beams() -> None:
    for preset, f_paper in (("15m", 5.66), ("25m", 4.09), ("35m", 3.01)):
        b = Bridge.preset(preset)
        f_fe = FEBeam(b).natural_frequencies()[:2]
        err = [abs(f_fe[i] / b.analytical_frequency(i + 1) - 1) for i in range(2)]
        row(
            f"beam {preset}: f1, f2 (20 elements) vs closed form",
            f"f1 = {f_paper} Hz, within 0.1 %",
            f"{f_fe[0]:.4f} / {f_fe[1]:.3f} Hz, error {100 * err[0]:.1e} % / {100 * err[1]:.1e} %",
        )


def vehicles() -> None:
    for name, car, goal in (
        ("Table 1", HalfCar.paper(), "2.39 / 3.18 Hz"),
        ("matched", HalfCar.frequency_matched(), "4.61 / 5.66 Hz"),
    ):
        f = car.natural_frequencies()
        row(f"vehicle {name}: pitch / bounce", goal, f"{f[0]:.3f} / {f[1]:.3f} Hz")
    p = HalfCar.paper().static_axle_loads()
    row("static axle loads (g = 9.806)", "61778 / 114730 N", f"{p[0]:.0f} / {p[1]:.0f} N")


def fryba() -> None:
    fs = 8192.0
    worst = 0.0
    for damping in (1e-9, 0.05):
        for speed in (20.0, 60.0):
            b = Bridge.preset("25m", damping_ratio=damping)
            t = np.arange(int(b.span / speed * fs) + 2) / fs
            x = (t * speed - speed / fs)[:, None]
            on = (x[:, 0] >= 0) & (x[:, 0] <= b.span)
            _, _, mid = ModalBeamSolver(FEBeam(b), WilsonTheta(1 / fs), x, speed).solve(
                np.where(on, 100e3, 0.0)[:, None]
            )
            ref = moving_force_deflection(b, 100e3, speed, np.clip(t - 1 / fs, 0, None), b.span / 2)
            worst = max(worst, np.abs(-mid[on] - ref[on]).max() / np.abs(ref[on]).max())
    row("moving force vs Frýba series (25 m; ξ 0, 5 %; 20, 60 m/s)", "< 1 % of peak", f"{100 * worst:.3f} %")


def influence_line() -> None:
    b = Bridge.preset("15m")
    sc = Scenario(bridge=b, road=RoadSpec(kind="smooth"), speed=1.0, approach=5.0, sampling_rate=1024.0)
    cr = simulate_crossing(sc)
    p1, p2 = sc.vehicle.static_axle_loads(sc.gravity)
    static = p1 * midspan_influence_line(b, cr.position) + p2 * midspan_influence_line(
        b, cr.position - sc.vehicle.wheelbase
    )
    err = np.abs(-cr.midspan_displacement - static).max() / static.max()
    row("1 m/s crossing, smooth road, vs static influence line", "< 1 % of peak", f"{100 * err:.3f} %")


def wilson() -> None:
    def root(theta: float, om_dt: float) -> complex:
        a, _, _ = WilsonTheta(1.0, theta).operator([[1.0]], [[0.0]], [[om_dt**2]])
        ev = np.linalg.eigvals(a)
        return complex(ev[np.argmax(np.abs(ev.imag))])

    for ratio in (0.01, 0.05, 0.1):
        lam = root(WILSON_THETA, 2 * np.pi * ratio)
        pe = 2 * np.pi * ratio / abs(np.angle(lam)) - 1
        ad = -np.log(abs(lam)) / abs(np.angle(lam))
        row(
            f"Wilson-θ Δt/T = {ratio}: period elongation, algorithmic damping",
            "(report)",
            f"{100 * pe:.3f} %, {100 * ad:.4f} %",
        )

    def rho(theta: float, om: float) -> float:
        a, _, _ = WilsonTheta(1.0, theta).operator([[1.0]], [[0.0]], [[om**2]])
        return float(np.abs(np.linalg.eigvals(a)).max())

    rmax = max(rho(WILSON_THETA, om) for om in np.logspace(-3, 6, 300))
    row("Wilson-θ spectral radius, Ω = 1e-3 … 1e6", "≤ 1 (unconditionally stable)", f"max {rmax:.9f}")
    best = min(np.linspace(1.40, 1.44, 401), key=lambda th: rho(float(th), 1e7))
    row("θ minimising ρ(Ω → ∞)", "1.420815 (Hilber)", f"{best:.4f}")
    # second order on an SDOF free vibration
    om, xi = 2 * np.pi * 3.0, 0.05
    errs = []
    for n in (200, 400, 800):
        dt = 1.0 / n
        res = WilsonTheta(dt).integrate(
            [[1.0]], [[2 * xi * om]], [[om**2]], np.zeros((n + 1, 1)), [1.0], [0.0]
        )
        t = np.arange(n + 1) * dt
        wd = om * np.sqrt(1 - xi**2)
        ex = np.exp(-xi * om * t) * (np.cos(wd * t) + xi * om / wd * np.sin(wd * t))
        errs.append(np.abs(res.u[:, 0] - ex).max())
    row(
        "SDOF error order (halving Δt)",
        "2",
        f"{np.log2(errs[0] / errs[1]):.3f}, {np.log2(errs[1] / errs[2]):.3f}",
    )


def iso8608() -> None:
    for cls in ("A", "C"):
        psds = []
        for seed in range(16):
            prof = iso8608_profile(cls, 0.0, 400.0, seed=seed)
            freq, pxx = scipy.signal.welch(prof.elevation, fs=1.0 / prof.dx, nperseg=2**14)
            psds.append(pxx)
        mean = np.mean(psds, axis=0)
        band = (freq >= 0.05) & (freq <= 3.0)
        slope = np.polyfit(np.log(freq[band]), np.log(mean[band]), 1)[0]
        level = np.exp(np.mean(np.log(mean[band] / iso8608_psd(freq[band], cls))))
        row(
            f"ISO 8608 class {cls}, 16 profiles: PSD slope, level / class value",
            "-2 ± 0.05, 1 ± 0.1",
            f"{slope:.3f}, {level:.3f}",
        )


def coupling() -> None:
    sc = Scenario(road=RoadSpec(road_class="A", seed=3), approach=10.0)
    base = simulate_crossing(sc)
    row(
        "coupling iterations, last change (15 m, 20 m/s)",
        "≤ 0.01 %",
        f"{base.iterations}, {100 * base.max_change:.1e} %",
    )
    fine = simulate_crossing(
        sc.replace(
            sampling_rate=2 * sc.sampling_rate,
            bridge=Bridge.preset("15m", n_elements=2 * sc.bridge.n_elements),
        )
    )
    w = base.window
    acc = np.abs(fine.acceleration[::2][w] - base.acceleration[w]).max() / np.abs(base.acceleration[w]).max()
    wb = (
        np.abs(fine.bridge_displacement[::2][w] - base.bridge_displacement[w]).max()
        / np.abs(base.bridge_displacement[w]).max()
    )
    row(
        "Δt/2 and 2× elements: change of axle acc., of w_b",
        "< 1 % of peak",
        f"{100 * acc:.3f} %, {100 * wb:.3f} %",
    )
    loop = simulate_crossing(sc.replace(approach=4.0), method="loop")
    fast = simulate_crossing(sc.replace(approach=4.0))
    d = np.abs(fast.acceleration - loop.acceleration).max() / np.abs(loop.acceleration).max()
    row("fast path vs step-by-step loop, axle accelerations", "< 1e-8 of peak", f"{d:.1e}")
    diffs = []
    for factor in (100.0, 1000.0):
        cr = simulate_crossing(sc.replace(bridge=Bridge.preset("15m", stiffness_factor=factor)))
        x = np.stack([cr.position, cr.position - sc.vehicle.wheelbase], axis=1)
        prof = sc.road.build(cr.position[0] - 4.0, cr.position[-1] + 1.0)
        st = VehicleSolver(sc.vehicle, WilsonTheta(1 / sc.sampling_rate)).solve(
            prof(x), sc.speed * prof.slope(x)
        )
        alone = sc.vehicle.axle_accelerations(st[:, 4:])
        diffs.append(np.abs(cr.acceleration - alone).max() / np.abs(alone).max())
    row(
        "EJ × 100, × 1000 vs vehicle on road alone",
        "→ 0 as 1/EJ",
        f"{100 * diffs[0]:.3f} %, {100 * diffs[1]:.4f} %",
    )


def main() -> None:
    beams()
    vehicles()
    fryba()
    influence_line()
    wilson()
    iso8608()
    coupling()
    print("| check | goal | measured |")
    print("|---|---|---|")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]} |")


if __name__ == "__main__":
    main()

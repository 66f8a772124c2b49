"""Issue 24: 4-DOF crossings (axles with masses on tyres) identified through the default
calibrated chain with the 4-DOF model configured with the true vehicle, and with the equivalent
2-DOF half-car (the model-form check), on honest data (Newmark's rule simulates, the FE mesh is
twice as fine; the identifier knows neither).

Run: ``.venv/bin/python benchmarks/vehicle_axles.py [--speeds 10 20 30] [--snr 0]``. Prints one
row per crossing and a summary table (share within 3 %, wrong ``ok`` > 10 % off).

``--perturb k1+5 k2+5 c1+20 c2+20 kt1+10 kt2+10``: the *configured* 4-DOF vehicle off by those
per cents (the data from the true one; the default chain, calibration on), only the 4-DOF model
identified; each crossing's row then carries the calibrated factors' errors (the calibrated
parameter over the true one, − 1). ``--perturb-signs SEED``: each crossing draws the sign of each
named factor at random (``numpy.random.default_rng((SEED, crc32("25m 20 axle")))``, the magnitudes
given); without it the signs given hold for every crossing.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
import zlib

import numpy as np

from vbi_core import HalfCarAxles
from vbi_core.config.scenario import Scenario
from vbi_core.identification.calibration.chain import identify_calibrated
from vbi_core.identification.record import AxleRecord
from vbi_core.models.bridge import Bridge
from vbi_core.models.vehicle_model import with_factors
from vbi_core.simulation.interaction import simulate_crossing
from vbi_core.studies.vehicle_form import ISSUE_TRUCK

#: The issue's test vehicle (one definition, the vehicle-form study's).
ISSUE_VEHICLE = ISSUE_TRUCK


def scaled_vehicle(axle_scale: float, tyre_scale: float) -> HalfCarAxles:
    """The issue's vehicle with lighter axles and stiffer tyres, each axle's series stiffness kept
    (``1/K = 1/K_eq − 1/Kt``) and the body carrying the rest of the 18 t."""
    v = ISSUE_VEHICLE
    kt = (v.kt1 * tyre_scale, v.kt2 * tyre_scale)
    series = (2e6, 5e6)
    m = (v.axle_mass1 * axle_scale, v.axle_mass2 * axle_scale)
    return dataclasses.replace(
        v,
        axle_mass1=m[0],
        axle_mass2=m[1],
        body_mass=18000.0 - m[0] - m[1],
        kt1=kt[0],
        kt2=kt[1],
        k1=1.0 / (1.0 / series[0] - 1.0 / kt[0]),
        k2=1.0 / (1.0 / series[1] - 1.0 / kt[1]),
    )


def parse_perturbation(specs: list[str]) -> dict[str, float]:
    """``["k1+5", "c2-20"]`` → ``{"k1": 0.05, "c2": -0.2}`` (signed fractions)."""
    out: dict[str, float] = {}
    for spec in specs:
        cut = max(spec.rfind("+"), spec.rfind("-"))
        if cut <= 0:
            raise SystemExit(f"--perturb wants NAME+PCT or NAME-PCT, e.g. k1+5 (got {spec!r})")
        name, pct = spec[:cut], float(spec[cut:])
        if name not in HalfCarAxles.calibration_fields:
            raise SystemExit(f"--perturb: {name!r} is none of {', '.join(HalfCarAxles.calibration_fields)}")
        out[name] = pct / 100.0
    return out


def perturbed(
    car: HalfCarAxles, perturb: dict[str, float], signs_seed: int | None, crossing: str
) -> tuple[HalfCarAxles, dict[str, float]]:
    """The configured vehicle (``car`` off by ``perturb``, random signs drawn for the crossing
    named ``crossing`` with ``signs_seed``) and the fractions applied."""
    applied = dict(perturb)
    if signs_seed is not None:
        rng = np.random.default_rng((signs_seed, zlib.crc32(crossing.encode())))
        applied = {n: abs(f) * float(rng.choice([-1.0, 1.0])) for n, f in perturb.items()}
    return with_factors(car, {n: 1.0 + f for n, f in applied.items()}), applied


def factor_errors(est: object, configured: HalfCarAxles, truth: HalfCarAxles) -> dict[str, float]:
    """Each calibrated parameter over the true one, − 1 (the calibration's factors are relative
    to the configured vehicle), for the suspension, the tyres and the pitch inertia."""
    cal = est.calibration  # type: ignore[attr-defined]
    out = {}
    for name, field in HalfCarAxles.calibration_fields.items():
        factor = getattr(cal, f"{name}_factor", None)
        if factor is not None:
            out[name] = float(factor) * getattr(configured, field) / getattr(truth, field) - 1.0
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spans", nargs="+", default=["15m", "25m", "35m"])
    ap.add_argument("--speeds", nargs="+", type=float, default=[10.0, 15.0, 20.0, 25.0, 30.0])
    ap.add_argument("--sensors", nargs="+", default=["axle", "body"])
    ap.add_argument("--snr", type=float, default=0.0)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument(
        "--axle-scale", type=float, default=1.0, help="multiplies both axle masses (model-form study)"
    )
    ap.add_argument(
        "--tyre-scale",
        type=float,
        default=1.0,
        help="multiplies both tyre stiffnesses; the suspension keeps each axle's series stiffness",
    )
    ap.add_argument("--footprint", type=float, default=0.0, help="simulated tyre contact length [m]")
    ap.add_argument("--perturb", nargs="*", default=[], help="configured vehicle off, e.g. k1+5 c1-20 kt1+10")
    ap.add_argument("--perturb-signs", type=int, default=None, help="seed: random signs per crossing")
    args = ap.parse_args()
    if args.perturb:
        run_perturbed(
            args, scaled_vehicle(args.axle_scale, args.tyre_scale), parse_perturbation(args.perturb)
        )
        return
    base = scaled_vehicle(args.axle_scale, args.tyre_scale)
    print(
        f"axles {base.axle_mass1:.0f} / {base.axle_mass2:.0f} kg, tyres {base.kt1:.3g} / {base.kt2:.3g} N/m, "
        f"simulated tyre footprint {args.footprint:g} m (identified as a point contact)"
    )
    rows: list[tuple[str, float, str, float, str]] = []
    print("| span | speed | sensors | 4-DOF model | status | 2-DOF model | status | s |")
    print("|---|---|---|---|---|---|---|---|")
    for span in args.spans:
        bridge = Bridge.preset(span)
        for v in args.speeds:
            for sensors in args.sensors:
                car = dataclasses.replace(base, sensors=sensors)
                rec = honest_record(bridge, car, v, args)
                t = time.perf_counter()
                e4 = identify_calibrated(rec, car, bridge)
                dt4 = time.perf_counter() - t
                e2 = identify_calibrated(rec, car.equivalent_half_car(), bridge)
                err4 = 100 * (e4.damping_refined / bridge.damping_ratio - 1)
                err2 = 100 * (e2.damping_refined / bridge.damping_ratio - 1)
                rows.append((sensors, err4, e4.status, err2, e2.status))
                print(
                    f"| {span} | {v:g} | {sensors} | {err4:+.2f} % | {e4.status} | {err2:+.1f} % | "
                    f"{e2.status} | {dt4:.2f} |",
                    flush=True,
                )
    print()
    print("| sensors | model | within 3 % | wrong ok (> 10 % off) | mean abs error |")
    print("|---|---|---|---|---|")
    for sensors in args.sensors:
        sel = [r for r in rows if r[0] == sensors]
        for name, ei, si in (("half_car_axles", 1, 2), ("half_car (2-DOF)", 3, 4)):
            errs = np.array([float(r[ei]) for r in sel])
            stats = [str(r[si]) for r in sel]
            wrong = int(np.sum((np.array(stats) == "ok") & (np.abs(errs) > 10)))
            print(
                f"| {sensors} | {name} | {np.sum(np.abs(errs) <= 3)}/{len(sel)} | {wrong} | "
                f"{np.mean(np.abs(errs)):.2f} % |"
            )


def honest_record(bridge: Bridge, car: HalfCarAxles, speed: float, args: argparse.Namespace) -> AxleRecord:
    """A crossing of ``car`` simulated by Newmark's rule on a mesh twice as fine."""
    truth = dataclasses.replace(bridge, n_elements=2 * bridge.n_elements)
    sc = Scenario(
        bridge=truth, vehicle=car, speed=speed, approach=70.0, run_out=5.0, integrator="newmark",
        tyre_footprint=args.footprint, snr=args.snr, noise_seed=args.seed,
    )  # fmt: skip
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=50.0, run_out=4.0)
    return rec


def run_perturbed(args: argparse.Namespace, base: HalfCarAxles, perturb: dict[str, float]) -> None:
    """The 4-DOF model configured off by ``perturb``: ξ's error, status and the calibrated factors."""
    names = [n for n in HalfCarAxles.calibration_fields if n != "mass"]
    print(
        f"configured off by {perturb} (signs {'seeded ' + str(args.perturb_signs) if args.perturb_signs is not None else 'as given'})"
    )
    print(
        "| span | speed | sensors | configured off [%] | ξ error | status | "
        + " | ".join(f"{n} err" for n in names)
        + " | s |"
    )
    print("|---" * (7 + len(names)) + "|")
    rows: list[tuple[str, float, str, dict[str, float]]] = []
    for span in args.spans:
        bridge = Bridge.preset(span)
        for v in args.speeds:
            for sensors in args.sensors:
                car = dataclasses.replace(base, sensors=sensors)
                name = f"{span} {v:g} {sensors}"
                configured, applied = perturbed(car, perturb, args.perturb_signs, name)
                rec = honest_record(bridge, car, v, args)
                t = time.perf_counter()
                est = identify_calibrated(rec, configured, bridge)
                dt = time.perf_counter() - t
                err = 100 * (est.damping_refined / bridge.damping_ratio - 1)
                fe = factor_errors(est, configured, car)
                rows.append((sensors, err, est.status, fe))
                off = " ".join(f"{n}{100 * f:+.0f}" for n, f in applied.items())
                print(
                    f"| {span} | {v:g} | {sensors} | {off} | {err:+.2f} % | {est.status} | "
                    + " | ".join(f"{fe[n]:+.1e}" for n in names)
                    + f" | {dt:.1f} |",
                    flush=True,
                )
    print()
    print(
        "| sensors | crossings | within 3 % | mean abs error | ok | wrong ok (> 10 % off) | "
        "largest |K error| | largest |C error| | largest |Kt error| | largest |inertia error| |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for sensors in args.sensors:
        sel = [r for r in rows if r[0] == sensors]
        errs = np.array([r[1] for r in sel])
        ok = np.array([r[2] == "ok" for r in sel])
        big = {
            g: max(abs(r[3][n]) for r in sel for n in members)
            for g, members in (
                ("K", ("k1", "k2")),
                ("C", ("c1", "c2")),
                ("Kt", ("kt1", "kt2")),
                ("I", ("inertia",)),
            )
        }
        print(
            f"| {sensors} | {len(sel)} | {np.sum(np.abs(errs) <= 3)}/{len(sel)} | {np.mean(np.abs(errs)):.2f} % | "
            f"{int(ok.sum())} | {int(np.sum(ok & (np.abs(errs) > 10)))} | {big['K']:.1e} | {big['C']:.1e} | "
            f"{big['Kt']:.1e} | {big['I']:.1e} |"
        )


if __name__ == "__main__":
    main()

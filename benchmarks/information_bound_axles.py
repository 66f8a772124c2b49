"""Issue 24: the Cramér-Rao bound of ξ for the 4-DOF truck (sensors on the axles, on the body)
and for its 2-DOF form, beside the default chain's errors on the same noisy records.

    .venv/bin/python benchmarks/information_bound_axles.py [--forms 2-DOF "4-DOF axle"] \\
        [--spans 15m 25m 35m] [--speeds 12 20 28] [--snrs 50 20] [--draws 1000] [--no-chain] \\
        [--out runs.json]
    .venv/bin/python benchmarks/information_bound_axles.py --summary runs1.json runs2.json
    .venv/bin/python benchmarks/information_bound_axles.py --check 25m 20 "4-DOF axle" --seeds 40

The bound is :mod:`information_bound`'s (its functions): the Fisher information of ξ in
``y = T d`` (the wheels' profile difference over the bridge after steps 1-5, band-limited and
resampled by ``T``) with the noise covariance of pure-noise records through steps 1-5 (the
accelerations low-passed at :data:`LOWPASS`, as there), the vehicle (and its sensors), the
wheels' positions and the initial state known; a 4-DOF vehicle's
body free vibration fitted as the identification does (its ``transient_basis``, on the approach
road and the supports). The data: the vehicle-form study's vehicles (:data:`ISSUE_TRUCK` and its
``equivalent_half_car``, the 2-DOF data), class A road, Newmark on a mesh twice as fine, noise
``σ = std(true on-bridge acceleration)/SNR`` per accelerometer (the simulator's ``snr``, each data
set its own), seeds ``100 + k`` as ``vehicle_axles_noise.py``. ``∂μ/∂ξ`` is taken on the
noise-free record (the mean's derivative). Σ is computed once per crossing
at the first SNR and scaled by ``(SNR_1/SNR)²`` (steps 1-5 are linear in the noise; the record at
another SNR is the same draw scaled).

Printed per data form and SNR: the bound's mean absolute error (``sqrt(2/π) I^−½``, in % of ξ),
what the oracle GLS with that Σ achieves (the entrance, vehicle and initial state known), and
what the default chain (``identify_calibrated`` configured with the true vehicle: calibration,
position search, ``whittle``) achieves; then each 4-DOF form's ratio to the 2-DOF form.

``--check``: the bound against the scatter of the GLS oracle over ``--seeds`` noisy records of one
crossing (noise added to the noise-free record by the simulator's own :func:`add_noise`, seeds
1000 + k, independent of the draws behind Σ), with the mean of ``‖whitened residual‖²/dim y`` at
the true ξ (1 if Σ is the noise's covariance and the model exact).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from information_bound import fisher, gls_estimate
from numpy.typing import NDArray

from vbi_core import AxleRecord, IdentificationOptions
from vbi_core.config.scenario import Scenario
from vbi_core.identification.calibration.chain import identify_calibrated
from vbi_core.identification.calibration.options import CalibrationOptions
from vbi_core.identification.inversion import ProfileInversion
from vbi_core.identification.likelihood import WhittleLikelihood
from vbi_core.identification.options import LikelihoodOptions
from vbi_core.identification.response import BridgeResponse
from vbi_core.models.bridge import Bridge
from vbi_core.models.measurement import add_noise
from vbi_core.simulation.crossing import Crossing
from vbi_core.simulation.interaction import simulate_crossing
from vbi_core.studies.vehicle_form import DATA_FORMS, ISSUE_TRUCK

XI = 0.03  # the presets' ξ (information_bound's vu.XI)
#: Mean |error| in % of ξ per standard deviation of an unbiased Gaussian estimator.
MAE = math.sqrt(2.0 / math.pi) * 100.0 / XI
#: Low-pass of the accelerations before steps 1-3 [Hz] (``information_bound``'s 100 Hz; without it
#: the body-sensor path's kHz noise, ``m_a s̈ / K_t``, leaks into ``y`` at the filter's edges).
LOWPASS = 100.0


def vehicle(form: str) -> Any:
    """The vehicle of a data form (the vehicle-form study's), configured as it drives."""
    if form == "2-DOF":
        return ISSUE_TRUCK.equivalent_half_car()
    return dataclasses.replace(ISSUE_TRUCK, sensors="axle" if form == "4-DOF axle" else "body")


def simulate(span: str, speed: float, form: str, snr: float, seed: int) -> Crossing:
    """An honest crossing (``vehicle_axles_noise.run``'s: Newmark, mesh × 2, 70 m approach)."""
    bridge = Bridge.preset(span)
    sc = Scenario(
        bridge=dataclasses.replace(bridge, n_elements=2 * bridge.n_elements), vehicle=vehicle(form),
        speed=speed, approach=70.0, run_out=5.0, integrator="newmark", snr=snr, noise_seed=seed,
    )  # fmt: skip
    return simulate_crossing(sc)


def record(cr: Crossing, noise: Any) -> tuple[AxleRecord, Any]:
    """The record of ``cr`` with ``noise`` (n, 2) [m/s²] added to its true accelerations."""
    noisy = dataclasses.replace(cr, measured_acceleration=cr.acceleration + noise)
    return AxleRecord.from_crossing(noisy, approach=50.0, run_out=4.0)


def noise(cr: Crossing, snr: float, seed: int) -> tuple[Any, Any]:
    """The simulator's noise of ``cr`` at ``snr`` with ``seed`` (as ``simulate_crossing`` adds it),
    and its σ per accelerometer."""
    ref = cr.acceleration[cr.enter_index : cr.exit_index + 1]
    noisy, sigma = add_noise(cr.acceleration, snr, seed=seed, reference=ref)
    return noisy - cr.acceleration, sigma


def likelihood(rec: AxleRecord, x0: Any, form: str, span: str, sigma: Any) -> WhittleLikelihood:
    """Steps 1-5 of ``rec`` (low-passed at :data:`LOWPASS`) with the true vehicle, initial state
    and positions; σ given."""
    lk = LikelihoodOptions(n_bootstrap=0, noise_sigma=(float(sigma[0]), float(sigma[1])))
    opts = IdentificationOptions(likelihood=lk, lowpass=LOWPASS)
    bridge = Bridge.preset(span)
    inv = ProfileInversion(rec, vehicle(form), bridge.span, x0, opts)
    return WhittleLikelihood(inv, BridgeResponse(inv, bridge, opts))


def crossing(
    job: tuple[str, float, str, list[float], int, int, float, float, bool, tuple[str, ...]],
) -> list[dict[str, Any]]:
    """The bound and the estimators of one crossing at each SNR and noise seed (the chain with
    the calibration names ``fixed`` held, e.g. ``position``: the entrance known)."""
    span, speed, form, snrs, seeds, draws, cutoff, rate, chain, fixed = job
    copts = CalibrationOptions(fixed=fixed)
    out: list[dict[str, Any]] = []
    cr = simulate(span, speed, form, snrs[0], 100)
    clean, x0 = record(cr, 0.0)
    f = fisher(likelihood(clean, x0, form, span, cr.noise_sigma), draws, cutoff, rate, seed=7)
    for seed in range(seeds):
        base_noise = noise(cr, snrs[0], 100 + seed)[0]
        for snr in snrs:
            scale = snrs[0] / snr
            rec, x0 = record(cr, scale * base_noise)
            sigma = scale * cr.noise_sigma
            gls = gls_estimate(likelihood(rec, x0, form, span, sigma), f)
            t = time.perf_counter()
            est = (
                identify_calibrated(rec, vehicle(form), Bridge.preset(span), calibration=copts)
                if chain
                else None
            )
            row = {
                "span": span, "speed": speed, "form": form, "snr": snr, "seed": seed, "p": f.p,
                "bound": MAE * scale / math.sqrt(f.info), "gls": 100 * abs(gls / XI - 1),
                "chain": math.nan if est is None else 100 * abs(est.damping_refined / XI - 1),
                "status": "" if est is None else est.status, "sigma": float(np.max(sigma)),
                "signal": f.signal_rms, "noise": scale * f.noise_rms, "s": time.perf_counter() - t,
            }  # fmt: skip
            print(
                f"{span} {speed:g} m/s {form} SNR {snr:g} seed {seed}: bound {row['bound']:.2f} % "
                f"GLS {row['gls']:.2f} % chain {row['chain']:.2f} % {row['status']} (σ {row['sigma']:.3g} "
                f"m/s², dim y {f.p}, {row['s']:.0f} s)",
                flush=True,
            )
            out.append(row)
    return out


def check(span: str, speed: float, form: str, seeds: int, draws: int, cutoff: float, rate: float) -> None:
    """The bound against the GLS oracle's scatter over independent noisy records (module doc)."""
    cr = simulate(span, speed, form, 50.0, 100)
    clean, x0 = record(cr, 0.0)
    f = fisher(likelihood(clean, x0, form, span, cr.noise_sigma), draws, cutoff, rate, seed=7)
    est, chi = [], []
    for k in range(seeds):
        draw, sigma = noise(cr, 50.0, 1000 + k)
        rec, x0 = record(cr, draw)
        wl = likelihood(rec, x0, form, span, sigma)
        est.append(gls_estimate(wl, f))
        r = f.op(wl.r_error.differences(np.array([XI])))[0] @ f.chol
        chi.append(float(r @ r) / f.p)
    e = np.array(est)
    sd, sd_bound = float(np.std(e, ddof=1)), 1.0 / math.sqrt(f.info)
    print(f"## Check: {span} {speed:g} m/s {form}, SNR 50, {seeds} noisy records, {draws} draws, dim y {f.p}")
    print("| bound sd(ξ) | GLS sd(ξ) over seeds (± its 1σ) | GLS mean ξ − ξ | mean ‖r‖²/dim y at true ξ |")
    print("|---|---|---|---|")
    print(
        f"| {100 * sd_bound / XI:.2f} % | {100 * sd / XI:.2f} % (± {100 * sd / XI / math.sqrt(2 * (seeds - 1)):.2f}) "
        f"| {100 * (e.mean() / XI - 1):+.2f} % | {np.mean(chi):.3f} |"
    )


def summary(res: list[dict[str, Any]], forms: list[str], snrs: list[float]) -> None:
    """Mean errors per data form and SNR, and each form's ratios to the 2-DOF form's: the bound,
    the chain, the accelerometers' σ, the noise of ``y`` per unit σ (steps 1-5's transfer) and
    the signal ``∂μ/∂ξ``."""
    keys = ("bound", "gls", "chain", "sigma", "noise", "signal")
    print(
        "\n| SNR | data / model | runs | bound MAE | GLS oracle MAE | default chain MAE | chain / bound "
        "| bound ratio to 2-DOF | chain ratio to 2-DOF | σ ratio | noise of y per σ ratio | ∂μ/∂ξ ratio |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for snr in snrs:
        sel = {form: [r for r in res if r["form"] == form and r["snr"] == snr] for form in forms}
        mean = {form: {k: float(np.mean([r[k] for r in rs])) for k in keys} for form, rs in sel.items()}
        ref = mean.get("2-DOF")
        for form in forms:
            m = mean[form]
            ratio = "| | | | |"
            if ref is not None:
                ratio = (
                    f"{m['bound'] / ref['bound']:.2f} | {m['chain'] / ref['chain']:.2f} | "
                    f"{m['sigma'] / ref['sigma']:.2f} | "
                    f"{(m['noise'] / m['sigma']) / (ref['noise'] / ref['sigma']):.2f} | "
                    f"{m['signal'] / ref['signal']:.2f}"
                )
            print(
                f"| {snr:g} | {form} | {len(sel[form])} | {m['bound']:.2f} % | {m['gls']:.2f} % | "
                f"{m['chain']:.2f} % | {m['chain'] / m['bound']:.2f} | {ratio} |"
            )


def transfer(spans: list[str]) -> None:
    """The closed-form noise transfer of steps 1-3 (``noise_transfer``): ``ω² ‖G_i(iω)‖`` per unit
    σ on both accelerometers (root sum of squares over them), front / rear wheel, at each bridge's
    first frequency and at the body-on-suspension modes (axles held: ``Tᵀ K T q = ω² M_b q``)."""
    print("| f₁ (span) | " + " | ".join(DATA_FORMS) + " |")
    print("|---|" + "---|" * len(DATA_FORMS))

    def gains(f: float) -> list[NDArray[np.float64]]:
        w = 2.0 * math.pi * f
        return [
            np.sqrt(np.sum(np.abs(vehicle(form).noise_transfer(np.array([1j * w]))[0]) ** 2, axis=1)) * w**2
            for form in DATA_FORMS
        ]

    for span in sorted(spans, key=lambda s: -float(s.rstrip("m"))):
        f = Bridge.preset(span).analytical_frequency()
        print(f"| {f:.2f} Hz ({span}) | " + " | ".join(f"{g[0]:.2f} / {g[1]:.2f}" for g in gains(f)) + " |")
    t = ISSUE_TRUCK.contact_matrix
    k = np.diag([ISSUE_TRUCK.k1, ISSUE_TRUCK.k2])
    modes = np.sort(
        np.sqrt(np.linalg.eigvals(np.linalg.solve(ISSUE_TRUCK.body_mass_matrix, t.T @ k @ t)).real)
    )
    f1, f2 = modes / (2.0 * math.pi)
    cells = [f"{a[0]:.2f} / {b[1]:.2f}" for a, b in zip(gains(f1), gains(f2), strict=True)]
    print(
        f"| front at {f1:.2f} / rear at {f2:.2f} Hz (the body on its suspension) | "
        + " | ".join(cells)
        + " |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--forms", nargs="+", default=list(DATA_FORMS), choices=DATA_FORMS)
    ap.add_argument("--spans", nargs="+", default=["15m", "25m", "35m"])
    ap.add_argument("--speeds", nargs="+", type=float, default=[12.0, 20.0, 28.0])
    ap.add_argument("--snrs", nargs="+", type=float, default=[50.0, 20.0])
    ap.add_argument("--seeds", type=int, default=1, help="noise seeds per crossing (--check: records)")
    ap.add_argument("--draws", type=int, default=1000, help="pure-noise records behind Σ")
    ap.add_argument("--cutoff", type=float, default=30.0, help="band of y [Hz]")
    ap.add_argument("--rate", type=float, default=64.0, help="sampling rate of y [Hz]")
    ap.add_argument("--no-chain", action="store_true", help="skip the default chain (bound and GLS only)")
    ap.add_argument(
        "--fixed", nargs="*", default=[], help="the chain's calibration names held, e.g. position"
    )
    ap.add_argument("--check", nargs=3, metavar=("SPAN", "SPEED", "FORM"))
    ap.add_argument("--out", type=Path, help="write the runs as JSON (for --summary)")
    ap.add_argument("--summary", nargs="+", type=Path, help="only the table of these --out files")
    ap.add_argument("--transfer", action="store_true", help="only the noise transfer table of --spans")
    args = ap.parse_args()
    t0 = time.perf_counter()
    if args.transfer:
        transfer(args.spans)
    elif args.summary:
        res = [r for p in args.summary for r in json.loads(p.read_text())]
        forms = [f for f in DATA_FORMS if any(r["form"] == f for r in res)]
        summary(res, forms, list(dict.fromkeys(r["snr"] for r in res)))
    elif args.check:
        span, speed, form = args.check
        check(span, float(speed), form, args.seeds, args.draws, args.cutoff, args.rate)
    else:
        res = [
            r
            for span in args.spans
            for v in args.speeds
            for form in args.forms
            for r in crossing(
                (
                    span,
                    v,
                    form,
                    args.snrs,
                    args.seeds,
                    args.draws,
                    args.cutoff,
                    args.rate,
                    not args.no_chain,
                    tuple(args.fixed),
                )
            )
        ]
        summary(res, args.forms, args.snrs)
        if args.out:
            args.out.write_text(json.dumps(res))
    print(f"\n{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()

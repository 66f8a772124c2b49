"""Coverage of the 90 % interval when the configured axle loads are off (``load_uncertainty``).

    nice -n 10 .venv/bin/python benchmarks/validate_load_uncertainty.py [--spans 15m 25m 35m]
        [--speeds 12 20 28] [--sigmas 0.02 0.05] [--snrs 0 50] [--seeds 4] [--workers 1]
    .venv/bin/python benchmarks/validate_load_uncertainty.py --sensitivity

Honest data (2× the elements, Newmark), ξ = 3 %, class A road (seed s), the paper's half-car.
The identifier is configured with each axle's static load off by ``ε_i ~ N(0, σ_P)`` (drawn per
run; the vehicle's dynamics as configured: the payload's weight entered wrong) and runs the
calibrated chain (``identify_calibrated``, 100 Hz low-pass when noisy) twice: loads taken as
exact (``load_uncertainty`` 0) and told ``σ_P``. Noise σ = std(true on-bridge acceleration)/SNR per
axle (SNR 0: noise-free). Prints per σ_P, SNR and span: runs, the coverage of the 90 % interval
(with its 95 % Wilson interval) both ways, ``ok`` runs more than 10 % off both ways, and the median
relative width told.

``--sensitivity``: ``∂ln ξ̂/∂ln P_i`` of the calibrated chain on honest noise-free crossings (15 m at
20 m/s, 25 m at 15 m/s, 35 m at 25 m/s, smooth road) by re-identifying with each load scaled by
±1 %, beside the chain's own first-order value (``load_share.load_sensitivity``, the wheels placed
again).
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
from validate_intervals import wilson

from vbi_core import AxleRecord, Bridge, IdentificationOptions, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import identify_calibrated
from vbi_core.identification.load_share import with_scaled_loads
from vbi_core.identification.options import LikelihoodOptions
from vbi_core.models.vehicle import HalfCar

TRUE_XI = 0.03


def _runs(job: tuple[str, float, int, tuple[float, ...], tuple[float, ...]]) -> list[dict[str, Any]]:
    from threadpoolctl import threadpool_limits

    span, speed, seed, sigmas, snrs = job
    bridge = Bridge.preset(span, damping_ratio=TRUE_XI)
    truth = dataclasses.replace(bridge, n_elements=2 * bridge.n_elements)
    sc = Scenario(
        bridge=truth, speed=speed, integrator="newmark", approach=50.0, run_out=4.0, road=RoadSpec(seed=seed)
    )
    cr = simulate_crossing(sc)
    clean, _ = AxleRecord.from_crossing(cr, approach=45.0, run_out=3.5, measured=False)
    on = (cr.position >= 0.0) & (cr.position - sc.vehicle.wheelbase <= bridge.span)
    scale = np.std(cr.acceleration[on], axis=0)
    out = []
    with threadpool_limits(limits=1, user_api="blas"):
        for sigma, snr in itertools.product(sigmas, snrs):
            rng = np.random.default_rng([seed, int(1000 * sigma), int(snr), int(10 * speed), int(span[:-1])])
            eps = rng.normal(0.0, sigma, 2)
            rec = clean
            if snr > 0:
                noise = rng.standard_normal(clean.acceleration.shape) * scale / snr
                rec = AxleRecord(clean.acceleration + noise, clean.position, clean.sampling_rate, clean.t0)
            car = with_scaled_loads(HalfCar(), 1.0 + eps[0], 1.0 + eps[1])
            row: dict[str, Any] = {"span": span, "speed": speed, "seed": seed, "sigma": sigma, "snr": snr}
            for told in (0.0, sigma):
                opts = IdentificationOptions(
                    lowpass=100.0 if snr > 0 else 0.0, likelihood=LikelihoodOptions(load_uncertainty=told)
                )
                est = identify_calibrated(rec, car, bridge, options=opts)
                key = "told" if told else "exact"
                lo, hi = est.interval
                row[key] = {
                    "xi": est.damping_refined,
                    "covered": bool(lo <= TRUE_XI <= hi),
                    "status": est.status,
                    "width": (hi - lo) / est.damping_refined if est.damping_refined > 0 else math.nan,
                }
            out.append(row)
    return out


def _sensitivity() -> None:
    import vbi_core.identification.likelihood as lik_module

    seen: list[np.ndarray] = []
    first_order = lik_module.load_sensitivity  # type: ignore[attr-defined]

    def spy(lik: Any, xi: float) -> np.ndarray:
        g = first_order(lik, xi)
        seen.append(g)
        return g

    lik_module.load_sensitivity = spy  # type: ignore[attr-defined]
    print("| bridge, speed | re-identified, front / rear / together | first order, front / rear |")
    print("|---|---|---|")
    for span, speed in (("15m", 20.0), ("25m", 15.0), ("35m", 25.0)):
        bridge = Bridge.preset(span, damping_ratio=TRUE_XI)
        truth = dataclasses.replace(bridge, n_elements=2 * bridge.n_elements)
        sc = Scenario(bridge=truth, speed=speed, integrator="newmark", approach=50.0, run_out=4.0)
        rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
        told = IdentificationOptions(likelihood=LikelihoodOptions(load_uncertainty=0.02))
        seen.clear()
        identify_calibrated(rec, HalfCar(), bridge, options=told)
        g = seen[-1]
        h, fd = 0.01, []
        for f in ((1.0 + h, 1.0), (1.0, 1.0 + h), (1.0 + h, 1.0 + h)):
            up = identify_calibrated(rec, with_scaled_loads(HalfCar(), *f), bridge).damping_refined
            down_f = tuple(2.0 - x for x in f)
            down = identify_calibrated(rec, with_scaled_loads(HalfCar(), *down_f), bridge).damping_refined
            fd.append(math.log(up / down) / math.log((1.0 + h) / (1.0 - h)))
        print(
            f"| {span}, {speed:g} m/s | {fd[0]:.2f} / {fd[1]:.2f} / {fd[2]:.2f} | {g[0]:.2f} / {g[1]:.2f} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spans", nargs="+", default=["15m", "25m", "35m"])
    ap.add_argument("--speeds", nargs="+", type=float, default=[12.0, 20.0, 28.0])
    ap.add_argument("--sigmas", nargs="+", type=float, default=[0.02, 0.05])
    ap.add_argument("--snrs", nargs="+", type=float, default=[0.0, 50.0])
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--sensitivity", action="store_true", help="only the table of ∂ln ξ̂/∂ln P_i")
    args = ap.parse_args()
    if args.sensitivity:
        _sensitivity()
        return
    jobs = [
        (span, speed, seed, tuple(args.sigmas), tuple(args.snrs))
        for span, speed, seed in itertools.product(args.spans, args.speeds, range(1, args.seeds + 1))
    ]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = [r for batch in pool.map(_runs, jobs) for r in batch]
    print(
        "| σ_P | SNR | span | runs | coverage, loads exact | coverage, told σ_P [95 % CI] | ok > 10 % off, exact / told | median width, told |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for sigma, snr, span in itertools.product(args.sigmas, args.snrs, args.spans):
        sel = [r for r in rows if r["sigma"] == sigma and r["snr"] == snr and r["span"] == span]
        n = len(sel)
        cov = {k: sum(r[k]["covered"] for r in sel) for k in ("exact", "told")}
        bad = {
            k: sum(r[k]["status"] == "ok" and abs(r[k]["xi"] / TRUE_XI - 1.0) > 0.10 for r in sel)
            for k in ("exact", "told")
        }
        lo, hi = wilson(cov["told"], n)
        width = float(np.median([r["told"]["width"] for r in sel])) if sel else math.nan
        print(
            f"| {sigma:g} | {snr:g} | {span} | {n} | {100 * cov['exact'] / n:.0f} % | "
            f"{100 * cov['told'] / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}] | {bad['exact']} / {bad['told']} | "
            f"{100 * width:.1f} % |"
        )


if __name__ == "__main__":
    main()

"""Coverage of the default chain's 90 % interval on honest data, noise-free included (issue 22).

    nice -n 10 .venv/bin/python benchmarks/validate_intervals.py [--spans 15m 25m 35m]
        [--speeds 12 21 29] [--perturbations none distance+1 entrance+1 timing+20 k1+3 c1+20
        k1+1 c1+5 k2-1 c2-5]
        [--snrs 0 50 20 10] [--seeds 2] [--workers 1] [--out FILE.json]

Honest data as the model-error study makes them (:mod:`vbi_core.studies.model_error`): the drive
simulated with 2× the elements and Δt/2 and decimated, the true vehicle perturbed (the identifier
gets the configured one, body mass and CG from the weighed axle loads), the odometry distorted,
ξ = 3 %, class A, road seed 1. Each span × speed × perturbation is simulated once, noise-free;
noise σ = std(true on-bridge acceleration)/SNR per axle is added afterwards (seeds
``1000 s + 10 v + SNR + 10⁶ c``, s = 0 … seeds − 1, c = CRC-32 of the perturbation's name mod 1000:
each run its own draw; until session 32 the perturbations of a drive shared theirs, so a cell's
36 runs were 6 independent draws; SNR 0 = noise-free: one run). ``identify_calibrated``
(100 Hz low-pass when noisy) on the record the pipeline keeps (45 m before, 3.5 m after).
Prints per SNR and span: runs, coverage of the 90 % interval with its 95 % binomial (Wilson score)
interval (all runs; 36 runs leave ±10 points, 100 runs ±6), and of the ``ok`` ones,
``ok`` share, ``ok`` runs more than 10 % off, mean absolute error, median relative width.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import time
import zlib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from vbi_core import AxleRecord, IdentificationOptions, simulate_crossing
from vbi_core.identification import identify_calibrated
from vbi_core.models.bridge import Bridge
from vbi_core.studies.model_error import ModelErrorCase, _odometry, _truth, feasible

#: The vehicle as configured (odometry and position errors only), a vehicle error the approach
#: road's Wald test refits, and vehicle errors below its power at low SNR (a real vehicle is never
#: exactly the configured one; until session 33 the benchmark had the first two groups only).
GROUPS = {
    "vehicle as configured": ("none", "distance+1", "entrance+1", "timing+20"),
    "vehicle error, refitted": ("k1+3", "c1+20"),
    "small vehicle error": ("k1+1", "c1+5", "k2-1", "c2-5"),
}
PERTURBATIONS = tuple(p for group in GROUPS.values() for p in group)
#: The perturbations that move the wheels against the bridge (found by the position search).
POSITION = ("entrance", "timing")


def _runs(job: tuple[str, float, str, tuple[float, ...], int]) -> list[dict[str, Any]]:
    from threadpoolctl import threadpool_limits

    span, speed, pert, snrs, n_seeds = job
    case = ModelErrorCase(span=span, speed=speed, perturbation=pert, refinement=2)
    sc, vehicle, bridge = _truth(case)
    fine = sc.replace(
        bridge=dataclasses.replace(sc.bridge, n_elements=2 * sc.bridge.n_elements),
        sampling_rate=2 * sc.sampling_rate,
        snr=0.0,
    )
    out = []
    with threadpool_limits(limits=1, user_api="blas"):
        cr = simulate_crossing(fine)
        rec, _ = AxleRecord.from_crossing(cr, approach=45.0, run_out=3.5, decimate=2)
        rec = _odometry(case, rec)
        on = cr.acceleration[cr.window][::2]
        for snr in snrs:
            for s in range(n_seeds if snr > 0 else 1):
                seed = (
                    1000 * s + round(10 * speed) + int(snr) + 1_000_000 * (zlib.crc32(pert.encode()) % 1000)
                )
                acc = rec.acceleration
                if snr > 0:
                    rng = np.random.default_rng(seed)
                    acc = acc + rng.standard_normal(acc.shape) * (np.std(on, axis=0) / snr)
                noisy = dataclasses.replace(rec, acceleration=acc)
                opts = IdentificationOptions(lowpass=100.0 if snr > 0 else 0.0, gravity=sc.gravity)
                t0 = time.perf_counter()
                e = identify_calibrated(noisy, vehicle, bridge, options=opts)
                out.append(
                    {
                        "span": span,
                        "speed": speed,
                        "perturbation": pert,
                        "snr": snr,
                        "seed": seed,
                        "xi": e.damping_refined,
                        "interval": list(e.interval),
                        "status": e.status,
                        "position_offset": e.calibration.position_offset,
                        # the approach road's test kept the configured vehicle (chain._tested)
                        "vehicle_kept": "agrees with the configured vehicle" in e.calibration.reason
                        or "cannot test the configured vehicle" in e.calibration.reason,
                        "truth": case.damping,
                        "seconds": time.perf_counter() - t0,
                    }
                )
    return out


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k/n`` (95 % for ``z`` = 1.96; Wilson 1927,
    *J. Am. Stat. Assoc.* 22, 209)."""
    p = k / n
    centre = (p + z**2 / (2 * n)) / (1 + z**2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / (1 + z**2 / n)
    return centre - half, centre + half


def _covered(r: dict[str, Any]) -> bool:
    """The run's 90 % interval holds the truth."""
    lo, hi = r["interval"]
    return bool(lo <= r["truth"] <= hi)


def _err(r: dict[str, Any]) -> float:
    """The run's relative error of ξ̂ [%] (inf when there is none)."""
    return 100 * abs(r["xi"] / r["truth"] - 1) if math.isfinite(r["xi"]) else math.inf


def _snrs(res: list[dict[str, Any]]) -> list[float]:
    """The runs' SNRs, noise-free (0) first, then falling."""
    return sorted({r["snr"] for r in res}, key=lambda v: v if v > 0 else math.inf, reverse=True)


def _table(res: list[dict[str, Any]]) -> list[str]:
    lines = [
        "| SNR | span | runs | coverage [95 % CI] | `ok` | coverage of `ok` | `ok` and > 10 % off | mean abs. error "
        "| median rel. width |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    spans = sorted({r["span"] for r in res}, key=lambda s: float(s.rstrip("m")))
    for snr in _snrs(res):
        for span in [*spans, "all"]:
            sel = [r for r in res if r["snr"] == snr and (span == "all" or r["span"] == span)]
            if not sel:
                continue
            ok = [r for r in sel if r["status"] == "ok"]
            cov_ok = f"{100 * np.mean([_covered(r) for r in ok]):.0f} %" if ok else "-"
            lo, hi = wilson(sum(_covered(r) for r in sel), len(sel))
            width = np.median([(r["interval"][1] - r["interval"][0]) / r["xi"] for r in sel])
            lines.append(
                f"| {'∞' if snr == 0 else f'{snr:g}'} | {span} | {len(sel)} | "
                f"{100 * np.mean([_covered(r) for r in sel]):.1f} % [{100 * lo:.0f}, {100 * hi:.0f}] | {len(ok)} | {cov_ok} | "
                f"{sum(_err(r) > 10 for r in ok)} | {np.mean([min(_err(r), 100.0) for r in sel]):.3f} % | "
                f"{100 * width:.3f} % |"
            )
    return lines


def _z(r: dict[str, Any]) -> float:
    """|ln(truth/ξ̂)| over the interval's half-width in ln ξ / 1.645: the standardised error of
    a 90 % interval (|z| has median 0.674 for a calibrated Gaussian one)."""
    lo, hi = r["interval"]
    if not (math.isfinite(r["xi"]) and 0 < lo < hi):
        return math.nan
    return abs(math.log(r["truth"] / r["xi"])) / (math.log(hi / lo) / 2 / 1.645)


def _group_table(res: list[dict[str, Any]]) -> list[str]:
    """Coverage per SNR and :data:`GROUPS` (all spans): where the configured vehicle is kept."""
    lines = [
        "| SNR | vehicle | runs | coverage [95 % CI] | configured vehicle kept | median abs. z "
        "| `ok` | `ok` and > 10 % off |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for snr in _snrs(res):
        for group, perts in GROUPS.items():
            sel = [r for r in res if r["snr"] == snr and r["perturbation"] in perts]
            if not sel:
                continue
            k = sum(_covered(r) for r in sel)
            lo, hi = wilson(k, len(sel))
            kept = np.mean([bool(r.get("vehicle_kept", False)) for r in sel])
            ok = [r for r in sel if r["status"] == "ok"]
            bad = sum(_err(r) > 10 for r in ok)
            lines.append(
                f"| {'∞' if snr == 0 else f'{snr:g}'} | {group} | {len(sel)} | {100 * k / len(sel):.1f} % "
                f"[{100 * lo:.0f}, {100 * hi:.0f}] | {100 * kept:.0f} % | {np.nanmedian([_z(r) for r in sel]):.2f} "
                f"| {len(ok)} | {bad} |"
            )
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spans", nargs="+", default=["15m", "25m", "35m"])
    ap.add_argument("--speeds", nargs="+", type=float, default=[12.0, 21.0, 29.0])
    ap.add_argument("--perturbations", nargs="+", default=list(PERTURBATIONS))
    ap.add_argument("--snrs", nargs="+", type=float, default=[0.0, 50.0, 20.0, 10.0])
    ap.add_argument("--seeds", type=int, default=2, help="noise seeds per crossing and SNR")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--load", type=Path, help="print the tables of a previous --out instead of running")
    args = ap.parse_args()
    if args.load:
        _report(json.loads(args.load.read_text()))
        return
    jobs = [
        (span, v, p, tuple(args.snrs), args.seeds)
        for span, v, p in itertools.product(args.spans, args.speeds, args.perturbations)
        if feasible(ModelErrorCase(speed=v, perturbation=p), Bridge.preset(span).span)
    ]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        res = [r for rs in pool.map(_runs, jobs) for r in rs]
    print(f"{len(res)} runs ({len(jobs)} simulated crossings) in {time.perf_counter() - t0:.0f} s")
    if args.out:
        args.out.write_text(json.dumps(res, indent=1))
    _report(res)


def _report(res: list[dict[str, Any]]) -> None:
    print("\n## All runs\n")
    print("\n".join(_table(res)))
    position = [r for r in res if r["perturbation"].startswith(POSITION)]
    if position and len(position) < len(res):
        print("\n## Without the position errors (entrance, timing)\n")
        print("\n".join(_table([r for r in res if not r["perturbation"].startswith(POSITION)])))
        print("\n## The position errors alone (entrance, timing)\n")
        print("\n".join(_table(position)))
    if "vehicle_kept" in res[0]:
        print("\n## By the vehicle's error (all spans)\n")
        print("\n".join(_group_table(res)))


if __name__ == "__main__":
    main()

"""Validation of the noise-aware estimator (issue 12): accuracy, coverage, ok, fusion.

    .venv/bin/python benchmarks/validate_uncertainty.py --cache DIR [--seeds 2] [--workers 2]

Honest data: every noise-free crossing is simulated once with 2× the elements and Δt/2 (as the
``-fine`` studies, ``refinement=2``) and decimated back, cached as ``.npz`` in ``--cache``
(3 spans × classes A, C × 21 speeds, ξ = 3 %, road seed 1; not committed, about 400 MB).
Noise is added afterwards: σ = std(true on-bridge acceleration)/SNR per axle, seeded. The
estimator gets the raw noisy record and the true initial state ("known"), estimates σ itself and
low-passes at 100 Hz. Each run is identified by the default objective (``whittle``) and the paper's
``r_error``. Prints markdown tables; ``--out FILE.npz`` keeps the per-run results.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from vbi_core import AxleRecord, IdentificationOptions, identify_damping, simulate_crossing
from vbi_core.identification.fusion import fuse_curves
from vbi_core.identification.uncertainty import LikelihoodCurve
from vbi_core.studies.cases import Case

SPANS = ("15m", "25m", "35m")
SPEEDS = tuple(float(v) for v in range(10, 31))
XI = 0.03
CACHE = Path("crossing-cache")


def crossing_file(span: str, road_class: str, speed: float) -> Path:
    """Cached noise-free honest crossing (simulated on first use)."""
    p = CACHE / f"{span}_{road_class}_v{speed:04.1f}_xi{XI:.4f}_s1.npz"
    if p.exists():
        return p
    case = Case(span=span, speed=speed, damping=XI, road_class=road_class, seed=1, refinement=2)
    model = case.scenario()
    sim = model.replace(
        bridge=dataclasses.replace(model.bridge, n_elements=2 * model.bridge.n_elements),
        sampling_rate=2 * model.sampling_rate,
    )
    cr = simulate_crossing(sim)
    np.savez_compressed(
        p,
        acc=cr.acceleration[::2],
        position=cr.position[::2],
        body_state=cr.body_state[::2],
        fs=cr.sampling_rate / 2,
        enter=cr.enter_index,
        exit=cr.exit_index,
        t0=cr.time[0],
    )
    return p


def noisy_record(span: str, road_class: str, speed: float, snr: float, seed: int) -> tuple[AxleRecord, Any]:
    with np.load(crossing_file(span, road_class, speed)) as z:
        fs = float(z["fs"])
        enter, exit_ = int(z["enter"]), int(z["exit"])
        start = max(0, enter - round(0.25 * 2 * fs))
        start -= start % 2
        sl = slice(start // 2, (exit_ + 1) // 2 + 1)
        acc = z["acc"]
        on = acc[(enter + 1) // 2 : exit_ // 2 + 1]
        a = acc[sl].copy()
        if snr > 0:
            rng = np.random.default_rng(seed)
            a += rng.standard_normal(a.shape) * (np.std(on, axis=0) / snr)
        rec = AxleRecord(a, z["position"][sl].copy(), fs, float(z["t0"]) + sl.start / fs)
        return rec, z["body_state"][sl.start].copy()


def run(args: tuple[str, str, float, float, int]) -> dict[str, Any]:
    from threadpoolctl import threadpool_limits

    span, rc, speed, snr, seed = args
    case = Case(span=span, damping=XI)
    model = case.scenario()
    rec, x0 = noisy_record(span, rc, speed, snr, seed)
    out: dict[str, Any] = {"span": span, "class": rc, "speed": speed, "snr": snr, "seed": seed}
    with threadpool_limits(limits=1, user_api="blas"):
        t0 = time.perf_counter()
        e = identify_damping(
            rec, model.vehicle, model.bridge, initial_state=x0, options=IdentificationOptions(lowpass=100.0)
        )
        out["seconds"] = time.perf_counter() - t0
        ref = identify_damping(
            rec,
            model.vehicle,
            model.bridge,
            initial_state=x0,
            options=IdentificationOptions(lowpass=100.0, objective="r_error"),
        )
    lk = e.likelihood
    assert lk is not None
    out.update(
        xi=e.damping_refined,
        lo=e.interval[0],
        hi=e.interval[1],
        ok=e.status == "ok",
        closed=math.isfinite(e.std) and "open" not in e.reason,
        ref=ref.damping_refined,
        sigma=e.noise,
        curve=lk.nll[::4].astype(np.float32),
        disp=lk.dispersion,
        kappa=lk.kappa,
        n_band=lk.n_band,
        kappa_dof=lk.kappa_dof,
        floor=lk.floor,
        model_sd=lk.model_sd,
        xs=lk.xi[::4],
    )
    return out


def err(x: float) -> float:
    return 100.0 * abs(x / XI - 1.0)


def table(rows: list[list[Any]], head: list[str]) -> str:
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def runs_of(res: list[dict[str, Any]], **kw: Any) -> Iterator[dict[str, Any]]:
    return (r for r in res if all(r[k] == v for k, v in kw.items()))


def report(res: list[dict[str, Any]], n_draws: int) -> None:
    print(f"\n## Fig. 13 setup: class A, SNR 20, 21 speeds × {len({r['seed'] for r in res})} noise seeds")
    rows = []
    for span in SPANS:
        sel = list(runs_of(res, span=span, snr=20.0, **{"class": "A"}))
        w = np.array([err(r["xi"]) for r in sel])
        p = np.array([err(r["ref"]) for r in sel])
        rows.append([span, len(sel), f"{w.mean():.2f} ({w.std():.2f})", f"{p.mean():.2f} ({p.std():.2f})"])
    print(table(rows, ["span", "runs", "whittle MAE % (sd)", "r_error MAE % (sd)"]))
    print("\n## Coverage of the 90 % interval (classes A + C)")
    rows = []
    for span, snr in itertools.product(SPANS, sorted({r["snr"] for r in res})):
        sel = list(runs_of(res, span=span, snr=snr))
        cov = np.mean([r["lo"] <= XI <= r["hi"] for r in sel])
        half = 1.645 * math.sqrt(0.9 * 0.1 / len(sel))
        width = np.median([(r["hi"] - r["lo"]) / r["xi"] for r in sel])
        mae = np.mean([err(r["xi"]) for r in sel])
        mref = np.mean([err(r["ref"]) for r in sel])
        ok = np.mean([r["ok"] for r in sel])
        rows.append(
            [
                span,
                f"{snr:g}",
                len(sel),
                f"{100 * cov:.1f}",
                f"±{100 * half:.1f}",
                f"{100 * width:.1f}",
                f"{mae:.2f}",
                f"{mref:.2f}",
                f"{100 * ok:.0f}",
            ]
        )
    print(
        table(
            rows,
            [
                "span",
                "SNR",
                "runs",
                "coverage %",
                "90 % binomial band",
                "median rel. width %",
                "MAE whittle %",
                "MAE r_error %",
                "ok %",
            ],
        )
    )
    for span in SPANS:
        sel = list(runs_of(res, span=span))
        print(
            f"coverage {span} all SNR: {100 * np.mean([r['lo'] <= XI <= r['hi'] for r in sel]):.1f} % (n={len(sel)})"
        )
    sig = np.array([r["sigma"] for r in res if r["snr"] > 0])
    print(f"\nnoise sigma estimated: {sig.size} channels")
    okr = [r for r in res if r["ok"]]
    within = np.mean([err(r["xi"]) <= 10 for r in okr]) if okr else float("nan")
    print(f"\n## ok: {len(okr)} of {len(res)} runs; ok within 10 % of the truth: {100 * within:.1f} %")
    for span in SPANS:
        sel = list(runs_of(res, span=span, snr=20.0))
        print(f"ok share {span} SNR 20: {100 * np.mean([r['ok'] for r in sel]):.1f} % (n={len(sel)})")
    t = np.array([r["seconds"] for r in runs_of(res, span="15m", speed=20.0)])
    print(
        f"\ntime per crossing 15 m 20 m/s (in the study's worker, loaded machine): median {np.median(t):.2f} s"
    )
    fusion_report(res, n_draws)


def fusion_report(res: list[dict[str, Any]], n_draws: int) -> None:
    print(f"\n## Fusion: class A, SNR 20, N distinct random speeds (random noise seed), {n_draws} draws")
    rows = []
    for span in SPANS:
        pool = {(r["speed"], r["seed"]): r for r in runs_of(res, span=span, snr=20.0, **{"class": "A"})}
        speeds = sorted({k[0] for k in pool})
        seeds = sorted({k[1] for k in pool})
        rng = np.random.default_rng(2024)
        widths = []
        for n in (1, 2, 5, 10, 20):
            errs, ws, cov, ok, outl = [], [], [], [], []
            for _ in range(n_draws):
                pick = rng.choice(len(speeds), size=min(n, len(speeds)), replace=False)
                rs = [pool[(speeds[i], seeds[rng.integers(len(seeds))])] for i in pick]
                curves = [
                    LikelihoodCurve(
                        xi=r["xs"],
                        nll=r["curve"].astype(float),
                        dispersion=r["disp"],
                        kappa=r["kappa"],
                        n_band=r["n_band"],
                        kappa_dof=r["kappa_dof"],
                        floor=r.get("floor", 1.0),
                        model_sd=r.get("model_sd", 0.0),
                    )
                    for r in rs
                ]
                f = fuse_curves(curves)
                lo, hi = f.interval
                errs.append(err(f.damping))
                ws.append((hi - lo) / f.damping)
                cov.append(lo <= XI <= hi)
                ok.append(f.closed and (hi - lo) / f.damping <= 0.25)
                outl.append(len(f.outliers))
            widths.append(np.median(ws))
            rows.append(
                [
                    span,
                    n,
                    f"{np.mean(errs):.2f}",
                    f"{100 * np.median(ws):.2f}",
                    f"{100 * np.mean(cov):.0f}",
                    f"{100 * np.mean(ok):.0f}",
                    f"{np.mean(outl):.2f}",
                ]
            )
        slope = np.polyfit(np.log([1, 2, 5, 10, 20]), np.log(widths), 1)[0]
        rows.append([span, "exponent", f"{slope:.3f}", "", "", "", ""])
    print(table(rows, ["span", "N", "MAE %", "median rel. width %", "coverage %", "ok %", "outliers"]))


def main() -> None:
    global CACHE
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cache", type=Path, default=CACHE)
    ap.add_argument("--seeds", type=int, default=2, help="noise seeds per crossing")
    ap.add_argument("--snrs", type=float, nargs="+", default=[10.0, 20.0, 50.0])
    ap.add_argument("--classes", nargs="+", default=["A", "C"])
    ap.add_argument("--spans", nargs="+", default=list(SPANS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--draws", type=int, default=300, help="fusion draws per N")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    CACHE = args.cache
    CACHE.mkdir(parents=True, exist_ok=True)
    jobs = [
        (span, rc, v, snr, 1000 * s + round(10 * v) + int(snr))
        for span, rc, v, snr, s in itertools.product(
            args.spans, args.classes, SPEEDS, args.snrs, range(args.seeds)
        )
    ]
    t0 = time.time()
    with ProcessPoolExecutor(args.workers) as pool:
        res = list(pool.map(run, jobs, chunksize=4))
    print(f"{len(res)} runs in {time.time() - t0:.0f} s ({args.workers} workers)")
    # the seed column identifies the noise draw index for fusion
    for r, j in zip(res, jobs, strict=True):
        r["seed"] = (j[4] - round(10 * j[2]) - int(j[3])) // 1000
    if args.out:
        np.save(args.out, np.array(res, dtype=object), allow_pickle=True)
    report(res, args.draws)


if __name__ == "__main__":
    main()

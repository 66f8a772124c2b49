"""Benchmark: the calibrated chain on a decimated record (issue 25, item 6; measured, not adopted).

    .venv/bin/python benchmarks/bench_decimation.py [--factors 1 2 4 8] [--spans 15m 25m 35m]
        [--speeds 10 15 20 25 30] [--repeat 3]

The bench's noise-free crossings (``bench_identify.py``'s calibrated rows: 45 m before the
entrance, 3.5 m after the rear axle leaves), low-passed and decimated by ``D`` before
``identify_calibrated``: a zero-phase FIR anti-alias filter (``scipy.signal.resample_poly``,
Kaiser window β = 5, ±10 D taps), the positions every D-th sample, the likelihood's σ̂ measured
on the 8192 Hz record and divided by √D (the in-band noise density is then the record's).
Columns: process CPU time (min of ``--repeat``, one BLAS thread, the decimation included) and
ξ's error for the true 3 %.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools

import numpy as np
import scipy.signal
from bench_identify import cpu_min
from threadpoolctl import threadpool_limits

from vbi_core import AxleRecord, Bridge, IdentificationOptions, Scenario, simulate_crossing
from vbi_core.identification import DampingEstimate, identify_calibrated
from vbi_core.identification.noise import estimate_noise_sigma


def decimated(
    record: AxleRecord, factor: int, opts: IdentificationOptions
) -> tuple[AxleRecord, IdentificationOptions]:
    """The record at ``1/factor`` of its rate and the options carrying its σ̂ (module docstring)."""
    sigma = estimate_noise_sigma(record.acceleration, record.sampling_rate, band=opts.likelihood.noise_band)
    scale = 1.0 / np.sqrt(factor)
    lk = dataclasses.replace(opts.likelihood, noise_sigma=(float(sigma[0] * scale), float(sigma[1] * scale)))
    out = dataclasses.replace(opts, likelihood=lk)
    if factor == 1:
        return record, out
    taps = scipy.signal.firwin(20 * factor + 1, 1.0 / factor, window=("kaiser", 5.0))
    acc = scipy.signal.resample_poly(record.acceleration, 1, factor, axis=0, window=taps, padtype="line")
    pos = record.position[::factor]
    n = min(acc.shape[0], pos.size)
    rec = AxleRecord(np.ascontiguousarray(acc[:n]), pos[:n].copy(), record.sampling_rate / factor, record.t0)
    return rec, out


def _run(record: AxleRecord, sc: Scenario, factor: int) -> DampingEstimate:
    rec, opts = decimated(record, factor, IdentificationOptions())
    return identify_calibrated(rec, sc.vehicle, sc.bridge, options=opts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factors", nargs="+", type=int, default=[1, 2, 4, 8])
    ap.add_argument("--spans", nargs="+", default=["15m", "25m", "35m"])
    ap.add_argument("--speeds", nargs="+", type=float, default=[10.0, 15.0, 20.0, 25.0, 30.0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    head = " | ".join(f"D={d} CPU [s] / ξ error" for d in args.factors)
    print(f"Calibrated chain on decimated records, noise-free, min of {args.repeat}")
    print(f"| span | speed | {head} |")
    print("|---|---|" + "---|" * len(args.factors))
    with threadpool_limits(limits=1, user_api="blas"):
        for span in args.spans:
            for speed in args.speeds:
                sc = Scenario(
                    bridge=Bridge.preset(span, damping_ratio=0.03), speed=speed, approach=50.0, run_out=4.0
                )
                record, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
                cells = []
                for d in args.factors:
                    fn = functools.partial(_run, record, sc, d)
                    cpu = cpu_min(fn, args.repeat)
                    est = fn()
                    cells.append(
                        f"{cpu:.3f} / {100 * (est.damping_refined / 0.03 - 1):+.3f} % ({est.status})"
                    )
                print(f"| {span} | {speed:g} | {' | '.join(cells)} |")


if __name__ == "__main__":
    main()

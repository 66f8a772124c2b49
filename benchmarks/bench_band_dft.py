"""Benchmark: the likelihood's band of bins, ``rfft`` against the chirp-z transform (issue 25).

    .venv/bin/python benchmarks/bench_band_dft.py [--rows 12] [--repeat 15] [M ...]

For record lengths ``m`` around those of the bench's crossings (the samples of the bridge
section: 18 000-71 000), the CPU time of the tapered spectrum's 0-30 Hz bins at 8192 Hz of
``rows`` records, through numpy's ``rfft`` (the likelihood until session 35), scipy's
``rfft``, and :class:`~vbi_core.identification.band_dft.BandDFT` forced to its chirp-z path;
the last column is what ``BandDFT`` chooses (``rfft`` where the largest prime factor of ``m`` is
at most ``_SMOOTH_PRIME``). Minimum of ``--repeat`` process CPU times, one BLAS/FFT thread.
"""

from __future__ import annotations

import argparse
import functools

import numpy as np
import scipy.fft
from bench_identify import cpu_min

from vbi_core.identification import band_dft
from vbi_core.identification.band_dft import BandDFT

_DEFAULT = [18160, 22911, 23000, 23040, 22784, 23168, 22336, 22928, 27239, 31335, 54477, 62669, 70861]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("lengths", nargs="*", type=int, default=_DEFAULT)
    ap.add_argument("--rows", type=int, default=12, help="records per call (the likelihood's grid chunk: 12)")
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    print(f"Band of 0-30 Hz at 8192 Hz, {args.rows} records per call, CPU [ms], min of {args.repeat}")
    print("| m | largest prime factor | numpy rfft | scipy rfft | chirp-z | BandDFT (its choice) |")
    print("|---|---|---|---|---|---|")
    for m in args.lengths:
        x = rng.standard_normal((args.rows, m))
        count = max(2, int(30.0 / (8192.0 / m)))
        chosen = BandDFT(m, first=1, count=count)
        saved, band_dft._SMOOTH_PRIME = band_dft._SMOOTH_PRIME, 1
        try:
            chirp = BandDFT(m, first=1, count=count)
        finally:
            band_dft._SMOOTH_PRIME = saved
        np.testing.assert_allclose(chirp(x), chosen(x), rtol=0, atol=1e-9 * np.abs(chosen(x)).max())
        t_np = 1e3 * cpu_min(functools.partial(np.fft.rfft, x, axis=-1), args.repeat)
        t_sp = 1e3 * cpu_min(functools.partial(scipy.fft.rfft, x, axis=-1), args.repeat)
        t_cz = 1e3 * cpu_min(functools.partial(chirp, x), args.repeat)
        t_ch = 1e3 * cpu_min(functools.partial(chosen, x), args.repeat)
        path = "chirp-z" if chosen.chirped else "rfft"
        lpf = band_dft._largest_prime_factor(m)
        print(f"| {m} | {lpf} | {t_np:.2f} | {t_sp:.2f} | {t_cz:.2f} | {t_ch:.2f} ({path}) |")


if __name__ == "__main__":
    main()

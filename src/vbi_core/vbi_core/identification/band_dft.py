"""The DFT of real records on a contiguous band of bins, at the cost of a fast-length FFT.

The likelihood (:mod:`.likelihood`) needs a crossing's tapered spectrum only on the bins of
0-30 Hz, a few per cent of the record's ``m`` bins, and ``m`` is whatever the crossing's
length makes it. Through ``rfft`` a record whose length has a large prime factor costs up to
ten times one of a length of small factors (pocketfft then runs Bluestein's algorithm on
``≥ 2m`` points). :class:`BandDFT` gives the band's bins by the chirp-z transform (Bluestein
1970; Rabiner, Schafer & Rader 1969) on a fast length ``L ≥ m + K − 1`` instead, and falls back
to ``rfft`` where ``m`` itself is a fast length. Both give the DFT,

    ``X_k = Σ_{n<m} x_n e^{−2πi k n / m}``,  ``k = k₀ … k₀ + K − 1``,

to rounding (``tests/test_band_dft.py`` checks both against the definition).

With ``k n = k₀ n + (j² + n² − (j − n)²)/2`` for ``k = k₀ + j``,

    ``X_{k₀+j} = c_j Σ_n (x_n a_n) b_{j−n}``,  ``a_n = W^{k₀ n + n²/2}``, ``b_p = W^{−p²/2}``,
    ``c_j = W^{j²/2}``,  ``W = e^{−2πi/m}``:

a linear convolution of ``m`` and ``m + K − 1`` points, by FFTs of length ``L``. The chirps'
phases are reduced modulo ``2m`` in integers (``π e / m`` with ``e = (2k₀n + n²) mod 2m``), so
they are exact to rounding for any record length.
"""

from __future__ import annotations

import numpy as np
import scipy.fft
from numpy.typing import NDArray

__all__ = ["BandDFT"]

Float = np.float64
Complex = np.complex128

#: ``rfft`` is used where ``m``'s prime factors are all at most this: pocketfft's pass of a
#: prime factor ``p`` costs ~``p`` operations per sample, and near 23 000 samples its ``rfft`` of
#: 12 records took 2 ms at a largest factor of 41, 6-8 ms at 89-181 and 14-17 ms at 349-1433,
#: the chirp-z transform 6-11 ms at any (this machine, ``benchmarks/bench_band_dft.py``).
_SMOOTH_PRIME = 200


def _largest_prime_factor(n: int) -> int:
    largest, d = 1, 2
    while d * d <= n:
        while n % d == 0:
            largest, n = d, n // d
        d += 1
    return max(largest, n)


def _chirp(e: NDArray[np.int64], m: int, sign: float) -> NDArray[Complex]:
    """``exp(sign · iπ e / m)`` with ``e`` reduced modulo ``2m`` first."""
    return np.asarray(np.exp(sign * 1j * np.pi * (e % (2 * m)) / m), dtype=Complex)


class BandDFT:
    """``X_k`` of real records of ``m`` samples on the bins ``first … first + count − 1``.

    Parameters
    ----------
    m : int
        Samples per record (≥ 1).
    first, count : int
        The band: its first bin and how many (``0 ≤ first``, ``1 ≤ count``,
        ``first + count ≤ m // 2 + 1``).

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).standard_normal((3, 1091))
    >>> band = BandDFT(1091, first=1, count=8)
    >>> np.allclose(band(x), np.fft.rfft(x, axis=-1)[:, 1:9], rtol=0, atol=1e-9)
    True
    """

    def __init__(self, m: int, *, first: int, count: int) -> None:
        if m < 1 or first < 0 or count < 1 or first + count > m // 2 + 1:
            raise ValueError(
                f"band bins {first}..{first + count - 1} are not within 0..{m // 2} of {m} samples"
            )
        self.m, self.first, self.count = int(m), int(first), int(count)
        self.chirped = _largest_prime_factor(self.m) > _SMOOTH_PRIME
        if not self.chirped:
            return
        length = scipy.fft.next_fast_len(self.m + self.count - 1)
        n = np.arange(self.m, dtype=np.int64)
        j = np.arange(self.count, dtype=np.int64)
        self._a = _chirp(2 * self.first * n + n * n, self.m, -1.0)
        self._c = _chirp(j * j, self.m, -1.0)
        b = np.zeros(length, dtype=Complex)
        p = np.arange(-(self.m - 1), self.count, dtype=np.int64)
        b[p % length] = _chirp(p * p, self.m, 1.0)
        self._b = scipy.fft.fft(b)
        self.length = length

    def __call__(self, x: NDArray[Float]) -> NDArray[Complex]:
        """The band of ``x`` (..., m) [any unit]: (..., count), complex."""
        x = np.asarray(x, dtype=Float)
        if x.shape[-1] != self.m:
            raise ValueError(f"records of {x.shape[-1]} samples for a DFT of {self.m}")
        if not self.chirped:
            out = scipy.fft.rfft(x, axis=-1)[..., self.first : self.first + self.count]
            return np.asarray(out, dtype=Complex)
        rows = x.reshape(-1, self.m)
        out = np.empty((rows.shape[0], self.count), dtype=Complex)
        for i, row in enumerate(rows):  # one at a time: the FFTs' buffers stay in the cache
            u = scipy.fft.fft(row * self._a, n=self.length)
            u *= self._b
            out[i] = scipy.fft.ifft(u, overwrite_x=True)[: self.count] * self._c
        return out.reshape(*x.shape[:-1], self.count)

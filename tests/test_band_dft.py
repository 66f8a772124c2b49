"""The band DFT (chirp-z transform on a fast length) against the DFT's definition."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from vbi_core.identification.band_dft import BandDFT


def _definition(x: NDArray[np.float64], first: int, count: int) -> NDArray[np.complex128]:
    m = x.shape[-1]
    k = np.arange(first, first + count)[:, None]
    n = np.arange(m)[None, :]
    return np.asarray(x @ np.exp(-2j * np.pi * ((k * n) % m) / m).T)


@pytest.mark.parametrize(
    ("m", "chirped"),
    [(4099, True), (2 * 3 * 3413, True), (4096, False), (2**4 * 3**2 * 5 * 7, False), (1, False)],
    ids=["prime", "large-factor", "power-of-two", "smooth", "one"],
)
def test_the_band_equals_the_dft_definition_at_any_record_length(m: int, chirped: bool) -> None:
    rng = np.random.default_rng(m)
    x = rng.standard_normal((3, m))
    first, count = (0, 1) if m == 1 else (1, min(40, m // 2))
    band = BandDFT(m, first=first, count=count)
    assert band.chirped is chirped
    want = _definition(x, first, count)
    np.testing.assert_allclose(band(x), want, rtol=0, atol=1e-11 * np.abs(want).max())


def test_the_band_may_start_anywhere_and_reach_nyquist() -> None:
    m = 1009  # prime
    x = np.random.default_rng(1).standard_normal(m)
    band = BandDFT(m, first=480, count=m // 2 + 1 - 480)
    want = _definition(x[None, :], 480, m // 2 + 1 - 480)[0]
    np.testing.assert_allclose(band(x), want, rtol=0, atol=1e-10 * np.abs(want).max())


def test_a_band_outside_the_record_or_a_wrong_length_is_refused() -> None:
    with pytest.raises(ValueError, match="not within"):
        BandDFT(100, first=40, count=20)
    with pytest.raises(ValueError, match="99 samples for a DFT of 100"):
        BandDFT(100, first=1, count=5)(np.zeros(99))

"""Measurement model: additive Gaussian noise at a given SNR and the 100 Hz low-pass (SPEC §1).

The noise follows the paper (section 4.6.2, after ref. [37]): zero-mean Gaussian with standard
deviation ``std(true signal) / SNR`` per channel. The low-pass is a zero-phase (forward-backward)
Butterworth filter, so it shifts no feature in time; order 4 → an effective order 8 magnitude.
"""

from __future__ import annotations

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from .._validate import finite_array, positive, positive_int
from ..errors import ConfigError, DataError

__all__ = ["add_noise", "lowpass", "noise_sigma"]

Float = np.float64


def noise_sigma(signal: ArrayLike, snr: float) -> NDArray[Float]:
    """Noise standard deviation per channel, ``std(signal, axis=0) / snr`` [signal units]."""
    x = finite_array("signal", signal)
    return np.atleast_1d(np.std(x, axis=0) / positive("snr", snr))


def add_noise(
    signal: ArrayLike, snr: float, *, seed: int, reference: ArrayLike | None = None
) -> tuple[NDArray[Float], NDArray[Float]]:
    """Add zero-mean Gaussian noise with ``std = std(reference)/snr`` to each column.

    Parameters
    ----------
    signal : array_like, shape (n,) or (n, n_channels)
    snr : float
        Signal-to-noise ratio of standard deviations (the paper's 20 → 5 % noise).
    seed : int
        Seed of the noise generator.
    reference : array_like, shape (m, n_channels), optional
        The signal whose standard deviation sets the noise level (SPEC §1: the true signal on
        the bridge); default ``signal`` itself.

    Returns
    -------
    noisy : ndarray, same shape as ``signal``
    sigma : ndarray, shape (n_channels,)
        The standard deviation used for each channel.
    """
    x = finite_array("signal", signal)
    sigma = noise_sigma(x if reference is None else reference, snr)
    rng = np.random.default_rng(seed)
    return x + rng.standard_normal(x.shape) * (sigma if x.ndim > 1 else sigma[0]), sigma


def lowpass(
    signal: ArrayLike, fs: float, cutoff: float = 100.0, *, order: int = 4, axis: int = 0
) -> NDArray[Float]:
    """Zero-phase Butterworth low-pass along ``axis`` (default 0: samples first).

    Parameters
    ----------
    signal : array_like, shape (n,) or (n, n_channels), or any with the samples along ``axis``
    fs : float
        Sampling rate [Hz].
    cutoff : float
        -3 dB frequency of each pass [Hz]; must be below ``fs/2``.
    order : int
        Butterworth order of each pass.
    axis : int
        The samples' axis.
    """
    x = finite_array("signal", signal)
    positive("fs", fs)
    positive("cutoff", cutoff)
    positive_int("order", order, maximum=12)
    if cutoff >= fs / 2.0:
        raise ConfigError(f"cutoff must be < fs/2 = {fs / 2:g} Hz (got {cutoff!r})")
    sos = scipy.signal.butter(order, cutoff, btype="low", fs=fs, output="sos")
    n = x.shape[axis]
    padlen = min(n - 1, 3 * (2 * len(sos) + 1) * 10)
    if n < 16:
        raise DataError(f"signal too short to filter ({n} samples)")
    return scipy.signal.sosfiltfilt(sos, x, axis=axis, padlen=padlen)

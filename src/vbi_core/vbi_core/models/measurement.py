"""Measurement model: additive Gaussian noise at a given SNR and the 100 Hz low-pass (SPEC §1).

The noise follows the paper (section 4.6.2, after ref. [37]): zero-mean Gaussian with standard
deviation ``std(true signal) / SNR`` per channel. The low-pass is a zero-phase (forward-backward)
Butterworth filter, so it shifts no feature in time; order 4 → an effective order 8 magnitude.
At a varying speed the same filter is applied along the distance travelled
(:func:`lowpass_along`), so that both wheels' road content is filtered alike.
"""

from __future__ import annotations

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from .._validate import finite_array, positive, positive_int
from ..errors import ConfigError, DataError

__all__ = ["add_noise", "lowpass", "lowpass_along", "noise_sigma"]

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


def lowpass_along(
    signal: ArrayLike, position: ArrayLike, fs: float, cutoff: float = 100.0, *, order: int = 4
) -> NDArray[Float]:
    """:func:`lowpass` along the distance travelled: cut-off ``cutoff / v̄`` [1/m], ``v̄`` the mean
    speed, for samples taken at a varying speed.

    The road reaches the two axles' accelerometers as a function of position, at the speed each
    wheel has when it passes a point: braking at ``a``, the rear wheel passes it slower by about
    ``a L / v`` (``L`` the wheelbase). A low-pass in time then cuts the two wheels' road content at
    different wavenumbers, which the front-rear profile comparison reads as a mismatch: noise-free,
    +2 m/s² at 20 m/s on the 15 m bridge gave a misfit ratio of 1.57 (``model_mismatch``) with
    the pipeline's 100 Hz, 0.06 with this filter. The samples are interpolated (cubic spline) to
    uniform steps of the mean sample spacing in ``position``, filtered there and interpolated back.
    At a constant speed (speed range ≤ 1e-3 of its mean) or when ``position`` does not increase
    strictly it is :func:`lowpass` itself, to the bit.

    Parameters
    ----------
    signal : array_like, shape (n, n_channels)
        The samples, first axis in time.
    position : array_like, shape (n,)
        Distance travelled at each sample [m].
    fs : float
        Sampling rate [Hz].
    cutoff : float
        -3 dB frequency of each pass at the mean speed [Hz].
    order : int
        Butterworth order of each pass.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(8192) / 8192.0
    >>> x = 15.0 * t + t**2  # accelerating at 2 m/s² from 15 m/s
    >>> road = np.stack([np.sin(2 * np.pi * 2.0 * x)] * 2, axis=1)  # 2 cycles per metre
    >>> out = lowpass_along(road, x, 8192.0, cutoff=100.0)  # 100 Hz at 16 m/s: 6.25 / m
    >>> bool(np.allclose(out[500:-500], road[500:-500], atol=1e-3))
    True
    """
    x = finite_array("signal", signal)
    pos = finite_array("position", position)
    if pos.shape != x.shape[:1]:
        raise DataError(f"position must have one value per sample ({x.shape[0]}; got shape {pos.shape})")
    step = np.diff(pos)
    if step.size == 0 or np.any(step <= 0.0):
        return lowpass(x, fs, cutoff, order=order)
    speed = step * fs
    if float(np.ptp(speed)) <= 1e-3 * float(np.mean(speed)):
        return lowpass(x, fs, cutoff, order=order)
    uniform = np.linspace(pos[0], pos[-1], pos.size)
    dx = float(uniform[1] - uniform[0])
    resampled = scipy.interpolate.make_interp_spline(pos, x, k=3, axis=0)(uniform)
    filtered = lowpass(resampled, 1.0 / dx, cutoff / (dx * fs), order=order)
    return np.asarray(scipy.interpolate.make_interp_spline(uniform, filtered, k=3, axis=0)(pos), dtype=Float)

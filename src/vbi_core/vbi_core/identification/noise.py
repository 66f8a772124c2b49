"""Accelerometer noise from the data, and what steps 1-6 make of it.

Two pieces of the noise-aware estimator (:mod:`.likelihood`):

* :func:`estimate_noise_sigma`: the white-noise standard deviation of each axle channel from
  the spectrum far above the signal band (1-3.5 kHz at 8192 Hz), where the vehicle's
  accelerations carry no power and white sensor noise is flat at ``σ²/(fs/2)``.
* :func:`residual_psd`: the closed-form noise spectrum of the second difference of the
  front/rear profile mismatch ``d = r_est,1 − r_est,2`` (eq. 1 of the issue-12 research
  report). Steps 1-3 are linear in the accelerations ``a``; with ``A = T⁻ᵀ M T⁻¹``,
  ``w_v,i = a_i/s² + (A a)_i/(K_i + C_i s)``, so ``D² d`` is stationary with spectrum

  ``S(f) = Σ_i σ_i² |(2 cos ωΔt − 2) (G_1i − e^{jωτ} G_2i) |B(f)|²|²``,
  ``G = diag(1/s²) + diag(1/(K + C s)) A``, ``τ = (D1 + D2)/v``,

  ``|B|²`` the zero-phase Butterworth low-pass. It leaves out the noise that enters the bridge
  model through the contact forces and the taper's leakage; the likelihood adds those by a
  parametric bootstrap and uses this spectrum as its floor.

References
----------
Welch, P. D. (1967), The use of the FFT for the estimation of power spectra, IEEE Trans. Audio
Electroacoust. 15(2). Brillinger, D. R. (1981), *Time Series: Data Analysis and Theory*, §5.
"""

from __future__ import annotations

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from .._validate import finite_array, positive
from ..errors import DataError
from ..models.vehicle_model import VehicleModel

__all__ = [
    "NEGLIGIBLE_NOISE",
    "NOISE_BAND",
    "estimate_noise_sigma",
    "negligible_noise",
    "noise_band_for",
    "residual_psd",
]

Float = np.float64

#: Band assumed to hold accelerometer noise only at 8192 Hz [Hz].
NOISE_BAND: tuple[float, float] = (1000.0, 3500.0)


#: σ̂ over the record's rms acceleration below which a record has no noise to low-pass: noise-free
#: synthetic data show 1e-6-1e-5 (the simulators' numerical content), SNR 10⁴ 1e-4, a real
#: accelerometer 1e-3-1e-1. Filtered anyway, a noise-free 12 m crossing at 30 m/s of a hostile
#: tester's 4-DOF truck was ``model_mismatch`` (misfit 5.9 at 100 Hz, 0.11 unfiltered; session 36).
NEGLIGIBLE_NOISE = 3e-5


def negligible_noise(sigma: ArrayLike, acceleration: NDArray[Float]) -> bool:
    """Whether every channel's noise σ̂ (2,) [m/s²] is below :data:`NEGLIGIBLE_NOISE` of its rms
    acceleration ((n, 2) [m/s²]): nothing for the low-pass to cut."""
    rms = np.sqrt(np.mean(np.square(acceleration), axis=0))
    return bool(np.all(np.asarray(sigma, dtype=float) <= NEGLIGIBLE_NOISE * rms))


def noise_band_for(fs: float, band: tuple[float, float] = NOISE_BAND) -> tuple[float, float]:
    """``band`` clipped to the sampling rate: at most 85 % of Nyquist, at least 60 % of the upper
    edge below it (for a record sampled slower than 8192 Hz) [Hz]."""
    nyq = 0.5 * positive("fs", fs)
    hi = min(band[1], 0.85 * nyq)
    lo = min(band[0], 0.6 * hi)
    return lo, hi


def estimate_noise_sigma(
    acceleration: ArrayLike,
    fs: float,
    *,
    band: tuple[float, float] = NOISE_BAND,
    nperseg: int = 512,
) -> NDArray[Float]:
    """White-noise standard deviation of each axle channel from the spectrum above the signal.

    The median of the Welch PSD over ``band`` (robust to the odd spectral line), corrected from
    median to mean for its χ²_ν/ν scatter, times ``fs/2`` (one-sided PSD of white noise).

    Parameters
    ----------
    acceleration : array_like, shape (n, 2)
        Raw axle accelerations [m/s²], **before** any low-pass.
    fs : float
        Sampling rate [Hz].
    band : (float, float)
        Noise-only band [Hz] (clipped by :func:`noise_band_for`).
    nperseg : int
        Welch segment length.

    Returns
    -------
    sigma : ndarray, shape (2,)
        Noise standard deviation per channel [m/s²]; measured to about 1 % (research report:
        σ̂/σ = 1.000 ± 0.01 over 1134 crossings).
    """
    x = finite_array("acceleration", acceleration, ndim=2)
    if x.shape[0] < 64:
        raise DataError(f"too few samples to estimate the noise ({x.shape[0]})")
    lo, hi = noise_band_for(fs, band)
    seg = min(nperseg, x.shape[0])
    f, p = scipy.signal.welch(x, fs=fs, nperseg=seg, axis=0, detrend="constant")
    sel = (f >= lo) & (f <= hi)
    if not np.any(sel):
        raise DataError(f"no spectral line in the noise band {lo:g}-{hi:g} Hz at fs = {fs:g} Hz")
    nu = 2.0 * max(1, 2 * x.shape[0] // seg - 1)  # degrees of freedom of a Welch ordinate
    med_over_mean = float(scipy.stats.chi2.median(nu) / nu)
    level = np.median(p[sel], axis=0) / med_over_mean
    return np.asarray(np.sqrt(level * fs / 2.0), dtype=Float)


def residual_psd(
    vehicle: VehicleModel,
    speed: float,
    fs: float,
    freqs: ArrayLike,
    sigma: ArrayLike,
    *,
    lowpass: float = 100.0,
    order: int = 4,
) -> NDArray[Float] | None:
    """Closed-form noise spectrum of ``D² d`` (module docstring), ``E|FFT_k|²/m`` per bin.

    Parameters
    ----------
    vehicle : VehicleModel
        A model with ``noise_transfer(s)``, the transfer matrix (n_f, 2, 2) of its steps 1-3 from
        the accelerometer channels to the wheel displacements (the half-car's
        ``G = diag(1/s²) + diag(1/(K + C s)) A``); for a model without it, ``None``.
    speed : float
        [m/s] (the wheels' delay ``τ = wheelbase/v``).
    fs : float
        Sampling rate [Hz].
    freqs : array_like, shape (n_f,)
        Frequencies [Hz].
    sigma : array_like, shape (2,)
        Noise standard deviation of the front and rear channel [m/s²].
    lowpass, order : float, int
        The zero-phase Butterworth low-pass before step 1 (0 = none).

    Returns
    -------
    psd : ndarray, shape (n_f,), or None
        [m²] per bin of the unnormalised FFT divided by the record length.
    """
    transfer = getattr(vehicle, "noise_transfer", None)
    if transfer is None:
        return None
    f = np.asarray(freqs, dtype=float)
    sig = np.asarray(sigma, dtype=float)
    om = 2.0 * np.pi * f
    d2 = 2.0 * np.cos(om / fs) - 2.0  # zero at f = 0, where the transfer is not evaluated
    g = transfer(1j * np.where(om > 0, om, 1.0))  # (n_f, 2 wheels, 2 channels)
    if lowpass > 0:
        sos = scipy.signal.butter(order, lowpass, btype="low", fs=fs, output="sos")
        _, hb = scipy.signal.sosfreqz(sos, worN=f, fs=fs)
        lp = np.abs(hb) ** 2
    else:
        lp = np.ones_like(f)
    shift = np.exp(1j * om * vehicle.wheelbase / speed)
    out = np.zeros_like(f)
    for i in range(2):  # input channel
        out += sig[i] ** 2 * np.abs(d2 * (g[:, 0, i] - shift * g[:, 1, i]) * lp) ** 2
    return np.asarray(out, dtype=Float)

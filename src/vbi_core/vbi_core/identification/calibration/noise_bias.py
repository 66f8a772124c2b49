"""The sensor noise's own pull on the approach calibration, and its removal (issue 22).

The approach fit (:mod:`.fit`) minimises ``‖r(p)‖²``, ``r = s(p) + N(p)``: the mismatch of the
road under the two wheels and the noise's share of it. Steps 1-3 pass the accelerometer noise
through the vehicle model itself (the half-car's ``G = diag(1/s²) + diag(1/(K + C s)) A``,
:func:`~.noise.residual_psd`), so the noise's energy ``‖N(p)‖²`` depends on ``p``: it falls as
the suspension damping ``C`` rises (more of the noise filtered out above ``K/(2π C)``) and as the
pitch inertia falls (a smaller ``A``). The least-squares estimate trades a little road mismatch
for less noise: measured on the 35 m bridge at 29 m/s, SNR 10 (16 noise draws, the configured
vehicle true), ``C1`` +2.7 %, ``C2`` +3.5 % (1.3-1.4 standard errors each), the inertia −0.36 %.
The position search then takes that vehicle error up as a shift of the wheels (δ −0.26 m on
average) and ξ follows (+8 %), while each run's own fit looked good.

The score of the fit, ``Jᵀ r``, has the expectation ``E[J_Nᵀ N]`` at the true ``p`` (the cross
terms of road and noise vanish): a corrected score ``Jᵀ r − E[J_Nᵀ N] = 0`` is unbiased (the
corrected-score estimator of errors-in-variables models, Nakamura 1990, Biometrika 77(1)).
From the least-squares optimum, one Newton step solves it:
``Δp = (JᵀJ − E[J_Nᵀ J_N])⁻¹ E[J_Nᵀ N]`` (the corrected score's expected slope; for a
regression on a noisy regressor the step gives the classical corrected estimator
``Σ x̃ỹ / (Σ x̃² − n σ²)`` exactly), the expectations over white noise of the record's own ``σ̂`` per
channel, low-passed as the record was, through the same problem (``N`` and ``J_N`` are the
problem's residual and Jacobian of the noise alone: the problem is affine in the accelerations,
so those of a zero record are subtracted). ``J_Nᵀ N`` is a quadratic form of the noise with a
relative scatter of about ``√(2/ν)`` (ν the residual's degrees of freedom, hundreds): a few
draws estimate its mean well (:data:`NOISE_DRAWS`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...models.measurement import lowpass as lowpass_filter
from ..record import AxleRecord

__all__ = ["NOISE_DRAWS", "noise_bias"]

Float = np.float64
#: White-noise draws of ``E[J_Nᵀ N]`` (:func:`noise_bias`).
NOISE_DRAWS = 4
#: Noise below this fraction of the record's rms acceleration (SNR > 10⁴, e.g. a synthetic
#: noise-free record's σ̂) is not drawn: its pull, second order in σ, is below 1e-8 of the signal's.
NEGLIGIBLE = 1e-4
#: Their seed (the draws estimate an expectation: the same for every record).
NOISE_SEED = 20221


class _Problem(Protocol):
    def evaluate(self, p: NDArray[Float], jacobian: bool = True) -> tuple[NDArray[Float], NDArray[Float]]: ...


def noise_bias(
    make: Callable[[AxleRecord], _Problem],
    record: AxleRecord,
    p: NDArray[Float],
    jac: NDArray[Float],
    sigma: ArrayLike,
    *,
    lowpass: float = 0.0,
    draws: int = NOISE_DRAWS,
) -> NDArray[Float]:
    """The step ``Δp`` [-] (log-factors) that removes the noise's pull from a least-squares
    optimum ``p`` of the approach problem (module docstring).

    Parameters
    ----------
    make : callable
        The approach problem for a record with ``record``'s positions (the same window, stride
        and projection).
    record : AxleRecord
        The fitted record (its positions, rate and length).
    p : ndarray, shape (n_fit,)
        The least-squares optimum.
    jac : ndarray, shape (n_res, n_fit)
        The problem's Jacobian of the record at ``p``.
    sigma : array_like, shape (2,)
        The white noise's standard deviation per channel [m/s²], before any low-pass.
    lowpass : float
        The zero-phase low-pass the record went through [Hz] (0: none).
    draws : int
        Noise draws.

    Returns
    -------
    ndarray, shape (n_fit,)
        Zeros when ``sigma`` is below :data:`NEGLIGIBLE` of the record's rms acceleration.
    """
    sig = np.asarray(sigma, dtype=float)
    level = np.sqrt(np.mean(record.acceleration**2, axis=0))
    if not (np.all(np.isfinite(sig)) and np.any(sig > NEGLIGIBLE * level)) or draws < 1:
        return np.zeros(p.size)
    rng = np.random.default_rng(NOISE_SEED)
    fs = record.sampling_rate

    def problem(acc: NDArray[Float]) -> _Problem:
        return make(AxleRecord(acc, record.position, fs, record.t0))

    r0, j0 = problem(np.zeros_like(record.acceleration)).evaluate(p)  # the affine part
    score = np.zeros(p.size)
    gauss = np.zeros((p.size, p.size))
    for _ in range(draws):
        noise = rng.standard_normal(record.acceleration.shape) * sig
        if lowpass > 0.0:
            noise = lowpass_filter(noise, fs, lowpass)
        r, j = problem(noise).evaluate(p)
        score += (j - j0).T @ (r - r0)
        gauss += (j - j0).T @ (j - j0)
    a = jac.T @ jac
    for h in (a - gauss / draws, a):  # the corrected score's slope; JᵀJ when that is not definite
        try:
            np.linalg.cholesky(h)
            return np.asarray(np.linalg.solve(h, score / draws), dtype=Float)
        except np.linalg.LinAlgError:
            continue
    return np.zeros(p.size)

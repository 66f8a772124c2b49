"""The sensor noise's own share of the bridge-section mismatch: the misfit check's floor (issue 24).

The misfit check (:mod:`.chain`) compares the rms of the drift-projected mismatch on the bridge
with a floor. The floor was the approach fit's residual: the noise's share of the approach
mismatch. That is the bridge's only when steps 1-3 treat the noise the same on both stretches.
With axle masses and sensors on the axles they do not: the approach fit projects out the
model's free vibration (its ``transient_basis``), which holds most of the noise that steps 1-3
pass through the body-on-suspension modes, and the bridge section cannot (the bridge drives
those modes): at SNR 50 on the 35 m bridge the true vehicle's bridge mismatch was 4.6× the
approach floor, and every noisy 4-DOF crossing said ``model_mismatch``.

:func:`bridge_noise_rms` measures the floor where it applies: white noise of the record's own
``σ̂`` per channel, low-passed as the record was, through steps 1-5 of the crossing (as the
likelihood's bootstrap, :meth:`~.likelihood.WhittleLikelihood._bootstrap`: the pipeline is
affine in the accelerations, so the noise's mismatch is that of a pure-noise record started at
rest, its contact forces ``−F_t``), with the same drift projected out.
"""

from __future__ import annotations

import math

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from ...models.measurement import lowpass as lowpass_filter
from ...models.vehicle_model import WheelMotion
from ..inversion import ProfileInversion
from ..likelihood import bridge_window
from ..objectives import RError
from ..record import AxleRecord
from ..response import BridgeResponse

__all__ = ["FLOOR_DRAWS", "bridge_noise_rms", "free_tyre_force", "misfit_noise"]

Float = np.float64
#: Noise draws of :func:`bridge_noise_rms` (they also give the mean square's degrees of freedom:
#: with axle sensors on the 35 m bridge at 20 m/s, SNR 50, the draws' rms ranged 0.8-6.4e-4 m,
#: ν ≈ 1.5, against hundreds for the paper's half-car).
FLOOR_DRAWS = 16
_SEED = 24


def bridge_noise_rms(
    inv: ProfileInversion,
    response: BridgeResponse,
    xi: float,
    basis: NDArray[Float],
    sigma: ArrayLike,
    *,
    lowpass: float = 0.0,
    draws: int = FLOOR_DRAWS,
) -> tuple[float, float]:
    """Expected rms [m] of the noise's own drift-projected mismatch on the bridge (module doc),
    and the degrees of freedom ν of its mean square (Satterthwaite: ``2 E[X]²/var X`` over the
    draws; the mean square of one crossing's noise is about ``E[X] χ²_ν/ν``).

    Parameters
    ----------
    inv, response
        Steps 1-4 of the crossing.
    xi : float
        Damping ratio of the bridge model [-].
    basis : ndarray, shape (n_front, k)
        Orthonormal drift basis projected out (:class:`~.location.DriftProjectedRError`'s ``q``).
    sigma : array_like, shape (2,)
        White-noise standard deviation of the two channels [m/s²], before any low-pass.
    lowpass : float
        The zero-phase low-pass the record went through [Hz] (0: none).
    draws : int
        Noise draws.

    Returns
    -------
    (float, float)
        ``(0, inf)`` when ``sigma`` is 0; NaN when the mismatch's samples do not match ``basis``.
    """
    sig = np.asarray(sigma, dtype=float)
    if not (np.all(np.isfinite(sig)) and float(sig.max()) > 0.0):
        return 0.0, math.inf
    rec, offset = bridge_window(inv)
    fs = rec.sampling_rate
    geometry = ProfileInversion(
        AxleRecord(np.zeros_like(rec.acceleration), rec.position, fs, rec.t0),
        inv.vehicle,
        inv.span,
        np.zeros(inv.initial_state.size),
        inv.options,
    )
    resp = response if offset == 0 and rec is inv.record else response.window(geometry, offset)
    objective = RError(geometry, resp)
    rng = np.random.default_rng(_SEED)
    noise = rng.standard_normal((draws, *rec.acceleration.shape)) * sig
    if lowpass > 0.0:
        noise = np.stack([lowpass_filter(n, fs, lowpass) for n in noise])
    motion = geometry.motion(noise)
    dv = geometry.profile_difference(geometry.linear_correction(motion.wheel_displacement))
    d = objective.for_records(dv, resp.with_forces(-free_tyre_force(geometry, motion))).differences(
        np.array([xi])
    )[:, 0]
    if d.shape[-1] != basis.shape[0]:
        return math.nan, math.nan
    r = d - (d @ basis) @ basis.T
    energy = np.mean(r**2, axis=-1)  # per draw
    mean, var = float(np.mean(energy)), float(np.var(energy, ddof=1)) if draws > 1 else 0.0
    return math.sqrt(mean), (2.0 * mean**2 / var if var > 0.0 else math.inf)


def free_tyre_force(geometry: ProfileInversion, motion: WheelMotion) -> NDArray[Float]:
    """The tyre forces of noise records (draws, n, 2) [N] without the free vibration that steps
    1-3 fit and remove from the data's forces (:class:`~.inversion.ProfileInversion`, a model
    with a ``transient_basis``): the noise's share of it is removed from the data too."""
    tyre = motion.tyre_force
    if geometry.transient.shape[0] == 0:
        return tyre
    coef = geometry._drift_coefficients(motion.wheel_displacement)
    if coef is None:
        return tyre
    return np.asarray(
        tyre - np.tensordot(coef[..., 3:], geometry.transient_force, axes=([-1], [0])), dtype=Float
    )


def misfit_noise(
    inv: ProfileInversion,
    response: BridgeResponse,
    xi: float,
    basis: NDArray[Float],
    sigma: ArrayLike,
    *,
    lowpass: float,
    level: float,
    threshold: float,
) -> float:
    """The noise's level in the bridge mismatch for the misfit check [m]: the expected rms of
    :func:`bridge_noise_rms`, widened so that ``threshold`` times it is the ``1 − level`` quantile
    of one crossing's noise alone, ``√(χ²_ν(1 − level)/ν)``, when that exceeds ``threshold``
    (with axle sensors ν ≈ 1.5: one crossing's noise scatters by 8×). 0 when not computable."""
    rms, dof = bridge_noise_rms(inv, response, xi, basis, sigma, lowpass=lowpass)
    if not math.isfinite(rms):
        return 0.0
    spread = math.sqrt(float(scipy.stats.chi2.isf(level, dof)) / dof) if math.isfinite(dof) else 1.0
    return rms * max(1.0, spread / threshold)

"""The calibrated chain's misfit test (:func:`~.chain.identify_calibrated`): is the bridge-section
mismatch left at ξ̂ more than noise and the models' tolerance explain?

The drift-projected mismatch's rms over the bridge is compared with a floor, ``hypot(noise,
MODEL_TOLERANCE · signal)`` (``signal`` the bridge's rms displacement under the front wheel).
The noise part is the approach fit's residual: on the approach road the same noise passes steps
1-3 as on the bridge (the paper's half-car: 2.2e-5 m on both, docs/vehicle_axles.md).

Not with axle sensors (a vehicle whose body's free vibration is fitted on the approach,
``transient_basis``): that fit's variable projection absorbs the noise the body's resonance on its
suspension makes narrowband, and the bridge section's fixed correction cannot, so the approach's
floor was 4× too low (2.8e-4 against 6.7e-5 m with the true models) and every noisy crossing said
``model_mismatch``. There the noise's own share is measured instead: the likelihood's bootstrap
draws (white noise of σ̂ through steps 1-5, :class:`~..likelihood.WhittleLikelihood`), projected
as the data are (:func:`noise_floor`). A mismatch within it says nothing either way: the status
stays ``model_mismatch`` (not fused), the reason says so, and the bridge stiffness is not refitted
to noise (it never explained such a crossing: 54 true-model runs, docs/vehicle_axles.md). Why not
``low_confidence``: within the same noise the test cannot see a bridge model 10 % off in EJ or
mass either (4 of 18 such runs flagged at SNR 50), and fused, such crossings would agree on a
biased ξ.
"""

from __future__ import annotations

import math

import numpy as np

from ...models.vehicle_model import VehicleModel
from ..estimate import Status
from ..response import BridgeResponse
from ..uncertainty import MODEL_TOLERANCE
from .location import DriftProjectedRError

__all__ = ["fits_free_vibration", "misfit", "misfit_status", "noise_floor"]


def fits_free_vibration(vehicle: VehicleModel, sampling_rate: float) -> bool:
    """Whether the model's unknown initial state adds a free vibration that the identification
    fits on the approach road (``transient_basis``: axle sensors on a model with axle masses)."""
    basis = getattr(vehicle, "transient_basis", None)
    return basis is not None and basis(2, 1.0 / sampling_rate)[0].shape[0] > 0


def misfit(
    projected: DriftProjectedRError, response: BridgeResponse, xi: float, approach_residual: float
) -> tuple[float, float, float, float]:
    """``(rms [m], floor [m], rms / floor, signal [m])`` of the projected bridge mismatch at ξ."""
    rms = math.sqrt(projected(xi) / projected.front.size) if math.isfinite(xi) else math.nan
    w_b = response.displacement(xi)
    signal = float(np.sqrt(np.mean(w_b[projected.front, 0] ** 2)))
    floor = math.hypot(approach_residual, MODEL_TOLERANCE * signal)
    return rms, floor, rms / floor if floor > 0 else math.nan, signal


def noise_floor(objective: object, projected: DriftProjectedRError, signal: float) -> float:
    """``hypot(noise, MODEL_TOLERANCE · signal)`` [m] with ``noise`` the rms of the likelihood's
    pure-noise draws projected as the data are (their mean square over draws and samples); NaN
    when the objective drew none at σ̂ (not the likelihood; a record without noise)."""
    d = getattr(objective, "noise_differences", None)
    if d is None or d.shape[-1] != projected.front.size:
        return math.nan
    q = projected.q
    r = d - (d @ q) @ q.T
    return math.hypot(float(np.sqrt(np.mean(r**2))), MODEL_TOLERANCE * signal)


def misfit_status(
    status: Status, rms: float, floor: float, ratio: float, noise: float, threshold: float
) -> tuple[Status, str]:
    """The estimate's status after the test, and what to add to its reason (or ``""``): ``ratio``
    = rms / floor, ``noise`` = rms / :func:`noise_floor` (NaN where not measured)."""
    if not (math.isfinite(ratio) and ratio > threshold):
        return status, ""
    if noise <= threshold:  # the noise explains it, and would explain a model error as well
        return "model_mismatch", (
            f"bridge-section mismatch {rms:.3g} m is {ratio:.3g}× the approach floor {floor:.3g} m, and "
            f"{noise:.3g}× (≤ {threshold:g}) what the accelerometer noise leaves through steps 1-3 "
            "(axle sensors): this crossing cannot tell a model error from its noise, so it is not "
            "fused (a bridge model 10 % off in EJ or mass is within that noise too)"
        )
    return "model_mismatch", (
        f"bridge-section mismatch {rms:.3g} m is {ratio:.3g}× the floor {floor:.3g} m (approach noise "
        f"floor and model tolerance; > {threshold:g}): the models do not explain the data"
    )

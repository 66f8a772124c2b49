"""The calibrated chain's misfit test with axle sensors (identification/calibration/misfit.py).

With axle sensors the body's free vibration is fitted on the approach road, and that fit absorbs
the narrowband noise the approach's floor was measured on: every noisy 4-DOF crossing said
``model_mismatch`` with the true models (the mismatch 4× the approach floor), "the models do not
explain the data", and refitted the bridge stiffness to the noise. The noise's own share of the
bridge mismatch is now measured by the likelihood's draws; within it the reason says that the
crossing cannot tell a model error from its noise (the status stays: not fused), and no EJ is fitted.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vbi_core import AxleRecord, Bridge, HalfCarAxles, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import IdentificationOptions
from vbi_core.identification.calibration.chain import identify_calibrated
from vbi_core.identification.calibration.location import DriftProjectedRError
from vbi_core.identification.calibration.misfit import misfit_status, noise_floor
from vbi_core.identification.calibration.options import CalibrationOptions
from vbi_core.identification.inversion import ProfileInversion
from vbi_core.identification.likelihood import WhittleLikelihood
from vbi_core.identification.response import BridgeResponse

#: A bridge of no preset (f1 ≈ 3.9 Hz), ξ 2.4 %.
BRIDGE = Bridge(
    span=27.0, youngs_modulus=3.3e10, second_moment=2.2, mass_per_length=19000.0, damping_ratio=0.024
)
TRUCK = HalfCarAxles.two_axle_truck()
OPTS = IdentificationOptions(lowpass=100.0)


def _scenario(noise: int, snr: float = 50.0) -> Scenario:
    return Scenario(
        bridge=BRIDGE, vehicle=TRUCK, road=RoadSpec(road_class="A", seed=3), speed=19.0,
        approach=60.0, run_out=5.0, snr=snr, noise_seed=noise,
    )  # fmt: skip


def test_the_status_after_the_misfit_test() -> None:
    # within the approach floor: unchanged
    assert misfit_status("ok", 1e-4, 1e-4, 1.0, math.nan, 1.5) == ("ok", "")
    # beyond it but within the noise: not fused, and said so
    status, said = misfit_status("ok", 3e-4, 1e-4, 3.0, 1.1, 1.5)
    assert status == "model_mismatch"
    assert "cannot tell a model error from its noise" in said
    # beyond the noise too, or the noise not measured (NaN: another model, a noise-free record)
    for noise in (2.0, math.nan):
        status, said = misfit_status("ok", 3e-4, 1e-4, 3.0, noise, 1.5)
        assert status == "model_mismatch"
        assert "the models do not explain the data" in said


def test_the_noise_floor_is_the_mismatch_independent_noise_leaves_on_the_true_models() -> None:
    """The likelihood's draws (white noise of σ̂ through steps 1-5) against the mismatch itself:
    the same crossing (the simulator's own model: no model error) with 12 independent noise draws,
    each through the whole of steps 1-5 and the drift projection at the true ξ and position. The
    mean square of one draw's projected mismatch has ~1.5 degrees of freedom with axle sensors,
    so the 12 draws' rms is known to ±25 % (2σ)."""
    xi = BRIDGE.damping_ratio
    measured, floors = [], []
    for k in range(12):
        rec, _ = AxleRecord.from_crossing(simulate_crossing(_scenario(100 + k)), approach=50.0, run_out=4.0)
        inv = ProfileInversion(rec, TRUCK, BRIDGE.span, None, OPTS)
        response = BridgeResponse(inv, BRIDGE, OPTS)
        projected = DriftProjectedRError(inv, response)
        measured.append(projected(xi) / projected.front.size)
        if k < 3:
            lik = WhittleLikelihood(inv, response)
            floors.append(noise_floor(lik, projected, 0.0))
    rms = math.sqrt(float(np.mean(measured)))
    for f in floors:
        assert f == pytest.approx(rms, rel=0.35)


def test_noisy_axle_sensor_crossings_of_the_true_models_say_the_noise_hides_a_model_error() -> None:
    for noise in (1, 2):
        rec, _ = AxleRecord.from_crossing(simulate_crossing(_scenario(noise)), approach=50.0, run_out=4.0)
        off = CalibrationOptions(calibrate=False)
        est = identify_calibrated(rec, TRUCK, BRIDGE, options=OPTS, calibration=off)
        assert est.calibration.misfit_ratio > 1.5  # the approach floor alone would say a model error
        assert "cannot tell a model error from its noise" in est.reason
        assert "the models do not explain the data" not in est.reason
        assert est.calibration.bridge_stiffness_factor == 1.0  # no EJ fitted to noise

"""Identification of the bridge damping from one crossing's axle record (paper section 3).

Modules by step: :mod:`.record` (what the vehicle measures), :mod:`.inversion` (steps 1-3),
:mod:`.response` (step 4), :mod:`.objectives` (steps 5-6, a registry), :mod:`.estimate` (the
estimate of one crossing), :mod:`.surface` (damping × stiffness searches), :mod:`.profiles`
(the road profile estimates), :mod:`.combine` (several crossings, the median),
:mod:`.noise` (accelerometer noise from the data), :mod:`.likelihood` (the whitened-likelihood
objective), :mod:`.uncertainty` (intervals), :mod:`.fusion` (several crossings, the joint
likelihood); :mod:`.calibration.fit` (the vehicle
calibrated on the approach road), :mod:`.calibration.location` (the bridge's position, the drift-projected
objective), :mod:`.calibration.chain` (the chain of both with the misfit check, issue 11);
:mod:`.calibration.odometry` (a smooth trajectory from noisy odometry, issue 14).
"""

from __future__ import annotations

from .calibration.chain import CalibrationOptions, identify_calibrated
from .calibration.result import VehicleCalibration
from .combine import CombinedEstimate, combine_estimates
from .estimate import DampingEstimate, Status, identify_damping
from .fusion import Fusion, FusionOptions, fuse_estimates
from .inversion import ProfileInversion
from .likelihood import WhittleLikelihood
from .objectives import OBJECTIVES, Objective, RError, make_objective, register_objective
from .options import ASSUMED_STATE, PAPER_GRID, IdentificationOptions
from .profiles import ProfileEstimate, estimated_profiles
from .record import AxleRecord
from .response import BridgeResponse
from .surface import ErrorSurface, error_surface

__all__ = [
    "ASSUMED_STATE",
    "OBJECTIVES",
    "PAPER_GRID",
    "AxleRecord",
    "BridgeResponse",
    "CalibrationOptions",
    "CombinedEstimate",
    "DampingEstimate",
    "ErrorSurface",
    "Fusion",
    "FusionOptions",
    "IdentificationOptions",
    "Objective",
    "ProfileEstimate",
    "ProfileInversion",
    "RError",
    "Status",
    "VehicleCalibration",
    "WhittleLikelihood",
    "combine_estimates",
    "error_surface",
    "estimated_profiles",
    "fuse_estimates",
    "identify_calibrated",
    "identify_damping",
    "make_objective",
    "register_objective",
]

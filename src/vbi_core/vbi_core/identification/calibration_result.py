"""What the approach-road calibration of the vehicle found (its result; the method is
:mod:`~vbi_core.identification.calibration`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

__all__ = ["CalibrationStatus", "VehicleCalibration"]

CalibrationStatus = Literal["calibrated", "nominal", "off"]


@dataclass(frozen=True)
class VehicleCalibration:
    """Vehicle and odometry factors estimated from one record, relative to the configured vehicle.

    Attributes
    ----------
    k1_factor, k2_factor, c1_factor, c2_factor : float
        Axle stiffness and damping of the calibrated vehicle over the configured one [-].
    distance_factor : float
        True distance over odometry distance [-].
    entrance_offset : float
        Bridge entrance along the odometry minus the configured one [m].
    time_offset : float
        Odometry stamps minus accelerometer stamps [s].
    approach_residual : float
        RMS mismatch of the two wheels' profile estimates on the approach road after
        calibration [m]: the noise floor of the misfit check.
    approach_length : float
        Road before the bridge the calibration used [m].
    status : {"calibrated", "nominal", "off"}
        ``nominal``: the record had too little approach road (the configured vehicle is used,
        the reason says why); ``off``: calibration was not asked for.
    reason : str
    fixed : tuple of str
        Parameters held at their configured values.
    """

    k1_factor: float = 1.0
    k2_factor: float = 1.0
    c1_factor: float = 1.0
    c2_factor: float = 1.0
    distance_factor: float = 1.0
    entrance_offset: float = 0.0
    time_offset: float = 0.0
    approach_residual: float = math.nan
    approach_length: float = 0.0
    status: CalibrationStatus = "off"
    reason: str = ""
    fixed: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict[str, object]:
        """Plain-data form (JSON-ready; NaN as ``None``)."""
        out: dict[str, object] = {}
        for k, v in self.__dict__.items():
            out[k] = (
                None if isinstance(v, float) and math.isnan(v) else (list(v) if isinstance(v, tuple) else v)
            )
        return out

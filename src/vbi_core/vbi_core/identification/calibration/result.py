"""What the approach-road calibration of the vehicle found (its result; the method is
:mod:`~vbi_core.identification.calibration.fit`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from ...models.vehicle_model import VehicleModel, with_factors
from ..record import AxleRecord
from .odometry import ODOMETRY_KNOT_SPACING, smooth_record

__all__ = ["CalibrationStatus", "VehicleCalibration", "calibrated_inputs"]

CalibrationStatus = Literal["calibrated", "nominal", "off"]


@dataclass(frozen=True)
class VehicleCalibration:
    """Vehicle and odometry factors estimated from one record, relative to the configured vehicle.

    Attributes
    ----------
    k1_factor, k2_factor, c1_factor, c2_factor : float
        Axle stiffness and damping of the calibrated vehicle over the configured one [-].
    inertia_factor : float
        Pitch inertia of the calibrated vehicle over the configured one [-].
    kt1_factor, kt2_factor : float
        Tyre stiffness of the calibrated vehicle over the configured one (a model with axle
        masses; 1 for the half-car) [-].
    distance_factor : float
        True distance over odometry distance [-].
    entrance_offset : float
        Bridge entrance along the odometry minus the configured one [m].
    time_offset : float
        Odometry stamps minus accelerometer stamps [s]. At constant speed an entrance error and a
        time offset are one position offset (``position_offset``) and cannot be told apart from
        one crossing: the whole offset is then reported as ``entrance_offset`` and this is 0.
    position_offset : float
        Found shift of the wheels against the bridge model: bridge coordinate =
        ``distance_factor`` × odometry distance from the configured entrance + this [m].
    approach_residual : float
        RMS mismatch of the two wheels' profile estimates on the approach road after
        calibration [m]: the noise floor of the misfit check.
    nominal_residual : float
        The same mismatch with the configured vehicle [m].
    approach_length : float
        Road before the bridge the calibration used [m].
    condition : float
        Condition number of the calibration's Jacobian (identifiability; NaN when not run).
    weakest : str
        The least identifiable combination of log-factors (the last right singular vector).
    bridge_residual : float
        RMS per sample of the drift-projected bridge-section mismatch at the estimate [m].
    misfit_ratio : float
        ``bridge_residual / sqrt(approach_residual² + (1e-3 · bridge signal RMS)²)``: far above 1
        means the models do not explain the bridge section (status ``model_mismatch``).
    bridge_stiffness_factor : float
        EJ of the bridge identified with ξ, of the configured model's (1: the configured bridge
        explained the data, or the joint fit did not, :mod:`.stiffness`) [-].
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
    inertia_factor: float = 1.0
    kt1_factor: float = 1.0
    kt2_factor: float = 1.0
    distance_factor: float = 1.0
    entrance_offset: float = 0.0
    time_offset: float = 0.0
    position_offset: float = 0.0
    approach_residual: float = math.nan
    nominal_residual: float = math.nan
    approach_length: float = 0.0
    condition: float = math.nan
    weakest: str = ""
    bridge_residual: float = math.nan
    misfit_ratio: float = math.nan
    bridge_stiffness_factor: float = 1.0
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


def calibrated_inputs(
    record: AxleRecord,
    vehicle: VehicleModel,
    calibration: VehicleCalibration,
    *,
    knot_spacing: float = ODOMETRY_KNOT_SPACING,
) -> tuple[AxleRecord, VehicleModel]:
    """The record in bridge coordinates and the vehicle as an estimate's calibration found them
    (for further analyses of the same crossing, e.g. the (ξ, EJ) surface); the positions
    smoothed as :func:`~.chain.identify_calibrated` did (``knot_spacing`` [s], its
    ``odometry_knot_spacing``; :func:`~.odometry.smooth_record`)."""
    cal = calibration
    record = smooth_record(record, knot_spacing=knot_spacing)
    x = cal.distance_factor * record.position + cal.position_offset
    out = AxleRecord(record.acceleration, x, record.sampling_rate, record.t0)
    if cal.status != "calibrated":
        return out, vehicle
    factors = {
        "k1": cal.k1_factor,
        "k2": cal.k2_factor,
        "c1": cal.c1_factor,
        "c2": cal.c2_factor,
        "inertia": cal.inertia_factor,
        "kt1": cal.kt1_factor,
        "kt2": cal.kt2_factor,
    }
    return out, with_factors(vehicle, factors)

"""Options of :func:`~.chain.identify_calibrated` (issue 11): what is calibrated on the
approach road, when the calibrated vehicle is used, and the thresholds of the misfit check."""

from __future__ import annotations

from dataclasses import dataclass

from ..._validate import non_negative, positive, positive_int
from ...errors import ConfigError
from ...parameters import check
from .fit import DEFAULT_FIT
from .location import BRIDGE_CUTOFF
from .odometry import ODOMETRY_KNOT_SPACING

__all__ = [
    "CALIBRATABLE",
    "CALIBRATION_SIGNIFICANCE",
    "MISMATCH_THRESHOLD",
    "SEARCH_MARGIN",
    "CalibrationOptions",
]

#: Names that ``CalibrationOptions.fixed`` accepts: the fitted factors and ``"position"``.
CALIBRATABLE: tuple[str, ...] = (*DEFAULT_FIT, "kt1", "kt2", "position", "bridge_stiffness")
#: ``misfit_ratio`` above which the estimate is ``model_mismatch`` (study: good runs ≤ 0.044
#: noise-free and ≤ 1.32 at SNR 20; EJ ±3 % and entrance errors ≥ 5.1 noise-free).
MISMATCH_THRESHOLD = 1.5
#: Level of the Wald test of the fitted factors against the configured vehicle below which the
#: calibrated vehicle is used: on the true vehicle W follows Hotelling's T² of the HAC covariance's
#: degrees of freedom (90 SNR-20 runs: W 1.6-24, ν 15-94), with K1 +3 % or C1 +20 % W = 400-8700;
#: without the test the calibration's scatter (C ±2 % at SNR 20) made the true-vehicle estimates
#: 2-4× worse (docs/calibration.md).
CALIBRATION_SIGNIFICANCE = 0.01
#: Road kept beyond the largest position offset searched [m]: the search's 0.05 m, the
#: interpolation stencil (a few samples) and the distance factor's scaling of the positions.
SEARCH_MARGIN = 0.5


@dataclass(frozen=True)
class CalibrationOptions:
    """Options of :func:`identify_calibrated`.

    Parameters
    ----------
    calibrate : bool
        Calibrate the vehicle on the approach road (False: the configured vehicle, status ``off``;
        the bridge is still located unless ``"position"`` is fixed).
    approach_length : float
        Longest approach road compared [m] (study: 40 m; 10 m is exact noise-free, the SNR-20
        scatter shrinks with length).
    min_approach_length : float
        Less available road → the configured vehicle, status ``nominal`` [m].
    fixed : tuple of str
        Held at their configured values, from :data:`CALIBRATABLE` (``"position"``: no search of
        the bridge position; ``"bridge_stiffness"``: no joint (ξ, EJ) estimate when the
        configured bridge does not explain the data, :mod:`.stiffness`).
    max_offset : float
        Largest position error of the wheels against the bridge searched [m] (an entrance error of
        ±2 m plus ±50 ms at 30 m/s); also the road kept free before the entrance. A record needs
        :attr:`search_room` after the rear axle leaves the bridge for the full search (less
        narrows it on that side).
    drift_cutoff : float
        Drift-projection cut-off of the approach and the bridge mismatch [Hz].
    mismatch_threshold : float
        ``misfit_ratio`` above which the status is ``model_mismatch``.
    grid_stride : int
        With the paper's grid (the default) and the refinement on, the final ξ search evaluates
        every ``grid_stride``-th value (0.5, 0.6, 0.8 … 6 % for 2; the bounded refinement then
        searches between the neighbours of the minimum): half the cost. A grid given by the user,
        or no refinement, uses the grid as it is.
    scan_step : float
        Step of the initial scan of the bridge position [m]. The basin of the minimum can be as
        narrow as the road's roughness makes it: ±0.6 m measured noise-free on the 35 m bridge at
        10 m/s, where 1.5 m steps (until issue 22's regeneration) picked the wrong basin and gave
        4.35 % ``model_mismatch`` for 3 % (0.75 m: 3.000 % ``ok``, the search's CPU unchanged).
    odometry_knot_spacing : float
        Knot spacing of the penalised cubic B-spline ``x(t)`` fitted to the record's positions
        before everything (:mod:`~.odometry`; smoothing by GCV, exact for constant speed and
        acceleration) [s]; 0: the positions as they are.
    significance : float
        The calibrated vehicle is used only when the approach road rejects the configured one:
        the fitted log-factors' Wald statistic (:func:`~.uncertainty.wald_statistic`) above
        its quantile ``1 − significance`` (Hotelling's T² with the covariance's effective degrees of
        freedom, :func:`~.uncertainty.wald_critical`); otherwise the configured vehicle
        (calibration status ``nominal`` with the statistic in the reason), its interval still
        widened by the fit's covariance. 0: always the calibrated vehicle.
    """

    calibrate: bool = True
    approach_length: float = 40.0
    min_approach_length: float = 30.0
    fixed: tuple[str, ...] = ()
    max_offset: float = 3.0
    drift_cutoff: float = BRIDGE_CUTOFF
    mismatch_threshold: float = MISMATCH_THRESHOLD
    grid_stride: int = 2
    scan_step: float = 0.75
    odometry_knot_spacing: float = ODOMETRY_KNOT_SPACING
    significance: float = CALIBRATION_SIGNIFICANCE

    @property
    def search_room(self) -> float:
        """Road the bridge-position search needs after the rear axle leaves the bridge [m]:
        ``max_offset`` plus :data:`SEARCH_MARGIN` (0 when the position is not searched). What
        the pipeline keeps after the bridge (:meth:`~vbi_core.pipeline.config.PipelineConfig.assembler`)
        follows from it."""
        if "position" in self.fixed or self.max_offset <= 0.0:
            return 0.0
        return self.max_offset + SEARCH_MARGIN

    def __post_init__(self) -> None:
        fixed = tuple(self.fixed)
        bad = [n for n in fixed if n not in CALIBRATABLE]
        if bad:
            raise ConfigError(
                f"fixed must name parameters of {', '.join(CALIBRATABLE)} (got {', '.join(bad)})"
            )
        object.__setattr__(self, "fixed", fixed)
        positive("approach_length", self.approach_length)
        positive("min_approach_length", self.min_approach_length)
        non_negative("max_offset", self.max_offset)
        non_negative("drift_cutoff", self.drift_cutoff)
        positive("mismatch_threshold", self.mismatch_threshold)
        positive_int("grid_stride", self.grid_stride, maximum=10)
        positive("scan_step", self.scan_step)
        check("odometry_knot_spacing", self.odometry_knot_spacing)
        check("calibration_significance", self.significance)

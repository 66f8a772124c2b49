"""Crossings → estimates, with the same code for the live identifier and ``vbi identify BAG``.

The nodes, the CLI and the tests use these functions, so a live estimate and the offline
estimate of the same data are computed by the same code.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ..errors import VbiError
from ..identification.calibrated import identify_calibrated
from ..identification.estimate import DampingEstimate, identify_damping
from ..identification.options import IdentificationOptions
from ..io.assembler import AssembledCrossing
from ..io.bag_reader import read_bag_crossings
from .config import PipelineConfig

__all__ = ["identify_bag", "identify_crossing", "rejected"]


def rejected(reason: str, crossing: AssembledCrossing | None = None) -> DampingEstimate:
    """A ``rejected`` estimate carrying ``reason``, stamped with the crossing's time span."""
    if crossing is None:
        return DampingEstimate.rejected(reason)
    return DampingEstimate.rejected(
        reason, enter_time=crossing.start_ns * 1e-9, exit_time=crossing.end_ns * 1e-9
    )


def identify_crossing(
    crossing: AssembledCrossing, cfg: PipelineConfig, options: IdentificationOptions | None = None
) -> DampingEstimate:
    """Identify one assembled crossing; incomplete or unusable data give a ``rejected`` estimate.

    ``options`` default to :meth:`PipelineConfig.identification_options`. With
    ``cfg.calibrate`` (the default) the vehicle is calibrated on the record's approach road and
    the bridge located (:func:`~vbi_core.identification.identify_calibrated`).
    """
    if not crossing.complete or crossing.record is None:
        return rejected("; ".join(crossing.problems) or "no data", crossing)
    sc = cfg.scenario
    opts = cfg.identification_options() if options is None else options
    try:
        if cfg.calibrate:
            est = identify_calibrated(
                crossing.record, sc.vehicle, sc.bridge, options=opts, calibration=cfg.calibration_options()
            )
            if crossing.approach_note:  # why the calibration had only pre_roll
                cal = est.calibration
                why = "; ".join(filter(None, [crossing.approach_note, cal.reason]))
                est = dataclasses.replace(est, calibration=dataclasses.replace(cal, reason=why))
        else:
            est = identify_damping(crossing.record, sc.vehicle, sc.bridge, options=opts)
    except VbiError as err:
        return rejected("; ".join([*crossing.notes, str(err)]), crossing)
    if crossing.notes:  # what was corrected in the data is said with the estimate
        est = dataclasses.replace(est, reason="; ".join(filter(None, [*crossing.notes, est.reason])))
    return est


def identify_bag(
    path: str | Path, cfg: PipelineConfig, options: IdentificationOptions | None = None
) -> list[tuple[AssembledCrossing, DampingEstimate]]:
    """Identify every crossing of a bag offline (no ROS graph), with ``options`` if given."""
    crossings = read_bag_crossings(path, namespace=cfg.namespace, assembler=cfg.assembler())
    return [(c, identify_crossing(c, cfg, options)) for c in crossings]

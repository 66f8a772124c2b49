"""Crossings → estimates, with the same code for the live identifier and ``vbi identify BAG``.

The nodes, the CLI and the tests use these functions, so a live estimate and the offline
estimate of the same data are computed by the same code.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ..errors import VbiError
from ..identification.calibration.chain import identify_calibrated
from ..identification.estimate import DampingEstimate, identify_damping
from ..identification.options import IdentificationOptions
from ..identification.record import AxleRecord
from ..io.assembler import AssembledCrossing
from ..io.bag_reader import read_bag_crossings
from ..simulation.interaction import simulate_crossing
from .config import PipelineConfig

__all__ = ["identify_bag", "identify_crossing", "rejected", "warm_up"]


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

    ``options`` default to :meth:`PipelineConfig.identification_options`. The bridge model is
    the catalog's for the crossing's ``bridge_id`` (:meth:`PipelineConfig.bridge_for`). With
    ``cfg.calibrate`` (the default) the vehicle is calibrated on the record's approach road and
    the bridge located (:func:`~vbi_core.identification.identify_calibrated`).
    """
    if not crossing.complete or crossing.record is None:
        return rejected("; ".join(crossing.problems) or "no data", crossing)
    sc = cfg.scenario
    opts = cfg.identification_options() if options is None else options
    try:
        bridge = cfg.bridge_for(crossing.bridge_id)  # the catalog's model of the bridge crossed
        if cfg.calibrate:
            est = identify_calibrated(
                crossing.record, sc.vehicle, bridge, options=opts, calibration=cfg.calibration_options()
            )
            if crossing.approach_note:  # why the calibration had only pre_roll
                cal = est.calibration
                why = "; ".join(filter(None, [crossing.approach_note, cal.reason]))
                est = dataclasses.replace(est, calibration=dataclasses.replace(cal, reason=why))
        else:
            est = identify_damping(crossing.record, sc.vehicle, bridge, options=opts)
    except VbiError as err:
        return rejected("; ".join([*crossing.notes, str(err)]), crossing)
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as err:  # a defect: not the batch's end
        why = f"the identification failed ({type(err).__name__}: {err}): a defect, please report it"
        return rejected("; ".join([*crossing.notes, why]), crossing)
    if crossing.notes:  # what was corrected in the data is said with the estimate
        est = dataclasses.replace(est, reason="; ".join(filter(None, [*crossing.notes, est.reason])))
    return est


#: The warm-up's crossing is driven at least this fast [m/s]: its first-time costs (imports, the
#: bridge's FE modes, FFT plans) do not depend on the speed, its simulation and identification
#: do. 35 m at 10 m/s: 4.0 s of CPU for the configured speed, 2.2 s at 30 m/s, and the first
#: crossing after either takes what the second does (1.3-1.4 s, 2.6 s without a warm-up).
WARM_UP_SPEED = 30.0


def warm_up(cfg: PipelineConfig) -> DampingEstimate:
    """Identify a simulated, noise-free crossing of ``cfg``'s bridge and vehicle once, as a
    long-running identifier does at start-up: the lazy imports, the bridge's FE modes (cached per
    bridge), FFT plans and BLAS's thread control are then ready for the first real crossing,
    whose latency was 0.05-0.1 s longer than the others' (``benchmarks/bench_pipeline.py``). It
    drives at a steady :data:`WARM_UP_SPEED` or the configured speed if faster: a restarted
    identifier warms up while the streams go on, and every second of its CPU is theirs.

    Examples
    --------
    >>> from vbi_core.pipeline.config import PipelineConfig
    >>> warm_up(PipelineConfig.from_params({"approach": 50.0})).status
    'ok'
    """
    speed = max(cfg.scenario.speed, WARM_UP_SPEED)
    sc = cfg.scenario.replace(
        approach=cfg.record_approach + 5.0, snr=0.0, run_out=5.0, speed=speed, acceleration=0.0
    )
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=cfg.record_approach, run_out=4.0)
    return identify_crossing(AssembledCrossing(-1, rec, (), 0, 0, rec.n_samples), cfg)


def identify_bag(
    path: str | Path, cfg: PipelineConfig, options: IdentificationOptions | None = None
) -> list[tuple[AssembledCrossing, DampingEstimate]]:
    """Identify every crossing of a bag offline (no ROS graph), with ``options`` if given."""
    crossings = read_bag_crossings(path, namespace=cfg.namespace, assembler=cfg.route_assembler())
    return [(c, identify_crossing(c, cfg, options)) for c in crossings]

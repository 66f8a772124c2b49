"""``vbi identify`` over one or many bags: every crossing identified as a job (on local cores or
a Dask cluster, as ``vbi study`` runs), the crossings fused into one estimate, a per-crossing
table.

The crossings are cut from the bags here (:func:`~vbi_core.io.bag_reader.read_bag_crossings`
with the configuration's assembler, as the live identifier does) and identified by
:func:`~vbi_core.pipeline.offline.identify_crossing`, the live code.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..identification.combine import CombinedEstimate
from ..identification.estimate import DampingEstimate
from ..identification.fusion import FusionOptions, fuse_estimates
from ..identification.options import IdentificationOptions
from ..io.assembler import AssembledCrossing
from ..io.bag_reader import read_bag_crossings
from ..pipeline.config import PipelineConfig
from ..pipeline.offline import identify_crossing
from .runner import Backend, ProgressBar, execute

__all__ = [
    "BagCrossing",
    "CrossingJob",
    "combined_text",
    "fuse_by_bridge",
    "identify_bags",
    "write_crossing_table",
]


@dataclass(frozen=True, eq=False)
class BagCrossing:
    """One identified crossing of a bag (the result of a :class:`CrossingJob`)."""

    case: CrossingJob
    estimate: DampingEstimate

    def to_dict(self) -> dict[str, Any]:
        return {
            "bag": self.case.bag,
            "index": self.case.crossing.index,
            "bridge_id": self.bridge_id,
            "estimate": self.estimate.to_dict(),
        }

    @property
    def bridge_id(self) -> str:
        """The bridge crossed: its catalog id, else the configured bridge's name."""
        return self.case.config.bridge_name(self.case.crossing.bridge_id)

    def row(self) -> dict[str, object]:
        """One row of the per-crossing table."""
        e, c = self.estimate, self.case.crossing
        lo, hi = e.interval
        return {
            "bag": self.case.bag,
            "crossing": c.index,
            "bridge_id": self.bridge_id,
            "samples": c.samples,
            "status": e.status,
            "damping": e.damping_refined,
            "std": e.std,
            "interval_low": lo,
            "interval_high": hi,
            "noise_front": e.noise[0],
            "noise_rear": e.noise[1],
            "speed": e.speed,
            "enter_time": e.enter_time,
            "exit_time": e.exit_time,
            "reason": e.reason,
        }


@dataclass(frozen=True, eq=False)
class CrossingJob:
    """Identify one assembled crossing of a bag with a configuration (picklable)."""

    bag: str
    crossing: AssembledCrossing
    config: PipelineConfig
    options: IdentificationOptions | None = None

    def run(self) -> BagCrossing:
        return BagCrossing(self, identify_crossing(self.crossing, self.config, self.options))

    @staticmethod
    def load_result(data: dict[str, Any]) -> BagCrossing:  # pragma: no cover - never cached
        raise NotImplementedError("bag crossings are not cached")


def identify_bags(
    paths: Sequence[str | Path],
    cfg: PipelineConfig,
    *,
    backend: Backend = "serial",
    workers: int | None = None,
    dask_address: str | None = None,
    progress: bool = False,
    options: IdentificationOptions | None = None,
) -> tuple[list[BagCrossing], CombinedEstimate]:
    """Every crossing of every bag, identified, and their joint estimate.

    Parameters
    ----------
    paths : sequence of path
        rosbag2 bag directories (or ``.mcap``/``.db3`` files) following the topic contract.
    cfg : PipelineConfig
        Bridge, vehicle, topic namespace and identification options.
    backend, workers, dask_address
        As :func:`~vbi_core.studies.runner.execute`.
    progress : bool
        Draw a progress bar on stderr.
    options : IdentificationOptions, optional
        Instead of the configuration's (``cfg.identification_options()``).

    Returns
    -------
    crossings : list of BagCrossing
        In bag order, then crossing order.
    combined : CombinedEstimate
        :func:`~vbi_core.identification.fusion.fuse_estimates` of all crossings: one bridge's
        estimate without a catalog; with one, :func:`fuse_by_bridge` gives each bridge's (the CLI's
        JSON ``combined`` is then that one bridge's, or null).
    """
    jobs: list[CrossingJob] = []
    for path in paths:
        for c in read_bag_crossings(path, namespace=cfg.namespace, assembler=cfg.route_assembler()):
            jobs.append(CrossingJob(str(path), c, cfg, options))
    bar = ProgressBar(len(jobs), "crossings") if progress and jobs else None
    summary = execute(jobs, backend=backend, workers=workers, dask_address=dask_address, progress=bar)
    results = [r for r in summary.results if isinstance(r, BagCrossing)]
    return results, fuse_estimates(
        [r.estimate for r in results], options=FusionOptions(ok_width=cfg.ok_width)
    )


def fuse_by_bridge(crossings: Sequence[BagCrossing], cfg: PipelineConfig) -> dict[str, CombinedEstimate]:
    """The joint estimate of each bridge's crossings (a catalog's bridges: one each; in the
    order they were first crossed). Crossings that could not be read at all (no bridge) are
    left out."""
    groups: dict[str, list[DampingEstimate]] = {}
    for c in crossings:
        if c.case.crossing.bridge_id or cfg.catalog() is None:
            groups.setdefault(cfg.bridge_name(c.case.crossing.bridge_id), []).append(c.estimate)
    opts = FusionOptions(ok_width=cfg.ok_width)
    return {bid: fuse_estimates(ests, options=opts) for bid, ests in groups.items()}


def write_crossing_table(crossings: Sequence[BagCrossing], path: str | Path) -> Path:
    """The per-crossing table as CSV (NaN as an empty cell)."""
    out = Path(path)
    rows = [c.row() for c in crossings]
    fields = (
        list(rows[0]) if rows else ["bag", "crossing", "status", "damping", "interval_low", "interval_high"]
    )
    with out.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()})
    return out


def combined_text(c: CombinedEstimate) -> str:
    """One line on the joint estimate, for the terminal."""
    lo, hi = c.interval
    return (
        f"combined    xi = {100 * c.damping:.3f} % (90 % interval {100 * lo:.3f}-{100 * hi:.3f} %), "
        f"{c.n_used} crossing(s) used, {c.n_rejected} rejected ({c.n_outliers} outliers), "
        f"{'ok' if c.ok else 'low_confidence'}"
    )

"""Run a :class:`~vbi_core.studies.Study` end to end: jobs → cache → results table, figure, summary.

For a study ``NAME`` it writes, under the output folder::

    NAME/results.csv     one row per run: every parameter and result (tidy)
    NAME/NAME.png        the figure (like the paper's)
    NAME/summary.json    the statistics the report shows, and the wall time

and :func:`~vbi_core.report.render_report` gathers every summary into ``report.md``.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from .cases import Result
from .definitions import Study
from .kinds import STUDY_KINDS
from .provenance import commit
from .report import summarise
from .runner import Backend, ProgressBar, ResultCache, execute

__all__ = ["run_study", "write_table"]


def write_table(results: list[Result], path: str | Path) -> Path:
    """One CSV row per run (:meth:`CaseResult.row` / :meth:`SurfaceResult.row`)."""
    rows = [r.row() for r in results]
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", newline="") as fh:
        if rows:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    return p


def run_study(
    study: Study,
    out_dir: str | Path,
    *,
    cache: ResultCache | None = None,
    backend: Backend = "local",
    workers: int | None = None,
    dask_address: str | None = None,
    progress: bool = True,
    figures: bool = True,
    made_at: str | None = None,
) -> dict[str, Any]:
    """Run (or resume) the study, write its table, figure and summary; returns the summary.

    ``made_at`` is the commit of the code that runs (default: the checkout's now), recorded in
    the summary."""
    jobs = study.jobs()
    if not jobs:
        raise ConfigError(f"study {study.name} has no runs")
    bar = ProgressBar(len(jobs), label=f"{study.name:>14}") if progress else None
    run = execute(
        jobs, backend=backend, workers=workers, dask_address=dask_address, cache=cache, progress=bar
    )
    results = list(run.results)
    folder = Path(out_dir) / study.name
    write_table(results, folder / "results.csv")
    title = f"{study.figure + ': ' if study.figure else ''}{study.title or study.name}"
    if figures:
        png = folder / f"{study.name}.png"
        STUDY_KINDS[study.kind].plot(study, results, png, title)
    summary = summarise(study, results, wall=run.wall, computed=run.computed, cached=run.cached)
    summary["commit"] = made_at if made_at is not None else commit()
    (folder / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary

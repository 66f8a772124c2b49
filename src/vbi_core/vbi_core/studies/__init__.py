"""The parametric studies of the paper's section 4 (and studies of one's own): definitions,
runs, the runner with its cache and backends, figures and the report."""

from __future__ import annotations

from .cases import Case, CaseResult, SurfaceCase, SurfaceResult, run_job
from .definitions import PAPER_STUDIES, Study, load_study, select

__all__ = [
    "PAPER_STUDIES",
    "Case",
    "CaseResult",
    "Study",
    "SurfaceCase",
    "SurfaceResult",
    "load_study",
    "run_job",
    "select",
]

"""Kinds of study, as a small registry: how a :class:`~vbi_core.studies.definitions.Study`'s
grid becomes runs, and how their results become its figure.

A kind registers ``jobs(study) -> list[Job]`` (each job a frozen dataclass with ``run()`` and
``load_result()``, see :mod:`~vbi_core.studies.cases`) and ``plot(study, results, path, title)``.
The paper's kinds: ``crossings`` (identify each crossing, Figs. 10-14), ``surface`` (error over
damping × stiffness, Figs. 15-19) and ``traces`` (one crossing step by step, Figs. 4-9); issue 12
adds ``noise`` and ``fusion`` (:mod:`~vbi_core.studies.uncertainty_studies`). A new
kind is one new module calling :func:`register_study_kind`; a study file selects it with
``kind: NAME``.

Examples
--------
>>> from vbi_core.studies.kinds import STUDY_KINDS
>>> sorted(STUDY_KINDS)
['crossings', 'fusion', 'noise', 'surface', 'traces']
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import ConfigError
from .cases import Case, CaseResult, Job, Result, SurfaceCase, SurfaceResult

if TYPE_CHECKING:
    from .definitions import Study

__all__ = ["STUDY_KINDS", "StudyKind", "register_study_kind"]


@dataclass(frozen=True)
class StudyKind:
    """A registered kind of study.

    Attributes
    ----------
    name : str
    jobs : callable
        ``jobs(study) -> list[Job]``: the runs of the study's grid.
    plot : callable
        ``plot(study, results, path, title)``: writes the study's figure to ``path`` (PNG).
    """

    name: str
    jobs: Callable[[Study], list[Job]]
    plot: Callable[[Study, Sequence[Result], Path, str], Any]


#: Registered kinds by name.
STUDY_KINDS: dict[str, StudyKind] = {}


def register_study_kind(kind: StudyKind) -> None:
    """Register ``kind`` under its name."""
    if not kind.name or kind.name in STUDY_KINDS:
        raise ConfigError(f"study kind name {kind.name!r} is empty or already registered")
    STUDY_KINDS[kind.name] = kind


def _crossing_jobs(study: Study) -> list[Job]:
    return list(study.cases())


def _surface_jobs(study: Study) -> list[Job]:
    return [
        SurfaceCase(
            crossing=c,
            search=study.search,
            stiffness_grid=study.stiffness_grid,
            damping_grid=study.damping_grid,
        )
        for c in study.cases()
    ]


def _plot_crossings(study: Study, results: Sequence[Result], path: Path, title: str) -> None:
    from .figures import plot_crossings

    plot_crossings([r for r in results if isinstance(r, CaseResult)], path, title=title)


def _plot_surfaces(study: Study, results: Sequence[Result], path: Path, title: str) -> None:
    from .figures import plot_surfaces

    plot_surfaces([r for r in results if isinstance(r, SurfaceResult)], path, title=title)


def _plot_traces(study: Study, results: Sequence[Result], path: Path, title: str) -> None:
    from .figures import plot_traces

    first = results[0].case
    if not isinstance(first, Case):
        raise ConfigError(
            f"study {study.name}: a traces study shows one crossing (got {type(first).__name__})"
        )
    plot_traces(first, path, title=title)


register_study_kind(StudyKind("crossings", _crossing_jobs, _plot_crossings))
register_study_kind(StudyKind("surface", _surface_jobs, _plot_surfaces))
register_study_kind(StudyKind("traces", _crossing_jobs, _plot_traces))

"""The committed study results are what the code computes (issue 27).

``docs/study/`` holds every study's ``results.csv``, ``summary.json``, figure and ``report.md``,
made by ``scripts/regenerate-study.sh``. Here a seeded subset of each committed study (one run per
study) is recomputed and compared with its committed row, bit for bit: the runs are deterministic
and use one BLAS thread, so any process on the same build gives the same bits (the study runner's
promise, ``studies/jobs.py``); only the wall-clock ``seconds`` of a model-error run is left out.
A surface run is recomputed on the 3 × 3 neighbourhood of its committed minima (each grid point
is computed on its own: the same bits as on the full grid) and must put both minima where the
committed row does, with the same least error. A change of the estimator that moves its numbers
fails here until the results are regenerated.

The summaries and the report must be those of the committed rows, and every table of the README
and ``docs/*.md`` that a benchmark or study makes must name the command that makes it (before it,
or in the paragraph after it); a table marked ``<!-- study-table: NAME -->`` must equal the
committed summary's (timings aside).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from vbi_core.studies.cases import SurfaceCase, SurfaceResult, run_job
from vbi_core.studies.definitions import PAPER_STUDIES, Study, load_study
from vbi_core.studies.doc_tables import marked_tables, stale_tables
from vbi_core.studies.report import render_report

ROOT = Path(__file__).resolve().parents[1]
STUDY_DIR = ROOT / "docs" / "study"
COMMITTED = sorted(p.parent.name for p in STUDY_DIR.glob("*/results.csv"))
#: Columns no two runs share (wall-clock time of a model-error run's calibration).
TIMING = {"seconds"}


def _study(name: str) -> Study:
    if name in PAPER_STUDIES:
        return PAPER_STUDIES[name]
    for path in (ROOT / "docs").rglob("*.yaml"):
        study = load_study(path)
        if study.name == name:
            return study
    raise AssertionError(f"docs/study/{name} is no paper study and no study file under docs/ is named so")


def _rows(name: str) -> list[dict[str, str]]:
    with (STUDY_DIR / name / "results.csv").open() as fh:
        return list(csv.DictReader(fh))


def _cell(v: object) -> str:
    return str(v)  # what csv.DictWriter wrote: repr of a float, round-tripping its bits


def test_every_paper_study_is_committed_and_the_report_says_what_made_it() -> None:
    missing = [n for n in PAPER_STUDIES if n not in COMMITTED]
    assert not missing, f"not in docs/study: {missing}; run scripts/regenerate-study.sh"
    report = (STUDY_DIR / "report.md").read_text()
    assert "Not in this folder" not in report
    assert "`vbi study all` on " in report
    assert "cores" in report


@pytest.mark.parametrize("name", COMMITTED)
def test_a_seeded_run_of_each_committed_study_recomputes_to_its_committed_row(name: str) -> None:
    study = _study(name)
    jobs = study.jobs()
    rows = _rows(name)
    assert len(rows) == len(jobs), f"{name}: {len(rows)} committed rows, the study has {len(jobs)} runs"
    eligible = [
        i
        for i, r in enumerate(rows)
        if not r.get("perturbation", "").startswith("ej")  # the EJ refits take ~4 s each
    ]
    rng = np.random.default_rng(27 + sum(name.encode()))
    i = int(eligible[int(rng.integers(len(eligible)))])
    job, committed = jobs[i], rows[i]
    params = dataclasses.asdict(job.crossing if isinstance(job, SurfaceCase) else job)
    for key, value in params.items():
        if key in committed:
            assert committed[key] == _cell(value), f"{name} row {i}: {key} is not the study's"
    if isinstance(job, SurfaceCase):
        _check_surface(name, i, job, committed)
        return
    new = {k: _cell(v) for k, v in run_job(job).row().items() if k not in TIMING}
    old = {k: v for k, v in committed.items() if k not in TIMING}
    differ = {k: (old.get(k), v) for k, v in new.items() if old.get(k) != v}
    assert set(new) == set(old), f"{name}: the columns changed; regenerate (scripts/regenerate-study.sh)"
    assert not differ, f"{name} row {i} (committed, now): {differ}; regenerate (scripts/regenerate-study.sh)"


def _near(grid: tuple[float, ...], *values: str) -> tuple[float, ...]:
    idx = [grid.index(float(v)) for v in values if v not in ("", "nan")]
    return grid[max(min(idx) - 1, 0) : max(idx) + 2]


def _check_surface(name: str, i: int, job: SurfaceCase, row: dict[str, str]) -> None:
    small = dataclasses.replace(
        job,
        damping_grid=_near(job.damping_grid, row["damping_at_minimum"], row["default_damping_at_minimum"]),
        stiffness_grid=_near(
            job.stiffness_grid, row["stiffness_factor_at_minimum"], row["default_stiffness_factor_at_minimum"]
        ),
    )
    res = run_job(small)
    assert isinstance(res, SurfaceResult)
    now = {
        "damping_at_minimum": res.damping,
        "stiffness_factor_at_minimum": res.stiffness_factor,
        "least_error": float(np.min(res.error)),
        "default_damping_at_minimum": res.default_damping,
        "default_stiffness_factor_at_minimum": res.default_stiffness_factor,
        "default_least_error": res.default_least_error,
    }
    differ = {k: (row[k], _cell(v)) for k, v in now.items() if row[k] != _cell(v)}
    assert not differ, f"{name} row {i} (committed, now): {differ}; regenerate (scripts/regenerate-study.sh)"


@pytest.mark.parametrize("name", COMMITTED)
def test_each_committed_summary_is_that_of_its_committed_rows(name: str) -> None:
    s = json.loads((STUDY_DIR / name / "summary.json").read_text())
    rows = _rows(name)
    assert s["name"] == name
    assert s["runs"] == len(rows)
    if "spans" in s:
        for span, st in s["spans"].items():
            sel = [r for r in rows if span in ("all", r["span"])]
            for key, col in (("mean", "error_percent"), ("reference_mean", "reference_error_percent")):
                mean = float(np.mean([float(r[col]) for r in sel]))
                assert st[key] == pytest.approx(mean, rel=1e-12, abs=1e-15), (name, span, key)
    if "model_error" in s:
        for pert, st in s["model_error"].items():
            sel = [r for r in rows if pert == r["perturbation"] or pert == "all"]
            if pert != "all but EJ":
                after = float(np.mean([min(float(r["error_after_percent"]), 100.0) for r in sel]))
                assert st["after_mean"] == pytest.approx(after, rel=1e-12, abs=1e-15), (name, pert)
    if "minima" in s:
        got = [v for m in s["minima"] for v in (m["damping"], m["stiffness_change"])]
        want = [
            v
            for r in rows
            for v in (
                100 * float(r["damping_at_minimum"]),
                100 * (float(r["stiffness_factor_at_minimum"]) - 1.0),
            )
        ]
        assert got == pytest.approx(want, rel=1e-12, abs=1e-12), name


def test_the_committed_report_is_rendered_from_the_committed_summaries(tmp_path: Path) -> None:
    shutil.copy(STUDY_DIR / "provenance.json", tmp_path)
    for name in COMMITTED:
        (tmp_path / name).mkdir()
        shutil.copy(STUDY_DIR / name / "summary.json", tmp_path / name)
        if (STUDY_DIR / name / f"{name}.png").exists():
            (tmp_path / name / f"{name}.png").write_bytes(b"")
    assert render_report(tmp_path).read_text() == (STUDY_DIR / "report.md").read_text()
    runs = json.loads((STUDY_DIR / "provenance.json").read_text())["invocations"]
    for facts in runs:
        assert {"commit", "packages", "cores", "wall_s", "command", "studies"} <= set(facts)
    made = [n for facts in runs for n in facts["studies"]]
    assert sorted(made) == COMMITTED, "provenance.json must name what made each committed study, once"


#: Tables of the documentation that describe, not measure (matched by their header line).
REFERENCE_TABLES = (
    "| path | what |",
    "| document | what is in it |",
    "| topic (in the namespace) | type | |",
    "| parameter | type | unit | allowed | description |",
    "| layer | package / module | holds |",
    "| package | holds |",
    "| to add | do this | touches |",
)
#: A command: ``vbi …``, a benchmark, a test file or a script.
COMMAND = re.compile(
    r"\bvbi (?:study|identify|simulate|history|report)\b|benchmarks/\w+\.py|tests/test_\w+\.py"
    r"|scripts/[\w-]+\.sh"
)
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _tables(lines: list[str]) -> list[tuple[int, str]]:
    """(first line, context) of every table: the context is the text since the last heading or
    table before it, and the paragraph after it (its caption)."""
    out, start = [], 0
    i = 0
    while i < len(lines):
        if lines[i].lstrip().startswith("|"):
            first = i
            while i < len(lines) and lines[i].lstrip().startswith("|"):
                i += 1
            j = i
            while j < len(lines) and not lines[j].strip():
                j += 1
            while j < len(lines) and lines[j].strip() and not lines[j].lstrip().startswith(("|", "#")):
                j += 1
            out.append((first, "\n".join(lines[start:first] + lines[i:j])))
            start = i
            continue
        if lines[i].startswith("#"):
            start = i
        i += 1
    return out


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_every_measured_table_of_the_docs_names_the_command_that_makes_it(doc: Path) -> None:
    lines = doc.read_text().splitlines()
    missing = [
        f"{doc.name}:{i + 1}: {lines[i][:60]}"
        for i, context in _tables(lines)
        if lines[i].strip() not in REFERENCE_TABLES and not COMMAND.search(context)
    ]
    assert not missing, missing


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_the_docs_tables_made_by_a_study_equal_its_committed_summary(doc: Path) -> None:
    for name, _, _ in marked_tables(doc.read_text().splitlines()):
        assert name in COMMITTED, f"{doc.name}: the study-table {name} is not in docs/study"
    assert not stale_tables(doc, STUDY_DIR), "regenerate: scripts/regenerate-study.sh"


def test_a_partial_rerun_replaces_only_its_studies_in_the_provenance(tmp_path: Path) -> None:
    from vbi_core.studies.provenance import provenance, provenance_lines, read_provenance, write_provenance

    def run(command: list[str], studies: list[str]) -> None:
        facts = provenance(command=command, studies=studies, backend="serial", workers=None, wall=1.0)
        write_provenance(tmp_path, facts)

    run(["all"], ["fig10"])
    run(["all"], ["fig10", "fig13"])  # the same invocation, one study later: replaces its entry
    run(["fig13"], ["fig13"])  # a later partial rerun
    runs = read_provenance(tmp_path)
    assert runs is not None
    assert [(r["command"], r["studies"]) for r in runs] == [
        ("vbi study all", ["fig10"]),
        ("vbi study fig13", ["fig13"]),
    ]
    text = "\n".join(provenance_lines(runs))
    assert "made fig10: commit" in text
    assert "cores (" in text
    assert "wall time of the invocation 1 s" in text

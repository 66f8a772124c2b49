"""Parametric studies: every paper study on a reduced grid, backends, cache and resume, configs."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from pathlib import Path

import pytest

from vbi_core.cli import main as vbi
from vbi_core.errors import ConfigError
from vbi_core.studies.campaign import run_study
from vbi_core.studies.cases import Case, CaseResult, SurfaceCase, SurfaceResult
from vbi_core.studies.definitions import PAPER_STUDIES, Study, load_study, select
from vbi_core.studies.report import render_report
from vbi_core.studies.runner import ProgressBar, ResultCache, execute


def test_paper_studies_cover_the_papers_figures_with_honest_twins() -> None:
    figs = {s.figure for s in PAPER_STUDIES.values() if s.figure}
    assert {s.kind for s in PAPER_STUDIES.values() if not s.figure} <= {
        "noise",
        "fusion",
        "model_error",
        "monitoring",
        "vehicle_form",
    }
    assert figs == {
        "Figs. 4-9",
        "Fig. 10",
        "Fig. 11",
        "Fig. 12",
        "Fig. 13",
        "Fig. 14",
        "Figs. 15-17",
        "Fig. 18",
        "Fig. 19",
    }
    assert len(PAPER_STUDIES["fig11"].jobs()) == 567  # 3 spans × 21 speeds × 9 damping ratios
    assert len(PAPER_STUDIES["fig10"].jobs()) == 63
    for name, st in PAPER_STUDIES.items():
        if name.endswith("-fine"):
            assert st.refinement == 2
            assert PAPER_STUDIES[name.removesuffix("-fine")].refinement == 1


def test_every_paper_study_runs_on_a_reduced_grid_and_writes_table_figure_summary(tmp_path: Path) -> None:
    cache = ResultCache(tmp_path / ".cache")  # a twin whose reduced runs are its base's: run once
    for st in PAPER_STUDIES.values():
        small = st.reduced()
        summary = run_study(small, tmp_path, backend="serial", progress=False, cache=cache)
        folder = tmp_path / st.name
        with (folder / "results.csv").open() as fh:
            rows = list(csv.DictReader(fh))
        assert len(rows) == len(small.jobs()) == summary["runs"]
        assert (folder / f"{st.name}.png").stat().st_size > 10_000
        assert json.loads((folder / "summary.json").read_text())["name"] == st.name
        if st.kind == "surface":
            # 3 × 3 grid around the truth; the inverse crime and the finer data both land on it
            for m in summary["minima"]:
                assert m["damping"] == pytest.approx(3.0, abs=1e-9), st.name
                assert m["stiffness_change"] == pytest.approx(0.0, abs=1e-9), st.name
        elif st.kind == "model_error":
            # issue 11: K1 +5 % and the entrance 1 m off, calibrated away (measured ≤ 0.02 %)
            me = summary["model_error"]
            assert me["all"]["after_max"] < 1.0, st.name
            assert me["k1+5"]["before_mean"] > 10.0, st.name
        elif st.kind == "vehicle_form":
            # issue 24: each data form identified with its own model within 3 % (measured ≤ 0.7 %),
            # with the other form's never a wrong ok (measured 93-233 % off, all not ok)
            vf = summary["vehicle_form"]
            for own in ("2-DOF / half_car", "4-DOF axle / half_car_axles", "4-DOF body / half_car_axles"):
                assert vf[own]["max"] < 3.0, (st.name, own)
            assert all(row["ok_over10"] == 0 for row in vf.values()), st.name
            assert vf["4-DOF axle / half_car"]["mean"] > 10.0, st.name
        elif st.snrs == (0.0,):
            # noise-free: within 0.5 % of the true damping (measured ≤ 0.4 %; the paper's best
            # cases are 1-2 %)
            assert summary["spans"]["all"]["max"] < 0.5, st.name
    report = render_report(tmp_path).read_text()
    for name in PAPER_STUDIES:
        assert f"## {name}:" in report
    assert "8 % (6.5)" in report  # the paper's Fig. 10 value beside ours


def _small_study() -> Study:
    return dataclasses.replace(PAPER_STUDIES["fig10"], spans=("15m", "25m"), speeds=(25.0, 30.0))


def test_serial_local_and_dask_runs_give_identical_results() -> None:
    distributed = pytest.importorskip("distributed")
    jobs = [*_small_study().jobs(), SurfaceCase(Case(span="15m", speed=30.0), stiffness_grid=(0.98, 1.0))]
    serial = execute(jobs, backend="serial").results
    local = execute(jobs, backend="local", workers=2).results
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    )
    try:
        dask = execute(jobs, backend="dask", dask_address=cluster.scheduler_address).results
    finally:
        cluster.close()
    as_dicts = [[r.to_dict() for r in rs] for rs in (serial, local, dask)]
    assert as_dicts[0] == as_dicts[1] == as_dicts[2]
    assert [r.case for r in serial] == jobs  # in the jobs' order


def test_an_interrupted_study_resumes_from_the_cache(tmp_path: Path) -> None:
    jobs = _small_study().jobs()
    cache = ResultCache(tmp_path / "cache")
    first = execute(jobs[:2], backend="serial", cache=cache)  # "interrupted" after two runs
    assert (first.computed, first.cached) == (2, 0)
    resumed = execute(jobs, backend="serial", cache=cache)
    assert (resumed.computed, resumed.cached) == (len(jobs) - 2, 2)
    again = execute(jobs, backend="serial", cache=cache)
    assert (again.computed, again.cached) == (0, len(jobs))
    assert [r.to_dict() for r in again.results] == [r.to_dict() for r in resumed.results]


def test_a_corrupt_or_foreign_cache_entry_is_recomputed(tmp_path: Path) -> None:
    job = Case(span="15m", speed=30.0)
    cache = ResultCache(tmp_path)
    execute([job], backend="serial", cache=cache)
    (entry,) = tmp_path.glob("*.json")
    entry.write_text("{not json")
    assert cache.get(job) is None
    assert execute([job], backend="serial", cache=cache).computed == 1
    other = CaseResult.from_dict(json.loads(entry.read_text()))
    entry.write_text(json.dumps({**other.to_dict(), "case": {**other.to_dict()["case"], "speed": 12.0}}))
    assert cache.get(job) is None  # keyed file holding another case's result


def test_results_round_trip_through_their_json_form() -> None:
    res = execute(
        [SurfaceCase(Case(span="15m", speed=30.0), stiffness_grid=(0.99, 1.0, 1.01))], backend="serial"
    )
    r = res.results[0]
    assert isinstance(r, SurfaceResult)
    back = SurfaceResult.from_dict(json.loads(json.dumps(r.to_dict())))
    assert back.case == r.case
    assert back.error == r.error
    assert len(back.error) == len(r.case.damping_grid)
    assert len(back.error[0]) == 3


def test_a_user_study_is_read_from_yaml_with_ranges(tmp_path: Path) -> None:
    p = tmp_path / "mine.yaml"
    p.write_text(
        "study:\n  name: my-study\n  spans: [25m]\n  speeds: {start: 10, stop: 20, step: 5}\n"
        "  dampings: [0.02, 0.04]\n  road_classes: [A, B]\n  snrs: 0\n  seeds: [1, 2]\n"
    )
    st = load_study(p)
    assert st.speeds == (10.0, 15.0, 20.0)
    assert len(st.jobs()) == 1 * 3 * 2 * 2 * 1 * 2
    assert select([str(p)]) == [st]


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("study:\n  name: x\n  spanz: [15m]\n", "unknown key(s)"),
        ("study:\n  name: x\n  spans: [16m]\n", "spans must be one of"),
        ("study:\n  name: x\n  speeds: [0]\n", "speeds must be > 0"),
        ("study:\n  name: x\n  dampings: [3]\n", "dampings must be in (0, 1)"),
        ("study:\n  name: x\n  road_classes: [Z]\n", "road_classes must be one of"),
        ("study:\n  name: x\n  speeds: {start: 10, stop: 5, step: 1}\n", "stop ≥ start"),
        ("study:\n  name: x\n  speeds: [fast]\n", "speeds must hold numbers"),
        ("study:\n  spans: [15m]\n", "needs a 'name'"),
        ("study:\n  name: fig10\n", "taken by a paper study"),
        ("study: !!python/object/apply:os.system ['echo pwned']\n", "not valid YAML"),
        ("- just a list\n", "top-level key 'study'"),
    ],
)
def test_a_bad_study_file_is_a_clear_error(tmp_path: Path, body: str, message: str) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text(body)
    with pytest.raises(ConfigError, match=None) as err:
        load_study(p)
    assert message in str(err.value)


def test_cli_lists_studies_and_rejects_unknown_ones(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    assert vbi(["study", "list"]) == 0
    out = capsys.readouterr().out
    assert "fig11" in out
    assert "567 runs" in out
    assert vbi(["study", "fig99", "--out", str(tmp_path)]) == 2
    assert "unknown study 'fig99'" in capsys.readouterr().err


def test_cli_runs_a_reduced_study_and_writes_the_report(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert vbi(["study", "fig14", "--reduced", "--serial", "--no-progress", "--out", str(out)]) == 0
    report = (out / "report.md").read_text()
    assert "## fig14:" in report
    assert (out / ".cache").is_dir()


def test_progress_bar_reports_counts_and_cached_runs() -> None:
    buf = io.StringIO()
    bar = ProgressBar(4, label="demo", stream=buf)
    bar.update(cached=True)
    for _ in range(3):
        bar.update()
    last = buf.getvalue().strip().splitlines()[-1]
    assert "4/4" in last
    assert "(1 cached)" in last

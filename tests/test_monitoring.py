"""Change detection, ``vbi history`` and ``vbi report`` (issue 26, items 3 and 5).

The CUSUM's false-alarm rate and detection delay are checked by Monte Carlo against the rate
it is set to and Siegmund's run-length formula (independent of the code's own numbers); the
report is opened in headless Chromium."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from vbi_core.cli import main as vbi
from vbi_core.errors import ConfigError
from vbi_core.monitoring.change import ChangeOptions, arl, change_test
from vbi_core.monitoring.history import fuse_records
from vbi_core.monitoring.store import EstimateStore, StoredEstimate

T0 = 1_800_000_000.0
VEHICLES = {"/car1": (0.0, 0.0009), "/car2": (0.0015, 0.0014), "/car3": (-0.0008, 0.0011)}  # bias, σ


def _series(
    rng: np.random.Generator, n: int, *, xi: float = 0.021, step_at: int | None = None, step: float = 0.0
) -> list[StoredEstimate]:
    """``n`` crossings by three vehicles (each its own bias and σ, σ varying ±30 % per crossing),
    ξ + ``step`` from ``step_at`` on."""
    out = []
    names = list(VEHICLES)
    for j in range(n):
        v = names[int(rng.integers(3))]
        bias, sd = VEHICLES[v]
        sigma = sd * float(rng.uniform(0.7, 1.3))
        true = xi + (step if step_at is not None and j >= step_at else 0.0)
        est = true + bias + sigma * float(rng.standard_normal())
        out.append(
            StoredEstimate(
                bridge_id="b",
                vehicle=v,
                crossing_time=T0 + 3600.0 * j,
                damping=est,
                std=sigma,
                interval=(est - 1.645 * sigma, est + 1.645 * sigma),
                crossing_index=j,
            )
        )
    return out


def test_the_change_test_raises_false_alarms_at_the_rate_it_is_set_to() -> None:
    rng = np.random.default_rng(7)
    opts = ChangeOptions(false_alarm_rate=0.01, reference=60)
    alarms = watched = 0
    for _ in range(8):
        t = change_test(_series(rng, 2500), options=opts)
        assert t.verdict in ("no change", "changed")
        alarms += len(t.alarms)
        watched += 2500 - opts.reference
    rate = alarms / watched  # ~190 alarms expected: Poisson sd ~7 %
    assert 0.0065 < rate < 0.0135, rate


def test_a_step_is_detected_after_the_delay_siegmund_predicts() -> None:
    rng = np.random.default_rng(11)
    opts = ChangeOptions(false_alarm_rate=1e-3, reference=150, shift=1.0)
    delays = []
    for _ in range(150):
        # a step of 1.5 crossing standard errors (each crossing's σ ≈ 0.0011): a 8 % rise
        recs = _series(rng, 260, step_at=150, step=1.5 * 0.00113)
        t = change_test(recs, options=opts)
        after = [a for a in t.alarms if a >= 150]
        delays.append(after[0] - 150 + 1 if after else 110)
    predicted = arl(opts.h, k=opts.k, drift=1.5)  # ≈ 6.6 crossings (the statistic starts at 0)
    assert np.mean(delays) == pytest.approx(predicted, rel=0.25)


def test_each_vehicle_is_compared_with_its_own_reference() -> None:
    # vehicle biases of 0.7-1.1 of a crossing's σ would read as a change when the mix of vehicles changes
    rng = np.random.default_rng(3)
    recs = _series(rng, 400)
    late = [r for r in recs[200:] if r.vehicle == "/car2"]  # only the biased vehicle crosses later
    t = change_test(recs[:200] + late, options=ChangeOptions(false_alarm_rate=1e-3, reference=100))
    assert t.verdict == "no change"


def test_fuse_records_is_the_inverse_variance_mean_widened_by_the_birge_ratio() -> None:
    recs = [
        StoredEstimate(bridge_id="b", vehicle="/v", crossing_time=T0 + i, damping=x, std=s)
        for i, (x, s) in enumerate([(0.020, 0.001), (0.022, 0.002), (0.030, 0.001)])
    ]
    recs.append(StoredEstimate(bridge_id="b", vehicle="/v", crossing_time=T0 + 9, status="rejected"))
    f = fuse_records(recs)
    w = np.array([1e6, 0.25e6, 1e6])
    x = np.array([0.020, 0.022, 0.030])
    mean = float(np.sum(w * x) / w.sum())
    birge = np.sqrt(float(np.sum(w * (x - mean) ** 2)) / 2)
    assert f.damping == pytest.approx(mean, rel=1e-12)
    assert f.std == pytest.approx(birge / np.sqrt(w.sum()), rel=1e-12)
    assert (f.n_used, f.n_rejected) == (3, 1)
    assert f.spread == pytest.approx(1.4826 * 0.002, rel=1e-12)  # median 0.022, deviations 2, 0, 8e-3


def test_wrong_change_options_are_refused_naming_the_option() -> None:
    with pytest.raises(ConfigError, match="false_alarm_rate must be in"):
        ChangeOptions(false_alarm_rate=0.0)
    with pytest.raises(ConfigError, match="at least 5 crossings"):
        ChangeOptions(reference=2)


def _store(path: Path) -> None:
    rng = np.random.default_rng(5)
    steady = _series(rng, 120)
    rising = [  # a 30 % rise of ξ 2.1 % from crossing 80 (≈ 5.7 σ)
        StoredEstimate(**{**r.to_dict(), "bridge_id": "south_27m", "interval": tuple(r.interval)})
        for r in _series(rng, 120, step_at=80, step=0.3 * 0.021)
    ]
    with EstimateStore(path) as s:
        s.add_many(
            StoredEstimate(**{**r.to_dict(), "bridge_id": "north_18m", "interval": tuple(r.interval)})
            for r in steady
        )
        s.add_many(rising)


def test_vbi_history_gives_each_bridges_fused_estimate_trend_and_verdict(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    store = tmp_path / "s.sqlite"
    _store(store)
    assert vbi(["history", str(store), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    by = {b["bridge_id"]: b for b in doc["bridges"]}
    assert by["north_18m"]["verdict"] == "no change"
    assert by["south_27m"]["verdict"] == "changed"
    alarm_t = by["south_27m"]["change_test"]["first_alarm_time"]
    assert T0 + 3600 * 80 <= alarm_t <= T0 + 3600 * 100  # within 20 crossings of the rise
    assert by["south_27m"]["change_test"]["first_alarm_direction"] == 1
    assert by["north_18m"]["fused"]["damping"] == pytest.approx(0.021, abs=3e-4)
    assert vbi(["history", str(store), "--bridge", "south_27m"]) == 0
    text = capsys.readouterr().out
    assert "CHANGED: xi rose" in text
    assert "north_18m" not in text
    assert vbi(["history", str(store), "--bridge", "nowhere"]) == 2
    assert "not in the store (bridges: north_18m, south_27m)" in capsys.readouterr().err


def _chromium() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None and shutil.which("apt-get") and Path("/proc/self").exists():
        import os

        if os.geteuid() == 0:  # as root, like the bootstrap: Debian's chromium
            subprocess.run(["apt-get", "install", "-y", "-qq", "chromium"], check=True, capture_output=True)
            exe = shutil.which("chromium")
    assert exe is not None, "headless Chromium is needed: apt-get install -y chromium"
    return exe


def _open(exe: str, page: Path, tmp: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            f"--user-data-dir={tmp / 'profile'}",
            "--enable-logging=stderr",
            "--v=0",
            *args,
            page.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )


CONSOLE = re.compile(r"CONSOLE|Uncaught|Failed to load resource")


def test_the_html_report_renders_in_headless_chromium_with_a_trend_figure_per_bridge(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from PIL import Image

    store = tmp_path / "s.sqlite"
    _store(store)
    out = tmp_path / "report"
    assert vbi(["report", str(store), "--out", str(out)]) == 0
    capsys.readouterr()
    exe = _chromium()
    index = out / "index.html"
    dom = _open(exe, index, tmp_path, "--dump-dom")
    assert "<title>vbi monitoring report</title>" in dom.stdout
    assert dom.stdout.count('<figure class="trend"') == 2  # one per bridge
    assert not CONSOLE.search(dom.stderr), dom.stderr
    page = out / "bridge_south_27m.html"
    dom = _open(exe, page, tmp_path, "--dump-dom")
    assert "<title>vbi monitoring: bridge south_27m</title>" in dom.stdout
    assert dom.stdout.count('<figure class="trend"') == 1
    assert 'class="alarm"' in dom.stdout
    assert "CHANGED" in dom.stdout
    assert not CONSOLE.search(dom.stderr), dom.stderr
    shot = tmp_path / "shot.png"
    _open(exe, index, tmp_path, f"--screenshot={shot}", "--window-size=1000,1400")
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert img.shape[:2] == (1400, 1000)
    blue = (np.abs(img - [31, 119, 180]).sum(axis=2) < 40).sum()  # /car1's points and bars
    assert blue > 200, blue
    # the check sees a console error where there is one
    bad = tmp_path / "bad.html"
    bad.write_text("<!DOCTYPE html><title>x</title><script>console.error('broken')</script>")
    assert CONSOLE.search(_open(exe, bad, tmp_path, "--dump-dom").stderr)


def test_the_monitoring_study_fits_its_crossing_model_and_checks_it_on_the_runs_it_did_not_see() -> None:
    from vbi_core.studies.definitions import PAPER_STUDIES
    from vbi_core.studies.monitoring_study import MonitoringCrossing, MonitoringResult, summary, table

    study = PAPER_STUDIES["monitoring"]
    jobs = [j for j in study.jobs() if isinstance(j, MonitoringCrossing)]
    assert len(jobs) == 3 * 2 * 10
    assert {j.damping for j in jobs} == {0.024, 0.0312}  # the base and +30 %
    rng = np.random.default_rng(1)
    runs = []  # stand-ins for the full crossings: σ 0.001, unbiased, honest intervals
    for job in jobs:
        runs.append(MonitoringResult(job, job.damping + 0.001 * float(rng.standard_normal()), 0.001, "ok"))
    s = summary(runs)
    assert s["check_runs"] == 30
    assert abs(s["check_mean"]) < 0.6  # the +30 % runs agree with the model fitted at the base
    assert 0.6 < s["check_rms"] < 1.5
    assert s["detected"] == s["replicates"] == 200  # a 7.2 σ rise
    assert s["delay_p95"] <= 5
    assert s["false_alarms_per_1000"] < 2.0
    assert any("false alarms ≤ 1 per 1000" in line for line in table(s))

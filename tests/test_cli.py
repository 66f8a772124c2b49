"""The ``vbi`` command on hostile input (issue 14, items 8-11): a clear error and exit code 2,
never a traceback; every flag of ``vbi identify BAG`` applied or refused."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from corpus.bags import BAD_DRIVES, corpus_bag

from vbi_core import ConfigError, simulate_crossing
from vbi_core.cli import main as vbi
from vbi_core.io.bag_writer import BagRecorder
from vbi_core.io.drive import DriveMessages, drive_messages
from vbi_core.pipeline.config import PipelineConfig

SETTINGS = {"approach": 15.0, "bridge.preset": "25m", "speed": 25.0}


def _err(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert vbi(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--set", "speed=[1"], "--set 'speed=[1' is not valid YAML"),
        (["--set", "run_out=1e7"], "run_out must be in [0, 1000] m (got 10000000.0)"),
        (["--set", "road.dx=1e-9"], "road.dx must be in [0.0001, 1] m (got 1e-09)"),
        (["--set", 'snr="20"'], "snr must be a number (got '20')"),
        (["--set", "gravity=9.0"], "gravity must be in [9.7, 9.9]"),
        (["--approach", "1e7"], "approach must be in [3, 10000] m"),
        (["--fs", "1e8"], "sampling_rate must be in [100, 100000] Hz"),
        (["--speed", "0.1", "--approach", "1e4"], "the simulation needs about 2.63e+03 GB (8.21e+08 samples"),
        (["--out", "/nonexistent-dir/c.npz"], "directory '/nonexistent-dir' does not exist"),
        (["--out", "/tmp"], "--out '/tmp' is a directory"),
    ],
)
def test_simulate_refuses_with_a_clear_error(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert message in _err(["simulate", *argv], capsys)


def test_a_simulation_that_cannot_fit_in_memory_is_refused_before_allocating() -> None:
    """``--speed 0.1`` (inside the documented range): 1220 s of data (4 m run-out), about 32 GB."""
    sc = PipelineConfig.from_file(None, {"speed": 0.1}).scenario
    with pytest.raises(ConfigError, match=r"needs about 32 GB \(9.99e\+06 samples: 1220 s at 8192 Hz"):
        sc.check_simulation_size(limit=4e9)
    PipelineConfig.from_file(None, {}).scenario.check_simulation_size(limit=4e9)  # the default fits


def test_set_reads_exponents_as_numbers(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``--set vehicle.k1=1.5e6`` is the number 1.5e6 (YAML 1.1 would give the string '1.5e6')."""
    out = tmp_path / "c.npz"
    assert vbi(["simulate", "--approach", "4", "--set", "vehicle.k1=1.5e6", "--json", "--out", str(out)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["scenario"]["vehicle"]["k1"] == 1.5e6


def test_identify_of_a_crossing_file_takes_the_pipeline_keys_of_the_bags_config(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """One parameter file for bags and .npz crossings: its pipeline keys (``pre_roll``,
    ``load_uncertainty``, …) are applied to a crossing file too, not refused as unknown."""
    out = tmp_path / "c.npz"
    assert vbi(["simulate", "--out", str(out)]) == 0
    capsys.readouterr()
    cfg = tmp_path / "vbi.yaml"
    keys = "    pre_roll: 0.25\n    storage: mcap\n    load_uncertainty: 0.05\n"
    cfg.write_text("/**:\n  ros__parameters:\n" + keys)
    widths = []
    for extra in ([], ["--config", str(cfg)]):
        assert vbi(["identify", str(out), "--json", *extra]) == 0
        est = json.loads(capsys.readouterr().out)["estimate"]
        lo, hi = est["interval"]
        assert lo <= 0.03 <= hi
        widths.append((hi - lo) / est["damping_refined"])
    assert widths[1] > 10 * widths[0]  # the loads' share (measured: 0.3 % → 11 %)


def test_identify_of_a_file_that_is_not_a_crossing(capsys: pytest.CaptureFixture[str]) -> None:
    assert "/dev/null: not a vbi crossing file" in _err(["identify", "/dev/null"], capsys)


def test_recording_onto_an_existing_bag_is_refused(tmp_path: Path) -> None:
    (tmp_path / "bag").mkdir()
    with pytest.raises(ConfigError, match="already exists: give a new directory"):
        BagRecorder(tmp_path / "bag")
    with pytest.raises(ConfigError, match="is not a directory"):
        BagRecorder(tmp_path / "missing" / "bag")


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A bag with a damaged crossing (ends on the bridge) then a good one, and its config file."""
    cfg = PipelineConfig.from_file(None, SETTINGS)
    drive: DriveMessages = drive_messages(simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start)
    tmp = tmp_path_factory.mktemp("cli")
    path = corpus_bag(tmp / "bag", "ends_on_the_bridge", drive, cfg)
    conf = tmp / "conf.yaml"
    conf.write_text(
        "/**:\n  ros__parameters:\n    approach: 15.0\n    speed: 25.0\n    bridge:\n      preset: '25m'\n"
    )
    assert BAD_DRIVES["ends_on_the_bridge"]
    return path, conf


def _identify(bag: tuple[Path, Path], capsys: pytest.CaptureFixture[str], *flags: str) -> Any:
    assert vbi(["identify", str(bag[0]), "--config", str(bag[1]), "--json", *flags]) == 0

    def no_nan(name: str) -> None:
        raise AssertionError(f"{name} is not JSON")

    return json.loads(capsys.readouterr().out, parse_constant=no_nan)


def test_identify_bag_json_has_null_for_a_rejected_crossing(
    bag: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """Item 11: ``NaN`` is not JSON (``JSON.parse`` throws); a rejected estimate has ``null``."""
    doc = _identify(bag, capsys)
    bad, good = doc["crossings"]
    assert bad["estimate"]["status"] == "rejected"
    assert bad["estimate"]["damping"] is None
    assert good["estimate"]["damping_refined"] == pytest.approx(0.03, abs=3e-4)


def test_identify_bag_applies_grid_no_refine_pre_roll_and_elements(
    bag: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """Item 10: each flag changes the bag's result as it does for a crossing file."""
    base = _identify(bag, capsys)["crossings"][1]
    # the paper's method refines off the grid (the calibrated chain's minimum is exactly 3 % here)
    plain = _identify(bag, capsys, "--no-calibrate")["crossings"][1]
    assert plain["estimate"]["damping_refined"] != plain["estimate"]["damping"]
    fixed = _identify(bag, capsys, "--no-refine")["crossings"][1]["estimate"]
    assert fixed["damping_refined"] == fixed["damping"] == pytest.approx(0.03)
    grid = _identify(bag, capsys, "--grid", "0.02", "0.04", "0.005", "--no-refine")["crossings"][1]
    assert grid["estimate"]["grid"] == pytest.approx([0.02, 0.025, 0.03, 0.035, 0.04])
    short = _identify(bag, capsys, "--record-approach", "0")["crossings"][1]
    longer = _identify(bag, capsys, "--pre-roll", "0.4", "--record-approach", "0")["crossings"][1]
    assert longer["samples"] == short["samples"] + round(0.15 * 8192)
    # issue 11: the whole 15 m approach is kept, too short to calibrate: the configured vehicle
    assert base["samples"] > short["samples"] + round(8192 * 8.0 / 25.0)
    cal = base["estimate"]["calibration"]
    assert cal["status"] == "nominal"
    assert "too little approach road" in cal["reason"]
    for key in ("k1_factor", "k2_factor", "c1_factor", "c2_factor", "distance_factor", "approach_residual"):
        assert key in cal
    off = _identify(bag, capsys, "--no-calibrate")["crossings"][1]["estimate"]
    assert off["calibration"]["status"] == "off"
    coarse = _identify(bag, capsys, "--elements", "4", "--no-refine")["crossings"][1]["estimate"]
    assert not np.allclose(coarse["error"], fixed["error"], rtol=1e-3)


def test_identify_bag_refuses_what_a_bag_cannot_do(
    bag: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    message = "--known-ic needs the true initial state, which a bag does not hold"
    assert message in _err(["identify", str(bag[0]), "--known-ic"], capsys)


def test_identify_bag_searches_damping_and_bridge_stiffness(
    bag: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """Issue 11 item 5: the paper's joint (ξ, EJ) search on a bag, as on a crossing file."""
    bad, good = _identify(bag, capsys, "--search", "bridge", "--stiffness", "0.98", "1.02", "0.02")[
        "crossings"
    ]
    assert "surface" not in bad
    srf = good["surface"]
    assert srf["kind"] == "bridge"
    assert srf["stiffness_grid"] == pytest.approx([0.98, 1.0, 1.02])
    assert srf["stiffness_factor"] == pytest.approx(1.0)
    assert srf["damping"] == pytest.approx(0.03, abs=1.5e-3)

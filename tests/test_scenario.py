"""Scenario validation, ROS 2 parameter files, crossing files and the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from vbi_core import ConfigError, DataError, RoadSpec, Scenario, load_crossing, simulate_crossing
from vbi_core.cli import main
from vbi_core.models.vehicle import HalfCar


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"speed": 0.0}, r"speed must be in \[0.1, 100\] m/s \(got 0.0\)"),
        ({"speed": -5.0}, r"speed must be in \[0.1, 100\] m/s"),
        ({"speed": 150.0}, r"speed must be in \[0.1, 100\] m/s"),
        ({"approach": 2.0}, r"approach must be in \[3, 10000\] m"),
        ({"snr": -1.0}, r"snr must be in \[0, 1e\+06\]"),
        ({"tolerance": 0.0}, r"tolerance must be in \[1e-09, 0.1\]"),
        ({"theta": 1.2}, r"theta must be in \[1.37, 3\]"),
    ],
)
def test_nonsensical_scenario_is_rejected_naming_parameter_and_range(
    changes: dict[str, float], message: str
) -> None:
    with pytest.raises(ConfigError, match=message):
        Scenario().replace(**changes)


def test_a_drive_that_cannot_be_simulated_is_refused_by_the_simulation_not_by_the_config() -> None:
    """Below the simulation's sampling rate, or accelerating from under half the bridge speed:
    refused when simulated, but a valid configuration to identify a recorded drive with (its
    speed comes from the odometry)."""
    for changes, message in (
        ({"sampling_rate": 500.0}, r"sampling_rate must be >= 800 Hz"),
        ({"speed": 12.0, "acceleration": 1.0, "approach": 60.0}, r"12 m/s at the bridge, 4.9 m/s at one end"),
    ):
        sc = Scenario().replace(**changes)  # a configuration of a recorded drive: accepted
        with pytest.raises(ConfigError, match=message):
            sc.check_simulation_size()
        with pytest.raises(ConfigError, match=message):
            simulate_crossing(sc)


def test_road_file_kind_requires_a_file() -> None:
    with pytest.raises(ConfigError, match=r"road\.file must name a profile file"):
        RoadSpec(kind="file")


def test_road_file_too_short_for_the_drive_is_rejected(tmp_path: Path) -> None:
    f = tmp_path / "short.csv"
    f.write_text("0, 0\n10, 0\n")
    sc = Scenario(road=RoadSpec(kind="file", file=str(f)), approach=10.0)
    with pytest.raises(ConfigError, match=r"covers \[0, 10\] m but the drive needs"):
        simulate_crossing(sc)


def test_measured_profile_file_drives_the_simulation(tmp_path: Path) -> None:
    f = tmp_path / "bump.csv"
    x = np.linspace(-20, 25, 901)
    f.write_text("\n".join(f"{a:.4f}, {0.005 * np.exp(-((a + 2) ** 2) / 0.1):.6e}" for a in x))
    cr = simulate_crossing(Scenario(road=RoadSpec(kind="file", file=str(f)), approach=10.0))
    assert cr.profile[:, 0].max() == pytest.approx(0.005, rel=0.05)


PARAM_FILE = """
/**:
  ros__parameters:
    bridge:
      preset: "25m"
      damping_ratio: 0.02
    vehicle:
      preset: "frequency_matched"
    road:
      road_class: "C"
      seed: 9
    speed: 15.0
    approach: 20.0
"""


def test_ros2_parameter_file_builds_the_scenario(tmp_path: Path) -> None:
    f = tmp_path / "params.yaml"
    f.write_text(PARAM_FILE)
    sc = Scenario.from_file(f)
    assert sc.bridge.span == 25.0
    assert sc.bridge.second_moment == pytest.approx(1.3901)
    assert sc.bridge.damping_ratio == 0.02
    assert isinstance(sc.vehicle, HalfCar)
    assert sc.vehicle.k1 == 7.96e6
    assert (sc.road.road_class, sc.road.seed, sc.speed, sc.approach) == ("C", 9, 15.0, 20.0)


def test_dotted_and_nested_keys_are_equivalent() -> None:
    a = Scenario.from_dict({"bridge": {"preset": "35m", "n_elements": 12}, "speed": 12.0})
    b = Scenario.from_dict({"bridge.preset": "35m", "bridge.n_elements": 12, "speed": 12.0})
    assert a == b


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"bridge.spam": 1.0}, r"unknown parameter\(s\) bridge.spam; allowed:"),
        ({"velocity": 1.0}, r"unknown parameter\(s\) 'velocity'; allowed:"),
        ({"bridge.preset": "20m"}, r"bridge.preset must be one of '15m', '25m', '35m'"),
        ({"vehicle.preset": "truck"}, r"vehicle.preset must be one of 'paper', 'frequency_matched'"),
        ({"speed": "fast"}, r"speed must be a number"),
        ({"road.kind": "gravel"}, r"road.kind must be one of 'iso8608', 'smooth', 'file'"),
        ({"road.pothole": "yes"}, r"road.pothole must be true or false"),
    ],
)
def test_bad_configuration_is_rejected_by_name(params: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        Scenario.from_dict(params)


def test_config_file_that_is_not_a_parameter_file_is_rejected(tmp_path: Path) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text("speed: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        Scenario.from_file(f)
    f.write_text("vbi:\n  speed: 3\n")
    with pytest.raises(ConfigError, match="must hold 'ros__parameters'"):
        Scenario.from_file(f)


def test_config_file_tags_are_not_executed(tmp_path: Path) -> None:
    f = tmp_path / "evil.yaml"
    f.write_text("/**:\n  ros__parameters:\n    speed: !!python/object/apply:os.system ['echo hi']\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        Scenario.from_file(f)


def test_crossing_file_round_trips(tmp_path: Path, short_scenario: Scenario) -> None:
    cr = simulate_crossing(short_scenario)
    back = load_crossing(cr.save(tmp_path / "c.npz"))
    assert back.scenario == cr.scenario
    assert (back.enter_index, back.exit_index, back.iterations) == (
        cr.enter_index,
        cr.exit_index,
        cr.iterations,
    )
    np.testing.assert_array_equal(back.measured_acceleration, cr.measured_acceleration)


def test_non_crossing_file_is_a_clear_error(tmp_path: Path) -> None:
    f = tmp_path / "x.npz"
    f.write_bytes(b"not a zip")
    with pytest.raises(DataError, match="not a vbi crossing file"):
        load_crossing(f)


def test_cli_simulate_saves_a_crossing_and_prints_a_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "c.npz"
    assert main(["simulate", "--approach", "5", "--bridge", "25m", "--speed", "25", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "25 m" in text
    assert "iterations" in text
    cr = load_crossing(out)
    assert cr.scenario.bridge.span == 25.0
    assert cr.scenario.speed == 25.0


def test_cli_json_output_is_machine_readable(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "c.npz"
    assert (
        main(["simulate", "--approach", "5", "--set", "road.kind=smooth", "--json", "--out", str(out)]) == 0
    )
    doc = json.loads(capsys.readouterr().out)
    assert doc["scenario"]["road"]["kind"] == "smooth"
    assert doc["iterations"] >= 2


def test_cli_bad_input_exits_2_with_the_reason(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--damping", "1.5", "--out", str(tmp_path / "c.npz")]) == 2
    err = capsys.readouterr().err
    assert "bridge.damping_ratio must be in (0, 1)" in err
    assert "Traceback" not in err


def test_exponent_floats_are_numbers_as_in_ros_parameter_files(tmp_path: Path) -> None:
    # YAML 1.1 (PyYAML) reads 3.4e10 as a string; YAML 1.2 and ROS 2's parser read a number
    f = tmp_path / "s.yaml"
    f.write_text(
        "/**:\n  ros__parameters:\n    bridge: {youngs_modulus: 3.4e10, span: 2.5e1}\n    speed: 1.5e1\n"
    )
    sc = Scenario.from_file(f)
    assert (sc.bridge.youngs_modulus, sc.bridge.span, sc.speed) == (3.4e10, 25.0, 15.0)

"""The road kept after the bridge follows from the bridge-position search (issue 22, item 3).

The README promises an odometry offset of ±3 m is located and corrected: the search needs
``max_offset`` (3 m) of road after the rear axle leaves the bridge for a negative offset. The
identifier kept min(3.5, run_out − 0.1) m, 0.9 m with the simulator's default run-out: +2 m gave
4.5 %, +3 m 6.9 % (``model_mismatch``) and −3 m was rejected.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from vbi_core import Scenario, simulate_crossing
from vbi_core.identification import CalibrationOptions
from vbi_core.io.bag_writer import write_drive_bag
from vbi_core.io.drive import drive_messages
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_bag

XI = 0.026


def test_the_road_kept_after_the_bridge_is_the_position_search_s_room() -> None:
    copts = CalibrationOptions()
    assert copts.search_room == pytest.approx(copts.max_offset + 0.5)
    assert CalibrationOptions(max_offset=5.0).search_room == pytest.approx(5.5)
    assert CalibrationOptions(fixed=("position",)).search_room == 0.0
    cfg = PipelineConfig.from_file(None)
    assert cfg.assembler().post == pytest.approx(copts.search_room)
    # not the simulator's run-out ...
    short = PipelineConfig.from_file(None, {"run_out": 1.0})
    assert short.assembler().post == pytest.approx(copts.search_room)
    # ... which by default gives a simulated drive that room, so its crossing closes on it
    assert Scenario().run_out > copts.search_room
    assert cfg.scenario.run_out > cfg.assembler().post
    assert PipelineConfig.from_file(None, {"calibration_fixed": "position"}).assembler().post == 0.5


@pytest.fixture(scope="module")
def drive_bag(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, PipelineConfig]:
    """A noise-free drive with the default configuration (its damping 2.6 %, 22 m/s)."""
    cfg = PipelineConfig.from_file(None, {"bridge.damping_ratio": XI, "speed": 22.0, "approach": 60.0})
    cr = simulate_crossing(cfg.scenario)
    d = drive_messages(cr, bridge_start=cfg.bridge_start, t0_ns=1_800_000_000 * 10**9)
    path = tmp_path_factory.mktemp("room") / "drive"
    write_drive_bag(path, [d], namespace=cfg.namespace, storage=cfg.storage)
    return path, cfg


@pytest.mark.parametrize("offset", [-3.0, -2.0, 2.0, 3.0])
def test_an_entrance_offset_of_up_to_3_m_is_located_with_the_default_config(
    drive_bag: tuple[Path, PipelineConfig], offset: float
) -> None:
    path, _ = drive_bag
    # the configured entrance `offset` metres along the odometry from the true one: the true
    # entrance is found `-offset` from the configured one
    wrong = PipelineConfig.from_file(
        None, {"bridge.damping_ratio": XI, "speed": 22.0, "approach": 60.0 + offset}
    )
    ((crossing, est),) = identify_bag(path, wrong)
    assert crossing.complete, crossing.problems
    assert est.status == "ok", est.reason
    assert est.calibration.entrance_offset == pytest.approx(-offset, abs=0.01)
    assert est.damping_refined == pytest.approx(XI, rel=0.002)


def test_the_assembler_closes_a_simulated_crossing_with_the_search_s_room_before_the_drive_ends() -> None:
    """What the live identifier closes on: the default drive goes on past the road the assembler
    waits for, so the crossing closes while the drive is still running (not only when the data
    stop), with the search's room after the rear axle."""
    cfg = PipelineConfig.from_file(None, {"approach": 15.0})
    d = drive_messages(simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start)
    asm = cfg.assembler()
    asm.add_serialized(d.front, d.rear, d.odom)
    (crossing,) = asm.poll()  # no finish(): closed on the odometry reaching the room
    assert crossing.complete, crossing.problems
    assert crossing.record is not None
    sc = cfg.scenario
    after = crossing.record.position[-1] - sc.bridge.span - sc.vehicle.wheelbase
    sample = sc.speed / sc.sampling_rate  # the window ends at the last Imu sample before it
    assert cfg.calibration_options().search_room - sample <= after < sc.run_out

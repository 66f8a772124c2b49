"""The answer does not depend on the epoch of the stamps (issue 22, item 1).

Real bags carry absolute epoch stamps (~1.8e9 s); a record's ``t0`` is its first Imu stamp. Every
public path (the Python API on an :class:`AxleRecord`, the assembler that the live identifier and
the bag reader feed, ``identify_bag`` and ``vbi identify BAG --config FILE --json``) must give the
same estimate for the same drive stamped from 0 and from 1.8e9 s, a varying speed included (the
linear correction's least squares in ``1, t, t_rear`` was ill-conditioned in raw epoch seconds).
"""

from __future__ import annotations

import dataclasses
import functools
import json
from pathlib import Path

import numpy as np
import pytest

from vbi_core import AxleRecord, identify_damping, simulate_crossing
from vbi_core.cli import main as vbi
from vbi_core.identification import DampingEstimate, identify_calibrated
from vbi_core.io.assembler import AssembledCrossing
from vbi_core.io.bag_writer import write_drive_bag
from vbi_core.io.drive import drive_messages
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_bag, identify_crossing
from vbi_core.simulation.crossing import Crossing

EPOCH_NS = 1_800_000_000_123_456_789  # 2027-01-15, not a round number of samples
EPOCH = EPOCH_NS * 1e-9

#: A bridge of its own (no preset): 20 m, first frequency 4.1 Hz, ξ 2.8 %.
CONFIG = """\
/**:
  ros__parameters:
    bridge:
      span: 20.0
      youngs_modulus: 3.5e10
      second_moment: 0.95
      mass_per_length: 31000.0
      damping_ratio: 0.028
    speed: {speed}
    acceleration: {acceleration}
    approach: 60.0
"""


def _config(speed: float, acceleration: float) -> str:
    return CONFIG.format(speed=speed, acceleration=acceleration)


@functools.cache
def _drive(speed: float, acceleration: float) -> tuple[PipelineConfig, Crossing]:
    cfg = PipelineConfig.from_params(
        {
            "bridge.span": 20.0,
            "bridge.youngs_modulus": 3.5e10,
            "bridge.second_moment": 0.95,
            "bridge.mass_per_length": 31000.0,
            "bridge.damping_ratio": 0.028,
            "speed": speed,
            "acceleration": acceleration,
            "approach": 60.0,
        }
    )
    return cfg, simulate_crossing(cfg.scenario)


def _same(a: DampingEstimate, b: DampingEstimate, *, shift: float) -> None:
    """The same estimate, its times ``shift`` [s] apart."""
    assert a.status == b.status == "ok", (a.reason, b.reason)
    np.testing.assert_allclose(b.damping_refined, a.damping_refined, rtol=1e-9, atol=0)
    np.testing.assert_allclose(b.interval, a.interval, rtol=1e-9, atol=0)
    for name in ("position_offset", "misfit_ratio", "distance_factor", "k1_factor"):
        np.testing.assert_allclose(
            getattr(b.calibration, name), getattr(a.calibration, name), rtol=1e-9, atol=1e-12
        )
    # the times are reported in the stamps' frame (at 1.8e9 s a float resolves 0.24 µs)
    assert b.enter_time - shift == pytest.approx(a.enter_time, abs=1e-6)
    assert b.exit_time - shift == pytest.approx(a.exit_time, abs=1e-6)


@pytest.mark.parametrize(("speed", "acceleration"), [(23.0, -1.8), (20.0, 1.5), (20.0, 0.0)])
def test_identify_calibrated_gives_the_same_answer_for_epoch_stamps(
    speed: float, acceleration: float
) -> None:
    cfg, cr = _drive(speed, acceleration)
    rec, _ = AxleRecord.from_crossing(cr, approach=cfg.record_approach, run_out=4.0)
    assert rec.t0 < 1.0  # the simulation's clock starts at 0
    late = dataclasses.replace(rec, t0=rec.t0 + EPOCH)
    sc = cfg.scenario
    kw = {"options": cfg.identification_options(), "calibration": cfg.calibration_options()}
    at_zero = identify_calibrated(rec, sc.vehicle, sc.bridge, **kw)  # type: ignore[arg-type]
    at_epoch = identify_calibrated(late, sc.vehicle, sc.bridge, **kw)  # type: ignore[arg-type]
    _same(at_zero, at_epoch, shift=EPOCH)
    assert at_zero.damping_refined == pytest.approx(0.028, rel=0.01)


def test_identify_damping_and_identify_crossing_give_the_same_answer_for_epoch_stamps() -> None:
    cfg, cr = _drive(23.0, -1.8)
    rec, _ = AxleRecord.from_crossing(cr, approach=cfg.record_approach, run_out=4.0)
    late = dataclasses.replace(rec, t0=rec.t0 + EPOCH)
    sc = cfg.scenario
    plain = [
        identify_damping(r, sc.vehicle, sc.bridge, options=cfg.identification_options()) for r in (rec, late)
    ]
    assert plain[1].damping_refined == pytest.approx(plain[0].damping_refined, rel=1e-9)
    assert plain[1].enter_time - EPOCH == pytest.approx(plain[0].enter_time, abs=1e-6)
    a, b = (identify_crossing(AssembledCrossing(0, r, (), 0, 0, r.n_samples), cfg) for r in (rec, late))
    _same(a, b, shift=EPOCH)


def _assembled(cfg: PipelineConfig, cr: Crossing, t0_ns: int) -> AssembledCrossing:
    """The drive stamped from ``t0_ns``, fed to the assembler as the live identifier feeds it."""
    d = drive_messages(cr, bridge_start=cfg.bridge_start, t0_ns=t0_ns, odom_rate=200.0)
    asm = cfg.assembler()
    asm.add_serialized(d.front, d.rear, d.odom)
    (crossing,) = asm.poll() + asm.finish()
    return crossing


def test_the_assembler_cuts_the_same_record_from_epoch_stamps() -> None:
    cfg, cr = _drive(23.0, -1.8)
    a, b = _assembled(cfg, cr, 0), _assembled(cfg, cr, EPOCH_NS)
    assert a.complete, a.problems
    assert b.complete, b.problems
    assert b.start_ns - EPOCH_NS == a.start_ns
    assert a.record is not None
    assert b.record is not None
    np.testing.assert_array_equal(b.record.acceleration, a.record.acceleration)
    np.testing.assert_allclose(b.record.position, a.record.position, rtol=0, atol=1e-12)
    assert b.record.t0 - EPOCH == pytest.approx(a.record.t0, abs=1e-6)
    _same(identify_crossing(a, cfg), identify_crossing(b, cfg), shift=EPOCH)


def test_identify_bag_and_the_cli_give_the_same_answer_for_epoch_stamps(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg, cr = _drive(23.0, -1.8)
    config = tmp_path / "bridge.yaml"
    config.write_text(_config(23.0, -1.8))
    assert PipelineConfig.from_file(config).scenario == cfg.scenario
    estimates, docs = [], []
    for t0_ns in (0, EPOCH_NS):
        bag = tmp_path / f"drive_{t0_ns}"
        d = drive_messages(cr, bridge_start=cfg.bridge_start, t0_ns=t0_ns, odom_rate=200.0)
        write_drive_bag(bag, [d], namespace=cfg.namespace, storage=cfg.storage)
        ((_, est),) = identify_bag(bag, cfg)
        estimates.append(est)
        assert vbi(["identify", str(bag), "--config", str(config), "--json"]) == 0
        docs.append(json.loads(capsys.readouterr().out)["crossings"][0]["estimate"])
    _same(*estimates, shift=EPOCH)
    assert estimates[0].damping_refined == pytest.approx(0.028, rel=0.01)
    zero, late = docs
    assert zero["status"] == late["status"] == "ok"
    assert late["damping_refined"] == pytest.approx(zero["damping_refined"], rel=1e-9)
    assert late["damping_refined"] == pytest.approx(estimates[0].damping_refined, rel=1e-9)


def test_a_crossing_that_closes_next_to_an_imu_sample_has_the_same_window_at_any_epoch() -> None:
    """The assembler's window in integer nanoseconds (a hostile tester's bag, issue 22): the
    odometry reaches the close distance 100 ns before an Imu sample. In float64 an epoch stamp
    (1.8e18 ns) is 256 ns coarse, so at some epochs the sample fell inside the window, at 0 not."""
    cfg, _ = _drive(20.0, 0.0)
    probe = cfg.assembler()
    close_x = probe.bridge_start + probe.span + probe.wheelbase + probe.post
    fs, v = probe.fs, 16.0
    rel = np.round(np.arange(int((close_x + 5.0) / v * fs)) / fs * 1e9).astype(np.int64)
    j = int(np.searchsorted(v * rel * 1e-9, close_x))
    crafted = int(rel[j]) - 100  # the odometry message at the close distance
    t_odom = rel[::40]
    t_odom = np.sort(np.r_[t_odom[np.abs(t_odom - crafted) > 20_000_000], crafted])
    x_odom = np.where(t_odom == crafted, close_x, v * t_odom * 1e-9)
    imu = np.zeros((rel.size, 3))
    imu[:, 2] = 9.80665

    def samples(epoch: int) -> int:
        asm = cfg.assembler()
        for axle in (0, 1):
            asm.add_imu(axle, epoch + rel, imu)
        asm.add_odometry(epoch + t_odom, x_odom, np.full(t_odom.size, v))
        (crossing,) = asm.poll() + asm.finish()
        assert crossing.end_ns - epoch < crafted, "the sample after the close is outside the window"
        return crossing.samples

    at_zero = samples(0)
    assert {samples(EPOCH_NS - EPOCH_NS % 256 + 8 * i) for i in range(32)} == {at_zero}

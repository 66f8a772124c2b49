"""ROS-free pipeline pieces: message codec, crossing assembly and its checks, bags offline."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from vbi_core import DataError, simulate_crossing
from vbi_core.io.assembler import AssembledCrossing
from vbi_core.io.bag_writer import write_drive_bag
from vbi_core.io.drive import DriveMessages, drive_messages
from vbi_core.io.messages import decode_imu, decode_odometry, encode_imu, encode_odometry, typestore
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_bag, identify_crossing


@pytest.fixture(scope="module")
def cfg() -> PipelineConfig:
    return PipelineConfig.from_file(None, {"approach": 15.0, "bridge.preset": "25m"})


@pytest.fixture(scope="module")
def drive(cfg: PipelineConfig) -> DriveMessages:
    return drive_messages(simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start)


def test_imu_encoding_follows_rep145_and_round_trips() -> None:
    stamps = np.array([0, 122_070, 1_000_000_000_123], dtype=np.int64)
    az = np.array([9.806, 10.5, 9.0])
    msgs = encode_imu(stamps, az, "axle_rear", variance=0.04)
    m: Any = typestore().deserialize_cdr(msgs[2], "sensor_msgs/msg/Imu")
    assert (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id) == (1000, 123, "axle_rear")
    assert m.linear_acceleration.z == 9.0
    assert m.orientation_covariance[0] == -1.0
    assert m.angular_velocity_covariance[0] == -1.0
    np.testing.assert_array_equal(m.linear_acceleration_covariance, np.diag([0.04] * 3).ravel())
    s, acc = decode_imu(msgs)
    np.testing.assert_array_equal(s, stamps)
    np.testing.assert_array_equal(acc[:, 2], az)


def test_decoding_rejects_foreign_bytes_and_nan() -> None:
    with pytest.raises(DataError, match="sensor_msgs/Imu"):
        decode_imu([b"\x00\x01\x00\x00" + b"\x00" * 40])
    bad = encode_imu(np.array([0]), np.array([np.nan]), "axle_front")
    with pytest.raises(DataError, match="non-finite"):
        decode_imu(bad)
    with pytest.raises(DataError, match="Odometry"):
        decode_odometry([b"\x00\x01\x00\x00garbage"])


def test_odometry_round_trips() -> None:
    s, x, v = decode_odometry([encode_odometry(2_500_000_000, 101.25, 19.5)])
    assert (int(s[0]), float(x[0]), float(v[0])) == (2_500_000_000, 101.25, 19.5)


def _feed(
    cfg: PipelineConfig, d: DriveMessages, keep: slice | np.ndarray | None = None, rear_shift: int = 0
) -> list[AssembledCrossing]:
    asm = cfg.assembler()
    idx = np.arange(d.stamps_ns.size) if keep is None else np.arange(d.stamps_ns.size)[keep]
    sf, af = decode_imu([d.front[i] for i in idx])
    sr, ar = decode_imu([d.rear[i] for i in idx])
    out = []
    for a in range(0, idx.size, 4096):  # feed in batches like the node does
        asm.add_imu(0, sf[a : a + 4096], af[a : a + 4096])
        asm.add_imu(1, sr[a : a + 4096] + rear_shift, ar[a : a + 4096])
        t_hi = sf[min(a + 4095, idx.size - 1)]
        sel = d.stamps_ns[d.odom_index] <= t_hi
        asm.add_odometry(*decode_odometry([m for m, s in zip(d.odom, sel, strict=True) if s]))
        d = DriveMessages(
            d.stamps_ns,
            d.front,
            d.rear,
            d.odom_index[~sel],
            [m for m, s in zip(d.odom, sel, strict=True) if not s],
            d.midspan,
            d.true_damping,
        )
        out += asm.poll()
    return out + asm.finish()


def test_complete_crossing_is_assembled_and_identified(cfg: PipelineConfig, drive: DriveMessages) -> None:
    (c,) = _feed(cfg, drive)
    assert c.complete
    assert c.record is not None
    assert c.record.position[0] < -cfg.pre_roll * cfg.scenario.speed * 0.9
    assert c.record.position[-1] - cfg.scenario.vehicle.wheelbase > cfg.scenario.bridge.span
    est = identify_crossing(c, cfg)
    assert est.status == "ok"
    assert est.damping_refined == pytest.approx(0.03, abs=2e-4)


def test_dropped_samples_reject_the_crossing_with_the_count(
    cfg: PipelineConfig, drive: DriveMessages
) -> None:
    keep = np.ones(drive.stamps_ns.size, dtype=bool)
    keep[8000:8005] = False  # on the bridge
    (c,) = _feed(cfg, drive, keep)
    assert not c.complete
    assert any("5 front-axle sample(s) missing" in p for p in c.problems)
    est = identify_crossing(c, cfg)
    assert est.status == "rejected"
    assert np.isnan(est.damping)
    assert "missing" in est.reason


def test_axle_streams_that_do_not_line_up_are_rejected(cfg: PipelineConfig, drive: DriveMessages) -> None:
    (c,) = _feed(cfg, drive, rear_shift=50_000)
    assert any("do not line up" in p for p in c.problems)


def test_data_ending_on_the_bridge_is_an_incomplete_crossing(
    cfg: PipelineConfig, drive: DriveMessages
) -> None:
    n_on = int(np.searchsorted(drive.stamps_ns, drive.stamps_ns[-1] - 500_000_000))
    (c,) = _feed(cfg, drive, slice(0, n_on))
    assert c.record is None
    assert "ended before the rear axle left the bridge" in c.problems[0]


def test_bag_offline_identification_matches_and_counts_every_message(
    tmp_path: Path, cfg: PipelineConfig
) -> None:
    drives = []
    t0 = 0
    for k in range(2):
        d = drive_messages(simulate_crossing(cfg.scenario_for(k)), bridge_start=cfg.bridge_start, t0_ns=t0)
        drives.append(d)
        t0 = int(d.stamps_ns[-1]) + 1_000_000_000
    rec = write_drive_bag(tmp_path / "bag", drives, namespace=cfg.namespace, storage=cfg.storage)
    assert rec.counts[cfg.topic("axle_front/imu")] == sum(d.stamps_ns.size for d in drives)
    results = identify_bag(tmp_path / "bag", cfg)
    assert [c.index for c, _ in results] == [0, 1]
    for (c, est), d in zip(results, drives, strict=True):
        assert c.complete
        assert est.damping_refined == pytest.approx(d.true_damping, abs=2e-4)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_bags_open_with_anyreader_and_carry_message_definitions(
    tmp_path: Path, cfg: PipelineConfig, drive: DriveMessages, storage: str
) -> None:
    from rosbags.highlevel import AnyReader

    c2 = PipelineConfig(scenario=cfg.scenario, storage=storage)
    write_drive_bag(tmp_path / "bag", [drive], namespace=c2.namespace, storage=c2.storage)
    with AnyReader([tmp_path / "bag"], default_typestore=typestore()) as reader:
        topics = {c.topic: c for c in reader.connections}
        conn = topics[cfg.topic("axle_front/imu")]
        assert conn.msgcount == drive.stamps_ns.size
        assert "geometry_msgs/Vector3 linear_acceleration" in conn.msgdef.data
        stamps = [s for _, s, _ in reader.messages(connections=[conn])]
    assert stamps == sorted(stamps)


def test_missing_topic_and_corrupt_bag_are_clear_errors(tmp_path: Path, cfg: PipelineConfig) -> None:
    from vbi_core.io.bag_writer import BagRecorder

    rec = BagRecorder(tmp_path / "empty")
    rec.add_topic(cfg.topic("odom"), "nav_msgs/msg/Odometry")
    rec.close()
    with pytest.raises(DataError, match="has no topic /vbi/axle_front/imu"):
        identify_bag(tmp_path / "empty", cfg)
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "metadata.yaml").write_text("not: a bag\n")
    with pytest.raises(DataError, match="cannot open bag"):
        identify_bag(tmp_path / "junk", cfg)


def test_a_crossing_whose_imu_tail_never_arrives_is_closed_as_incomplete(
    cfg: PipelineConfig, drive: DriveMessages
) -> None:
    """Odometry keeps coming, the last 0.3 s of Imu samples never do: not a stall, a rejection."""
    asm = cfg.assembler()
    n_cut = int(np.searchsorted(drive.stamps_ns, drive.stamps_ns[-1] - 300_000_000))
    sf, af = decode_imu(drive.front[:n_cut])
    sr, ar = decode_imu(drive.rear[:n_cut])
    asm.add_imu(0, sf, af)
    asm.add_imu(1, sr, ar)
    st, x, v = decode_odometry(drive.odom)
    asm.add_odometry(st, x, v)
    assert asm.poll() == []  # still waiting for the Imu samples
    later = st[-1] + np.arange(1, 400, dtype=np.int64) * 10_000_000  # 4 s more odometry, parked
    asm.add_odometry(later, np.full(later.size, x[-1] + 0.0), np.zeros(later.size))
    (c,) = asm.poll()
    assert not c.complete
    assert any("missing" in p or "expected" in p for p in c.problems)


def test_the_warm_up_identifies_a_simulated_crossing_of_the_configured_bridge() -> None:
    from vbi_core.pipeline.offline import warm_up

    cfg = PipelineConfig.from_params({"bridge.preset": "25m", "bridge.damping_ratio": 0.045, "speed": 25.0})
    est = warm_up(cfg)
    assert est.status == "ok"
    np.testing.assert_allclose(est.damping_refined, 0.045, rtol=1e-3)


def test_the_warm_up_of_a_slow_configured_speed_drives_fast(monkeypatch: pytest.MonkeyPatch) -> None:
    """A restarted identifier warms up while the streams go on: its crossing is the configured
    bridge driven at WARM_UP_SPEED (35 m at 10 m/s cost 4.0 s of CPU, 2.2 s at 30 m/s), never
    slower, and a faster configured speed is kept."""
    from vbi_core import simulate_crossing
    from vbi_core.pipeline import offline

    driven: list[Any] = []

    def simulate(sc: Any, **kw: Any) -> Any:
        driven.append(sc)
        return simulate_crossing(sc, **kw)

    monkeypatch.setattr(offline, "simulate_crossing", simulate)
    for speed, acceleration, want in ((10.0, 0.1, offline.WARM_UP_SPEED), (35.0, 0.0, 35.0)):
        cfg = PipelineConfig.from_params(
            {"bridge.preset": "15m", "speed": speed, "acceleration": acceleration}
        )
        assert offline.warm_up(cfg).status == "ok"
        assert (driven[-1].speed, driven[-1].acceleration) == (want, 0.0)
        assert driven[-1].bridge == cfg.scenario.bridge

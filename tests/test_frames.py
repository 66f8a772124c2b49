"""The Imu frame ids of the topic contract: a stream carrying the other axle's is rejected."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from corpus.bags import write_bag

from vbi_core.io.drive import DriveMessages
from vbi_core.io.messages import decode_imu, encode_imu
from vbi_core.io.packed import other_axle_stamps, other_axle_stamps_packed
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_bag


def _relabelled(d: DriveMessages, front: str, rear: str) -> DriveMessages:
    fs, fa = decode_imu(d.front)
    rs, ra = decode_imu(d.rear)
    return DriveMessages(
        d.stamps_ns, encode_imu(fs, fa[:, 2], front), encode_imu(rs, ra[:, 2], rear), d.odom_index, d.odom,
        d.midspan, d.true_damping,
    )  # fmt: skip


def test_the_other_axles_frame_id_is_found_in_lists_and_packed_batches() -> None:
    stamps = np.arange(5, dtype=np.int64) * 122_070 + 1_800_000_000_000_000_000
    msgs = encode_imu(stamps, np.full(5, 9.8), "axle_front")
    mixed = [*msgs[:2], *encode_imu(stamps[2:4], np.full(2, 9.8), "axle_rear"), msgs[4]]
    np.testing.assert_array_equal(other_axle_stamps(mixed, 0), stamps[2:4])
    assert other_axle_stamps(mixed, 1).tolist() == [stamps[0], stamps[1], stamps[4]]
    data = b"".join(mixed)
    offsets = np.cumsum([0, *map(len, mixed)])
    np.testing.assert_array_equal(other_axle_stamps_packed(data, offsets, 0), stamps[2:4])
    rogue = encode_imu(stamps, np.full(5, 9.8), "imu_link")  # another frame id: not the other axle's
    assert other_axle_stamps(rogue, 0).size == other_axle_stamps(rogue, 1).size == 0


def test_swapped_frame_ids_reject_the_crossing_by_name(
    tmp_path: Path, cfg: PipelineConfig, drive: DriveMessages
) -> None:
    """A hostile tester's bag (issue 22): the front topic's messages labelled ``axle_rear`` and the
    rear's ``axle_front`` were identified as if wired right (``ok``)."""
    bag = write_bag(tmp_path / "bag", [_relabelled(drive, "axle_rear", "axle_front")], cfg)
    ((_, est),) = identify_bag(bag, cfg)
    assert est.status == "rejected"
    assert "front-axle Imu message(s) carry frame_id 'axle_rear', the other axle's" in est.reason
    assert "rear-axle Imu message(s) carry frame_id 'axle_front'" in est.reason


def test_a_frame_id_of_its_own_is_identified(
    tmp_path: Path, cfg: PipelineConfig, drive: DriveMessages
) -> None:
    bag = write_bag(tmp_path / "bag", [_relabelled(drive, "imu_front_link", "imu_rear_link")], cfg)
    ((_, est),) = identify_bag(bag, cfg)
    assert est.status == "ok", est.reason


def test_a_swapped_drive_does_not_reject_the_next_drive_on_the_same_clock(cfg: PipelineConfig) -> None:
    """The marks are kept by clock epoch and dropped with the samples (a reviewer's case: a second
    drive with the clock restarted was rejected for the first drive's swapped frame ids)."""
    asm = cfg.assembler()
    close_x = asm.bridge_start + asm.span + asm.wheelbase + asm.post
    v = 16.0
    rel = np.round(np.arange(int((close_x + 5.0) / v * asm.fs)) / asm.fs * 1e9).astype(np.int64)
    imu = np.zeros((rel.size, 3))
    imu[:, 2] = 9.80665
    t_odom = rel[::40]
    out = []
    for swapped in (True, False, True):
        for axle in (0, 1):
            asm.add_imu(axle, rel, imu)
        if swapped:
            asm.add_other_axle_frames(1, rel)
        asm.add_odometry(t_odom, np.asarray(v * t_odom * 1e-9, dtype=np.float64), np.full(t_odom.size, v))
        out += asm.poll()
    out += asm.finish()
    flagged = ["carry frame_id 'axle_front'" in "; ".join(c.problems) for c in out]
    assert flagged == [True, False, True], [c.problems for c in out]

"""The crossing assembler fed as the identifier node feeds it (``add_serialized``, 50 ms batches):
odd but valid live streams (issue 14, items 4, 5, 7) never raise and never lose a crossing."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from vbi_core.io.assembler import AssembledCrossing, CrossingAssembler
from vbi_core.io.drive import DriveMessages
from vbi_core.io.messages import decode_imu, encode_imu
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_crossing

G = 9.806


def _batches(
    d: DriveMessages, batch_s: float = 0.05
) -> Iterator[tuple[list[bytes], list[bytes], list[bytes]]]:
    """The drive in the node's 50 ms batches (front, rear, odometry)."""
    n = round(batch_s * 8192)
    for a in range(0, d.stamps_ns.size, n):
        sel = (d.odom_index >= a) & (d.odom_index < a + n)
        yield d.front[a : a + n], d.rear[a : a + n], [d.odom[k] for k in np.flatnonzero(sel)]


def _feed(asm: CrossingAssembler, drives: list[DriveMessages]) -> list[AssembledCrossing]:
    out: list[AssembledCrossing] = []
    for d in drives:
        for front, rear, odom in _batches(d):
            asm.add_serialized(front, rear, odom)  # must not raise: the node would reset its buffers
            out += asm.poll()
    return out + asm.finish()


def _statuses(cfg: PipelineConfig, crossings: list[AssembledCrossing]) -> list[str]:
    return [identify_crossing(c, cfg).status for c in crossings]


def test_a_second_publisher_with_another_frame_id_does_not_stop_the_identification(
    cfg: PipelineConfig, drive: DriveMessages
) -> None:
    """Item 4: ``rogue`` (the same CDR size as ``axle_front``) on the front topic before the bridge;
    before the fix every batch raised and no crossing came out."""
    stamps, acc = decode_imu(drive.front[:2000])
    rogue = encode_imu(stamps[::10] + 1000, acc[::10, 2], "rogue")
    front: list[bytes] = []
    for i, m in enumerate(drive.front):
        front.append(m)
        if i < 2000 and i % 10 == 0:
            front.append(rogue[i // 10])
    crossings = _feed(
        cfg.assembler(),
        [
            DriveMessages(
                drive.stamps_ns, front, drive.rear, drive.odom_index, drive.odom, drive.midspan, 0.03
            ),
            drive,
        ],
    )
    assert _statuses(cfg, crossings) == ["ok", "ok"]


def test_frame_id_changing_length_mid_stream_is_decoded() -> None:
    a = encode_imu(np.array([0, 1]), np.array([1.0, 2.0]), "axle_front")
    b = encode_imu(np.array([2, 3]), np.array([3.0, 4.0]), "axle_front1")
    assert len(a[0]) == len(b[0])  # the same CDR size, another layout
    s, acc = decode_imu([a[0], b[0], a[1], b[1]])
    np.testing.assert_array_equal(s, [0, 2, 1, 3])
    np.testing.assert_array_equal(acc[:, 2], [1.0, 3.0, 2.0, 4.0])


def test_simulator_restarted_mid_drive_then_a_complete_drive_with_the_same_clock(
    cfg: PipelineConfig, drive: DriveMessages
) -> None:
    """Item 5: the simulator killed on the bridge and restarted (its clock from 0 again): the cut
    drive is rejected as incomplete, the complete one is identified (before: "out-of-order
    stamps; 12454 duplicate stamp(s)")."""
    cut = int(0.8 * drive.stamps_ns.size)
    keep = drive.odom_index < cut
    killed = DriveMessages(
        drive.stamps_ns[:cut],
        drive.front[:cut],
        drive.rear[:cut],
        drive.odom_index[keep],
        [m for m, k in zip(drive.odom, keep, strict=True) if k],
        drive.midspan,
        0.03,
    )
    crossings = _feed(cfg.assembler(), [killed, drive, drive])
    assert _statuses(cfg, crossings) == ["rejected", "ok", "ok"]
    assert "ended before the rear axle left the bridge" in crossings[0].problems[0]


def test_driving_on_after_the_bridge_keeps_the_buffers_flat(
    cfg: PipelineConfig, drive: DriveMessages
) -> None:
    """Item 7: x keeps increasing after the crossing (distance from the start of the drive): the
    buffers stay at a few seconds of samples (before: 0.95 M samples after 60 s)."""
    asm = cfg.assembler()
    crossings = _feed_without_finish(asm, drive)
    fs = cfg.scenario.sampling_rate
    t_end = int(drive.stamps_ns[-1])
    sc = cfg.scenario
    x_end = cfg.bridge_start + sc.bridge.span + sc.vehicle.wheelbase + sc.run_out  # where the drive ends
    held = []
    step = 0.05
    n = round(step * fs)
    for k in range(round(60.0 / step)):  # a minute of driving on at 25 m/s
        t = t_end + np.round((k * n + 1 + np.arange(n)) * 1e9 / fs).astype(np.int64)
        asm.add_imu(0, t, np.full(n, G))
        asm.add_imu(1, t, np.full(n, G))
        to = t[::82]
        asm.add_odometry(
            to, np.asarray(x_end + 25.0 * (to - t_end) * 1e-9, dtype=np.float64), np.full(to.size, 25.0)
        )
        crossings += asm.poll()
        held.append(asm.held())
    assert _statuses(cfg, crossings) == ["ok"]
    limit = 2 * (cfg.pre_roll + 2.0) * fs  # both axles' last seconds, plus odometry
    assert max(held) < limit
    assert max(held[-200:]) <= max(held[:200]) + 1000  # flat


def _feed_without_finish(asm: CrossingAssembler, d: DriveMessages) -> list[AssembledCrossing]:
    out: list[AssembledCrossing] = []
    for front, rear, odom in _batches(d):
        asm.add_serialized(front, rear, odom)
        out += asm.poll()
    return out

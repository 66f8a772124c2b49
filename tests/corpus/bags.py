"""The bad-bag corpus: each entry damages a good simulated drive in one way.

Bags are built from code (not stored binaries) so each damage is readable: ``BAD_DRIVES`` maps a
case name to a function turning a good :class:`DriveMessages` into a damaged one and the text the
rejection must contain. A corpus bag holds the damaged drive followed by an intact drive, so each
test also shows that the identification goes on after the bad crossing.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from vbi_core.io.bag_writer import BagRecorder
from vbi_core.io.drive import DriveMessages
from vbi_core.io.messages import TOPICS, decode_imu, decode_odometry, encode_imu, encode_odometry
from vbi_core.pipeline.config import PipelineConfig

G = 9.806


def _imu(d: DriveMessages, axle: int, change: Callable[[np.ndarray, np.ndarray], object]) -> DriveMessages:
    """Re-encode one axle's Imu stream after ``change(stamps, specific_force_z)`` edits it."""
    msgs = d.front if axle == 0 else d.rear
    stamps, acc = decode_imu(msgs)
    z = acc[:, 2].copy()
    change(stamps, z)
    out = encode_imu(stamps, z, "axle_front" if axle == 0 else "axle_rear")
    return dataclasses.replace(d, front=out) if axle == 0 else dataclasses.replace(d, rear=out)


def _on_bridge(d: DriveMessages, cfg: PipelineConfig) -> int:
    """Index of a sample with both axles on the bridge (front axle at mid-span + wheelbase/2)."""
    st, x, _ = decode_odometry(d.odom)
    mid = cfg.bridge_start + 0.5 * (cfg.scenario.bridge.span + cfg.scenario.vehicle.wheelbase)
    t_mid = np.interp(mid, x, st.astype(float))
    return int(np.searchsorted(d.stamps_ns, t_mid))


def nan_values(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    i = _on_bridge(d, cfg)
    return _imu(d, 0, lambda s, z: z.__setitem__(slice(i, i + 3), np.nan))


def inf_values(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    i = _on_bridge(d, cfg)
    return _imu(d, 1, lambda s, z: z.__setitem__(i, np.inf))


def absurd_values(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    i = _on_bridge(d, cfg)
    return _imu(d, 0, lambda s, z: z.__setitem__(slice(i, i + 10), 1.0e4))  # 1000 g


def dropped_samples(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    i = _on_bridge(d, cfg)
    front: list[Any] = list(d.front)
    front[i : i + 7] = [None] * 7  # never recorded
    return dataclasses.replace(d, front=front)


def duplicate_stamps(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    i = _on_bridge(d, cfg)
    front = list(d.front)
    front[i + 1] = front[i]  # the same sample twice (and the next one lost)
    return dataclasses.replace(d, front=front)


def out_of_order_stamps(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    i = _on_bridge(d, cfg)
    rear = list(d.rear)
    rear[i], rear[i + 1] = rear[i + 1], rear[i]
    return dataclasses.replace(d, rear=rear)


def misaligned_axles(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    return _imu(d, 1, lambda s, z: s.__iadd__(40_000))  # rear clock 40 µs off


def rear_stream_missing_on_the_bridge(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    i = _on_bridge(d, cfg)
    rear: list[Any] = [*d.rear[:i], *[None] * (len(d.rear) - i)]
    return dataclasses.replace(d, rear=rear)


def _odom(d: DriveMessages, change: Callable[[np.ndarray, np.ndarray], object]) -> DriveMessages:
    st, x, v = decode_odometry(d.odom)
    x = x.copy()
    change(st, x)
    return dataclasses.replace(
        d, odom=[encode_odometry(int(t), float(xx), float(vv)) for t, xx, vv in zip(st, x, v, strict=True)]
    )


def zero_speed_on_the_bridge(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    a = cfg.bridge_start + 5.0

    def stop(st: np.ndarray, x: np.ndarray) -> None:
        on = np.flatnonzero(x > a)
        x[on[0] : on[0] + 20] = x[on[0]]  # odometry stands still for 0.2 s

    return _odom(d, stop)


def negative_speed_on_the_bridge(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    a = cfg.bridge_start + 5.0

    def back(st: np.ndarray, x: np.ndarray) -> None:
        on = np.flatnonzero(x > a)
        x[on[0] : on[0] + 10] = x[on[0]] - np.linspace(0.0, 0.5, 10)  # rolls back 0.5 m in 0.1 s

    return _odom(d, back)


def ends_on_the_bridge(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    """The data stop with the rear axle still on the bridge (a crossing shorter than the bridge)."""
    i = _on_bridge(d, cfg)
    keep_odom = [k for k, j in enumerate(d.odom_index) if j < i]
    return DriveMessages(
        d.stamps_ns[:i],
        d.front[:i],
        d.rear[:i],
        d.odom_index[keep_odom],
        [d.odom[k] for k in keep_odom],
        [d.midspan[k] for k in keep_odom],
        d.true_damping,
    )


def malformed_imu_messages(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    i = _on_bridge(d, cfg)
    front = list(d.front)
    front[i] = b"\x00\x01\x00\x00" + b"\xff" * 40  # CDR header, then garbage of the wrong size
    return dataclasses.replace(d, front=front)


#: case → (damage, text the first crossing's rejection must contain)
BAD_DRIVES: dict[str, tuple[Callable[[DriveMessages, PipelineConfig], DriveMessages], str]] = {
    "nan_values": (nan_values, "3 non-finite front-axle acceleration value(s)"),
    "inf_values": (inf_values, "1 non-finite rear-axle acceleration value(s)"),
    "absurd_values": (absurd_values, "10 front-axle acceleration(s) beyond ±156.9 m/s²"),
    "dropped_samples": (dropped_samples, "7 front-axle sample(s) missing"),
    "duplicate_stamps": (duplicate_stamps, "1 duplicate stamp(s)"),
    "out_of_order_stamps": (out_of_order_stamps, "out-of-order stamps"),
    "misaligned_axles": (misaligned_axles, "axle streams do not line up"),
    "rear_stream_missing": (rear_stream_missing_on_the_bridge, "rear axle: 6635 samples, expected 11387"),
    "zero_speed": (zero_speed_on_the_bridge, "odometry does not increase (zero or negative speed)"),
    "negative_speed": (negative_speed_on_the_bridge, "odometry does not increase (zero or negative speed)"),
    "ends_on_the_bridge": (ends_on_the_bridge, "ended before the rear axle left the bridge"),
    "malformed_imu_message": (malformed_imu_messages, "1 front-axle sample(s) missing"),
}


def shifted(d: DriveMessages, offset_ns: int) -> DriveMessages:
    """The same drive ``offset_ns`` later (stamps in the messages and the bag)."""
    out = _imu(_imu(d, 0, lambda s, z: s.__iadd__(offset_ns)), 1, lambda s, z: s.__iadd__(offset_ns))

    def later(st: np.ndarray, x: np.ndarray) -> None:
        st += offset_ns

    out = _odom(out, later)
    return dataclasses.replace(out, stamps_ns=d.stamps_ns + offset_ns)


def corpus_bag(path: Path, case: str, good: DriveMessages, cfg: PipelineConfig) -> Path:
    """A bag with the damaged drive then an intact one."""
    damage, _ = BAD_DRIVES[case]
    bad = damage(good, cfg)
    end = int(good.stamps_ns[-1])
    second = shifted(good, end - int(good.stamps_ns[0]) + 1_000_000_000)
    write_bag(path, [bad, second], cfg)
    return path


def write_bag(path: Path, drives: list[DriveMessages], cfg: PipelineConfig) -> Path:
    """Like :func:`vbi_core.pipeline.write_drive_bag`, skipping messages set to None."""
    rec = BagRecorder(path, storage=cfg.storage)
    names = ("axle_front/imu", "axle_rear/imu", "odom")
    for name in names:
        rec.add_topic(cfg.topic(name), TOPICS[name])
    for d in drives:
        j = 0
        for i in range(d.stamps_ns.size):
            s = int(d.stamps_ns[i])
            for name, msgs in zip(names[:2], (d.front, d.rear), strict=True):
                if msgs[i] is not None:
                    rec.write(cfg.topic(name), s, msgs[i])
            while j < d.odom_index.size and d.odom_index[j] <= i:
                rec.write(cfg.topic("odom"), s, d.odom[j])
                j += 1
    rec.close()
    return path

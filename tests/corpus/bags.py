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
    """The same sample twice and the next one lost: the repeat is dropped, the gap rejects."""
    i = _on_bridge(d, cfg)
    front = list(d.front)
    front[i + 1] = front[i]
    return dataclasses.replace(d, front=front)


def conflicting_stamps(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    """A second front-axle message with a sample's stamp and another value."""
    i = _on_bridge(d, cfg)
    stamps, acc = decode_imu(d.front[i : i + 1])
    other = encode_imu(stamps, acc[:, 2] + 0.5, "axle_front")[0]
    front: list[Any] = list(d.front)
    front[i] = [front[i], other]
    return dataclasses.replace(d, front=front)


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


def imu_at_8250_hz(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    """The Imu (and odometry) clock runs 8250/8192 times too fast: data at 8250 Hz."""
    return _restamped(d, lambda s: np.round(s * (8192.0 / 8250.0)).astype(np.int64))


def odometry_stamps_swapped(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    """Two odometry messages on the bridge with their stamps swapped (x still increasing)."""
    st, x, v = decode_odometry(d.odom)
    i = int(np.argmax(x > cfg.bridge_start + 5.0))
    st[i], st[i + 1] = st[i + 1], st[i]
    odom = [encode_odometry(int(t), float(xx), float(vv)) for t, xx, vv in zip(st, x, v, strict=True)]
    return dataclasses.replace(d, odom=odom)


def gravity_removed(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    """z ≈ 0 at rest: the sensor driver already removed gravity (not REP 145)."""
    return _imu(_imu(d, 0, lambda s, z: z.__isub__(G)), 1, lambda s, z: z.__isub__(G))


def opposite_direction(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    """The odometry counts down (from 50 m beyond the end): the drive goes the other way."""
    return _odom(d, lambda st, x: x.__setitem__(slice(None), x[-1] + 50.0 - x))


def odometry_noise(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    """±0.2 m of uniform noise on every odometry position."""
    rng = np.random.default_rng(3)
    return _odom(d, lambda st, x: x.__iadd__(rng.uniform(-0.2, 0.2, x.size)))


def sample_dropped_on_both_axles(d: DriveMessages, cfg: PipelineConfig) -> DriveMessages:
    """The same sample lost on both axles: the axles still line up, one sample is missing."""
    i = _on_bridge(d, cfg)
    front: list[Any] = list(d.front)
    rear: list[Any] = list(d.rear)
    front[i] = rear[i] = None
    return dataclasses.replace(d, front=front, rear=rear)


#: case → (damage, text the first crossing's rejection must contain)
BAD_DRIVES: dict[str, tuple[Callable[[DriveMessages, PipelineConfig], DriveMessages], str]] = {
    "nan_values": (nan_values, "3 non-finite front-axle acceleration value(s)"),
    "inf_values": (inf_values, "1 non-finite rear-axle acceleration value(s)"),
    "absurd_values": (absurd_values, "10 front-axle acceleration(s) beyond ±156.9 m/s²"),
    "dropped_samples": (dropped_samples, "7 front-axle sample(s) missing"),
    "duplicate_stamps": (duplicate_stamps, "1 front-axle sample(s) missing in 1 gap(s)"),
    "conflicting_stamps": (conflicting_stamps, "1 front-axle Imu stamp(s) repeated with different values"),
    "misaligned_axles": (misaligned_axles, "axle streams do not line up"),
    "rear_stream_missing": (rear_stream_missing_on_the_bridge, "rear axle: 6635 samples, expected 12370"),
    "zero_speed": (zero_speed_on_the_bridge, "odometry x stands still at 19 step(s) (zero speed)"),
    "negative_speed": (negative_speed_on_the_bridge, "odometry x goes backwards by 0.5 m (negative speed)"),
    "ends_on_the_bridge": (ends_on_the_bridge, "ended before the rear axle left the bridge"),
    "malformed_imu_message": (malformed_imu_messages, "1 front-axle sample(s) missing"),
    # issue 14
    "imu_faster_than_configured": (
        imu_at_8250_hz,
        "front-axle Imu stamps show 8250 Hz but sampling_rate is 8192 Hz",
    ),
    "odometry_stamps_swapped": (
        odometry_stamps_swapped,  # in stamp order x goes back one step
        "odometry x goes backwards by",
    ),
    "gravity_removed": (gravity_removed, "gravity already removed?"),
    "opposite_direction": (opposite_direction, "a drive in the opposite direction?"),
    "odometry_noise": (odometry_noise, "odometry x is noisy: it goes backwards at"),
    "sample_dropped_on_both_axles": (
        sample_dropped_on_both_axles,
        "1 front-axle sample(s) missing in 1 gap(s)",
    ),
}


def _restamped(d: DriveMessages, stamps: Callable[[np.ndarray], np.ndarray]) -> DriveMessages:
    """The drive with every stamp (messages and log times) mapped by ``stamps``."""
    out = _imu(
        _imu(d, 0, lambda s, z: s.__setitem__(slice(None), stamps(s))),
        1,
        lambda s, z: s.__setitem__(slice(None), stamps(s)),
    )
    out = _odom(out, lambda st, x: st.__setitem__(slice(None), stamps(st)))
    return dataclasses.replace(out, stamps_ns=stamps(d.stamps_ns))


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
                at: Any = msgs[i]  # a message, None (never recorded) or a list (several publishers)
                for m in at if isinstance(at, list) else [at]:
                    if m is not None:
                        rec.write(cfg.topic(name), s, m)
            while j < d.odom_index.size and d.odom_index[j] <= i:
                rec.write(cfg.topic("odom"), s, d.odom[j])
                j += 1
    rec.close()
    return path


# ------------------------------------------------------------------ odd but valid data (issue 14)
def inverted_sensors(d: DriveMessages, cfg: PipelineConfig) -> list[DriveMessages]:
    """Both sensors mounted upside down: z ≈ −g at rest."""
    return [_imu(_imu(d, 0, lambda s, z: z.__imul__(-1.0)), 1, lambda s, z: z.__imul__(-1.0))]


def inverted_front_sensor(d: DriveMessages, cfg: PipelineConfig) -> list[DriveMessages]:
    """The front sensor alone upside down. A sign correction left out (``z − g`` for ``−z − g``)
    shows here only: 10 % ``low_confidence`` on the corpus drive, where inverting both axles
    still gave 3.0 % ``ok`` (issue 22)."""
    return [_imu(d, 0, lambda s, z: z.__imul__(-1.0))]


def data_in_g(d: DriveMessages, cfg: PipelineConfig) -> list[DriveMessages]:
    """Specific force written in g instead of m/s² (z ≈ 1 at rest)."""
    return [_imu(_imu(d, 0, lambda s, z: z.__itruediv__(G)), 1, lambda s, z: z.__itruediv__(G))]


def frame_id_changes_length(d: DriveMessages, cfg: PipelineConfig) -> list[DriveMessages]:
    """The front frame id becomes ``axle_front1`` on the bridge: another length, the same CDR size."""
    i = _on_bridge(d, cfg)
    stamps, acc = decode_imu(d.front[i:])
    return [dataclasses.replace(d, front=[*d.front[:i], *encode_imu(stamps, acc[:, 2], "axle_front1")])]


def rogue_publisher_before_the_bridge(d: DriveMessages, cfg: PipelineConfig) -> list[DriveMessages]:
    """A second publisher (frame id ``rogue``, same CDR size) on the front topic in the approach."""
    stamps, acc = decode_imu(d.front[:2000:10])
    rogue = encode_imu(stamps + 1000, acc[:, 2], "rogue")
    front: list[Any] = list(d.front)
    for k, m in enumerate(rogue):  # interleaved with the real messages (written at the same log time)
        front[10 * k] = [front[10 * k], m]
    return [dataclasses.replace(d, front=front)]


def same_clock_twice(d: DriveMessages, cfg: PipelineConfig) -> list[DriveMessages]:
    """A second drive with the same clock (the simulator restarted while recording): the header
    stamps start again from 0, the bag's log times go on."""
    later = dataclasses.replace(d, stamps_ns=d.stamps_ns + int(d.stamps_ns[-1]) + 1_000_000_000)
    return [d, later]


def stop_before_the_entrance(d: DriveMessages, cfg: PipelineConfig) -> list[DriveMessages]:
    """A 3 s stop 0.4 s of driving before the entrance (the analysed window is intact)."""
    st, x, v = decode_odometry(d.odom)
    j = int(np.argmax(x >= cfg.bridge_start - 0.4 * cfg.scenario.speed))  # odometry index of the stop
    i = int(d.odom_index[j])  # sample index
    fs = cfg.scenario.sampling_rate
    n_stop = round(3.0 * fs)
    pause_ns = round(n_stop * 1e9 / fs)
    _, a_f = decode_imu(d.front)
    _, a_r = decode_imu(d.rear)
    stamps = np.r_[
        d.stamps_ns[:i],
        d.stamps_ns[i] + np.round(np.arange(n_stop) * 1e9 / fs).astype(np.int64),
        d.stamps_ns[i:] + pause_ns,
    ]
    zf = np.r_[a_f[:i, 2], np.full(n_stop, G), a_f[i:, 2]]
    zr = np.r_[a_r[:i, 2], np.full(n_stop, G), a_r[i:, 2]]
    stop_idx = np.arange(i, i + n_stop, round(fs / 100))
    odom_index = np.r_[d.odom_index[:j], stop_idx, d.odom_index[j:] + n_stop]
    odom_st = np.r_[st[:j], stamps[stop_idx], st[j:] + pause_ns]
    odom_x = np.r_[x[:j], np.full(stop_idx.size, x[j]), x[j:]]
    odom_v = np.r_[v[:j], np.zeros(stop_idx.size), v[j:]]
    odom = [
        encode_odometry(int(t), float(xx), float(vv))
        for t, xx, vv in zip(odom_st, odom_x, odom_v, strict=True)
    ]
    mid = d.midspan[:1] * odom_index.size
    return [
        DriveMessages(
            stamps,
            encode_imu(stamps, zf, "axle_front"),
            encode_imu(stamps, zr, "axle_rear"),
            odom_index,
            odom,
            mid,
            d.true_damping,
        )
    ]


def centimetre_odometry_noise(d: DriveMessages, cfg: PipelineConfig) -> list[DriveMessages]:
    """N(0, 1 cm) on every odometry position (100 Hz, still increasing): smoothed by the assembler;
    interpolated as it came it gave 2.50 % for 3 % (low_confidence)."""
    rng = np.random.default_rng(3)
    return [_odom(d, lambda st, x: x.__iadd__(rng.normal(0.0, 0.01, x.size)))]


def out_of_order_stamps(d: DriveMessages, cfg: PipelineConfig) -> list[DriveMessages]:
    """Two rear-axle samples recorded in the wrong order, their stamps intact: sorted."""
    i = _on_bridge(d, cfg)
    rear = list(d.rear)
    rear[i], rear[i + 1] = rear[i + 1], rear[i]
    return [dataclasses.replace(d, rear=rear)]


def messages_recorded_twice(d: DriveMessages, cfg: PipelineConfig) -> list[DriveMessages]:
    """Ten front-axle samples on the bridge and one odometry message each recorded twice (the
    same stamp and value): the repeats are dropped."""
    i = _on_bridge(d, cfg)
    front: list[Any] = list(d.front)
    for k in range(i, i + 10):
        front[k] = [front[k], front[k]]
    j = int(np.searchsorted(d.odom_index, i))
    odom = [*d.odom[: j + 1], d.odom[j], *d.odom[j + 1 :]]
    index = np.r_[d.odom_index[: j + 1], d.odom_index[j], d.odom_index[j + 1 :]]
    return [dataclasses.replace(d, front=front, odom=odom, odom_index=index)]


#: case → (the drives to record, text the first estimate's reason must contain); each crossing
#: must be identified (``ok``, ξ = 3 %), and an intact drive follows
ODD_DRIVES: dict[str, tuple[Callable[[DriveMessages, PipelineConfig], list[DriveMessages]], str]] = {
    "inverted_sensors": (inverted_sensors, "(−g: sensor upside down?); its sign was corrected"),
    "inverted_front_sensor": (
        inverted_front_sensor,
        "front-axle Imu z averages -9.",  # the note of inverted_sensors (≈ −g), for the front only
    ),
    "data_in_g": (data_in_g, "(data in g, not m/s²?); converted to m/s² with g = 9.806"),
    "frame_id_changes_length": (frame_id_changes_length, ""),
    "rogue_publisher_before_the_bridge": (rogue_publisher_before_the_bridge, ""),
    "same_clock_twice": (same_clock_twice, ""),
    "stop_before_the_entrance": (stop_before_the_entrance, ""),
    "centimetre_odometry_noise": (centimetre_odometry_noise, ""),
    "out_of_order_stamps": (out_of_order_stamps, "2 rear-axle Imu message(s) arrived out of stamp order"),
    "messages_recorded_twice": (
        messages_recorded_twice,
        "10 front-axle Imu message(s) repeated (same stamp and value): dropped",
    ),
}


def odd_bag(path: Path, case: str, good: DriveMessages, cfg: PipelineConfig) -> tuple[Path, int]:
    """A bag with the odd drive(s) then an intact one; returns it and the number of crossings."""
    drives = ODD_DRIVES[case][0](good, cfg)
    end = max(int(d.stamps_ns[-1]) for d in drives)
    second = shifted(good, end - int(good.stamps_ns[0]) + 1_000_000_000)
    # the intact drive is recorded after the others (log times), its clock going on
    write_bag(path, [*drives, second], cfg)
    return path, len(drives) + 1

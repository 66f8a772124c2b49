"""Batched publish and take (vbi_ros.batch, the C extension _vbi_batch) against rclpy's
per-message path: the same messages, bytes and order both ways; the packed decode."""

from __future__ import annotations

import itertools
import time
from typing import Any

import numpy as np
import pytest

from vbi_core.errors import DataError
from vbi_core.io.messages import (
    decode_imu,
    decode_imu_lenient,
    encode_imu,
    encode_imu_rows,
)
from vbi_core.io.packed import decode_imu_packed, decode_imu_packed_lenient

EPOCH_NS = 1_800_000_000_123_456_789  # a vehicle clock's stamps


def _rows(n: int, frame: str, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    stamps = EPOCH_NS + np.arange(n, dtype=np.int64) * 122_070
    z = 9.81 + rng.normal(scale=0.3, size=n)
    return stamps, z, encode_imu_rows(stamps, z, frame, variance=1e-4)


def test_the_packed_decode_of_a_stream_equals_the_per_message_decode() -> None:
    stamps, z, rows = _rows(500, "axle_front", seed=1)
    offsets = np.arange(501, dtype=np.int64) * rows.shape[1]
    s, a = decode_imu_packed(rows.tobytes(), offsets)
    s1, a1 = decode_imu([r.tobytes() for r in rows])
    np.testing.assert_array_equal(s, stamps)
    np.testing.assert_array_equal(a[:, 2], z)  # bit for bit: the doubles are copied
    np.testing.assert_array_equal(s, s1)
    np.testing.assert_array_equal(a, a1)
    assert [r.tobytes() for r in rows] == encode_imu(stamps, z, "axle_front", variance=1e-4)


def test_a_packed_batch_of_mixed_frames_and_a_malformed_message_decodes_as_the_list_does() -> None:
    _, _, front = _rows(4, "axle_front", seed=2)
    _, _, other = _rows(3, "imu_link_long_name", seed=3)
    msgs = [front[0].tobytes(), other[0].tobytes(), b"\x00\x01\x00\x00garbage", front[1].tobytes()]
    msgs += [other[1].tobytes(), front[2].tobytes()]
    offsets = np.zeros(len(msgs) + 1, dtype=np.int64)
    np.cumsum([len(m) for m in msgs], out=offsets[1:])
    data = b"".join(msgs)
    with pytest.raises(DataError, match="Imu"):
        decode_imu_packed(data, offsets)
    s, a, bad = decode_imu_packed_lenient(data, offsets)
    s1, a1, bad1 = decode_imu_lenient(msgs)
    assert bad == bad1 == 1
    np.testing.assert_array_equal(s, s1)
    np.testing.assert_array_equal(a, a1)
    assert s.size == 5


def _spin_until(executor: Any, done: Any, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if done():
            return True
        executor.spin_once(timeout_sec=0.02)
    return bool(done())


def test_batches_published_and_taken_both_ways_arrive_whole_in_order_and_alike(context: Any) -> None:
    """A C-published and an rclpy-published stream, each taken by a C and an rclpy subscription:
    all four receive exactly the messages sent, byte for byte, in order."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import Imu

    from vbi_ros.batch import BatchPublisher, BatchSubscription
    from vbi_ros.qos import SENSOR_QOS

    n = 3000
    stamps, _, rows = _rows(n, "axle_front", seed=4)
    data = rows.reshape(-1)
    offsets = np.arange(n + 1, dtype=np.int64) * rows.shape[1]
    pub_node = Node("batch_pub", context=context)
    sub_node = Node("batch_sub", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(pub_node)
    executor.add_node(sub_node)
    subs: dict[tuple[str, bool], BatchSubscription] = {}
    try:
        pubs = {
            way: BatchPublisher(pub_node, Imu, f"/t/{way}", SENSOR_QOS, batched=way == "c") for way in "cp"
        }
        assert pubs["c"].batched
        assert not pubs["p"].batched
        for way in "cp":
            for batched in (True, False):
                subs[way, batched] = BatchSubscription(
                    sub_node, Imu, f"/t/{way}", SENSOR_QOS, batched=batched
                )
        assert _spin_until(
            executor, lambda: all(p.publisher.get_subscription_count() == 2 for p in pubs.values()), 10.0
        )
        for pub in pubs.values():
            for k in range(0, n, 700):  # batches of 700 and a last of 100
                assert pub.publish(data, offsets[k : min(n, k + 700) + 1]) == min(700, n - k)
        got: dict[tuple[str, bool], list[tuple[bytes, np.ndarray]]] = {key: [] for key in subs}
        counts = dict.fromkeys(subs, 0)

        def take_all() -> bool:
            for key, sub in subs.items():
                d, off = sub.take()
                if off.size > 1:
                    got[key].append((d, off))
                    counts[key] += off.size - 1
            return all(c >= n for c in counts.values())

        assert _spin_until(executor, take_all, 20.0), counts
        for key, batches in got.items():
            msgs = [bytes(d[a:b]) for d, off in batches for a, b in itertools.pairwise(off)]
            assert msgs == [r.tobytes() for r in rows], key
            s = np.concatenate([decode_imu_packed(d, off)[0] for d, off in batches])
            np.testing.assert_array_equal(s, stamps)
        assert subs["c", True].take()[1].tolist() == [0]  # nothing more: an empty batch
    finally:
        for sub in subs.values():
            sub.destroy()
        executor.shutdown()
        pub_node.destroy_node()
        sub_node.destroy_node()


def test_a_batched_publish_refuses_offsets_outside_its_data(context: Any) -> None:
    from rclpy.node import Node
    from sensor_msgs.msg import Imu

    from vbi_ros.batch import BatchPublisher
    from vbi_ros.qos import SENSOR_QOS

    node = Node("batch_bad", context=context)
    try:
        pub = BatchPublisher(node, Imu, "/t/bad", SENSOR_QOS, batched=True)
        with pytest.raises(ValueError, match="outside"):
            pub.publish(b"\x00" * 10, np.array([0, 11], dtype=np.int64))
        with pytest.raises(ValueError, match="decrease"):
            pub.publish(b"\x00" * 10, np.array([0, 6, 4], dtype=np.int64))
    finally:
        node.destroy_node()


def test_without_the_extension_the_nodes_fall_back_to_rclpy_with_one_warning(
    monkeypatch: pytest.MonkeyPatch, capfd: pytest.CaptureFixture[str]
) -> None:
    import sys

    from vbi_ros import batch

    monkeypatch.setitem(sys.modules, "_vbi_batch", None)  # import fails: as if never built
    monkeypatch.delenv(batch.ENV, raising=False)
    monkeypatch.setattr(batch, "_loaded", [])
    assert batch.extension() is None
    assert batch.extension() is None
    err = capfd.readouterr().err
    assert err.count("_vbi_batch is missing") == 1
    assert "per-message path" in err
    from vbi_core.errors import ConfigError

    with pytest.raises(ConfigError, match="bootstrap"):
        batch._choose(True)


def test_vbi_batch_python_forces_the_fallback(monkeypatch: pytest.MonkeyPatch) -> None:
    from vbi_ros import batch

    monkeypatch.setenv(batch.ENV, "python")
    monkeypatch.setattr(batch, "_loaded", [])
    assert batch.extension() is None
    monkeypatch.delenv(batch.ENV)
    monkeypatch.setattr(batch, "_loaded", [])
    assert batch.extension() is not None, "the C extension _vbi_batch is not built (scripts/bootstrap.sh)"


def _write_bag(path: Any, packed: bool, compression: str) -> list[tuple[str, int, bytes]]:
    """Two Imu streams in batches of 400 and odometry between them, per message or packed;
    returns what was written (topic, log time, message) in the order written."""
    from vbi_core.io.bag_writer import BagRecorder
    from vbi_core.io.messages import encode_odometry

    n = 4000
    stamps, _, front = _rows(n, "axle_front", seed=5)
    _, _, rear = _rows(n, "axle_rear", seed=6)
    topics = {"/vbi/axle_front/imu": front, "/vbi/axle_rear/imu": rear}
    written = []
    with BagRecorder(path, compression=compression) as rec:
        for topic in topics:
            rec.add_topic(topic, "sensor_msgs/msg/Imu")
        rec.add_topic("/vbi/odom", "nav_msgs/msg/Odometry")
        for k in range(0, n, 400):
            t = int(stamps[k]) + 17
            for topic, rows in topics.items():
                batch = rows[k : k + 400]
                if packed:
                    offsets = np.arange(batch.shape[0] + 1, dtype=np.int64) * batch.shape[1]
                    rec.write_packed(topic, t, batch.tobytes(), offsets)
                else:
                    for row in batch:
                        rec.write(topic, t, row.tobytes())
                written += [(topic, t, row.tobytes()) for row in batch]
            odom = encode_odometry(t, 0.01 * k, 20.0)
            rec.write("/vbi/odom", t, odom)
            written.append(("/vbi/odom", t, odom))
    return written


@pytest.mark.parametrize("compression", ["none", "zstd", "lz4"])
def test_a_bag_written_by_batches_reads_back_as_one_written_per_message(
    tmp_path: Any, compression: str
) -> None:
    from rosbags.highlevel import AnyReader

    from vbi_core.io.messages import typestore

    got = {}
    for packed in (False, True):
        written = _write_bag(tmp_path / f"bag{packed}", packed, compression)
        with AnyReader([tmp_path / f"bag{packed}"], default_typestore=typestore()) as reader:
            got[packed] = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
            counts = {c.topic: c.msgcount for c in reader.connections}
        assert sorted(got[packed]) == sorted(written)
        assert counts == {"/vbi/axle_front/imu": 4000, "/vbi/axle_rear/imu": 4000, "/vbi/odom": 10}
    assert got[True] == got[False]  # the same order too (by log time, then as written)


def test_a_bag_written_by_batches_and_cut_short_salvages_to_its_last_complete_chunk(tmp_path: Any) -> None:
    from vbi_core.io.mcap_salvage import McapSalvage

    written = _write_bag(tmp_path / "bag", True, "zstd")
    mcap = tmp_path / "bag" / "bag.mcap"
    data = mcap.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])  # a recorder killed mid-file
    salvaged = [(topic, t, bytes(d)) for topic, _, t, d in McapSalvage(cut).messages()]
    assert 0 < len(salvaged) < len(written)
    kept = set(salvaged)
    assert sorted(salvaged) == sorted(w for w in written if w in kept)
    per_topic = {t: [w for w in salvaged if w[0] == t] for t in ("/vbi/axle_front/imu", "/vbi/axle_rear/imu")}
    for topic, msgs in per_topic.items():  # a prefix of each stream: nothing skipped before the cut
        assert msgs == [w for w in written if w[0] == topic][: len(msgs)]


def test_the_demo_reports_the_real_time_factor_the_simulator_achieved() -> None:
    from vbi_bringup.demo import achieved

    line = achieved([(3.0, 3.1), (3.1, 3.0)], 1.0)  # 6.1 s of data in 6.1 s
    assert line.startswith("real-time factor achieved: 1.000 (6.10 s of data in 6.10 s; asked 1")
    assert "+0.0 % of the asked pace" in line
    assert "-50.0 %" in achieved([(2.0, 2.0)], 2.0)
    assert "nothing published" in achieved([], 1.0)

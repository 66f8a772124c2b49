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

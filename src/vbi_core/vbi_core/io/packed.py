"""Packed batches of serialised messages: the messages one after the other in one bytes-like
``data`` and ``n + 1`` byte offsets (``int64``), message ``i`` being
``data[offsets[i]:offsets[i + 1]]`` (what the ROS side's batched take returns), decoded
vectorised without splitting them when they are one stream's (all of one size)."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import DataError
from .messages import AXLE_FRAMES, _check_finite, _decode_imu_rows, decode_imu, decode_imu_lenient

__all__ = [
    "decode_imu_packed",
    "decode_imu_packed_lenient",
    "header_stamps_ns",
    "other_axle_stamps",
    "other_axle_stamps_packed",
    "split_packed",
]


def split_packed(data: bytes | memoryview, offsets: NDArray[np.int64]) -> list[memoryview]:
    """The messages of a packed batch: ``data[offsets[i]:offsets[i + 1]]`` for each ``i``."""
    view = memoryview(data)
    bounds = np.asarray(offsets, dtype=np.int64).tolist()
    return [view[a:b] for a, b in itertools.pairwise(bounds)]


def decode_imu_packed(
    data: bytes | memoryview, offsets: NDArray[np.int64], *, check_finite: bool = True
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """:func:`decode_imu` of a packed batch: the messages ``data[offsets[i]:offsets[i + 1]]``
    (``offsets``: n + 1 byte offsets, as a batched take returns them). Messages of one size,
    one after the other (one stream), are decoded in place without splitting them."""
    off = np.asarray(offsets, dtype=np.int64)
    n = off.size - 1
    if n < 0:
        raise DataError("offsets of a packed batch hold n + 1 values (got none)")
    sizes = np.diff(off)
    if n > 0 and off[0] == 0 and off[-1] == len(data) and np.all(sizes == sizes[0]) and sizes[0] > 0:
        raw = np.frombuffer(data, dtype=np.uint8).reshape(n, int(sizes[0]))
        stamps, acc = np.empty(n, dtype=np.int64), np.empty((n, 3))
        _decode_imu_rows(raw, stamps, acc)
        _check_finite(acc, check_finite)
        return stamps, acc
    return decode_imu(split_packed(data, off), check_finite=check_finite)


def decode_imu_packed_lenient(
    data: bytes | memoryview, offsets: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.float64], int]:
    """:func:`decode_imu_lenient` of a packed batch (see :func:`decode_imu_packed`)."""
    try:
        s, a = decode_imu_packed(data, offsets, check_finite=False)
        return s, a, 0
    except DataError:
        return decode_imu_lenient(split_packed(data, offsets))


def header_stamps_ns(data: bytes | memoryview, offsets: NDArray[np.int64]) -> NDArray[np.int64]:
    """Stamps [ns] of the packed messages (CDR little endian) whose first field is a
    ``builtin_interfaces/Time`` or a ``std_msgs/Header``: :func:`~vbi_core.io.messages.header_stamp_ns`
    of each, vectorised."""
    off = np.asarray(offsets, dtype=np.int64)[:-1]
    if off.size == 0:
        return np.empty(0, dtype=np.int64)
    if np.any(np.diff(np.append(off, len(data))) < 12):
        raise DataError("a packed message shorter than a CDR header stamp (12 bytes)")
    return _stamps_at(np.frombuffer(data, dtype=np.uint8), off)


def other_axle_stamps_packed(
    data: bytes | memoryview, offsets: NDArray[np.int64], axle: int
) -> NDArray[np.int64]:
    """Header stamps [ns] of the packed Imu messages (CDR little endian) of axle ``axle``'s
    topic that carry the other axle's frame id (:data:`~vbi_core.io.messages.AXLE_FRAMES`, SPEC
    §4): the other sensor's data on this topic. Vectorised over messages of any sizes."""
    other = np.frombuffer(AXLE_FRAMES[1 - axle].encode(), dtype=np.uint8)
    off = np.asarray(offsets, dtype=np.int64)
    starts = off[:-1][np.diff(off) >= 16 + other.size]  # long enough to hold that frame id
    raw = np.frombuffer(data, dtype=np.uint8)
    length = np.ascontiguousarray(raw[starts[:, None] + np.arange(12, 16)]).view("<u4")[:, 0]
    text = raw[starts[:, None] + np.arange(16, 16 + other.size)]
    return _stamps_at(raw, starts[(length == other.size + 1) & np.all(text == other, axis=1)])


def other_axle_stamps(messages: Sequence[bytes | memoryview], axle: int) -> NDArray[np.int64]:
    """:func:`other_axle_stamps_packed` of a list of serialised Imu messages."""
    offsets = np.cumsum([0, *map(len, messages)], dtype=np.int64)
    return other_axle_stamps_packed(b"".join(messages), offsets, axle)


def _stamps_at(raw: NDArray[np.uint8], starts: NDArray[np.int64]) -> NDArray[np.int64]:
    """The header stamps [ns] of the CDR messages starting at byte ``starts`` of ``raw``."""
    head = raw[starts[:, None] + np.arange(4, 12)]
    sec = np.ascontiguousarray(head[:, :4]).view("<i4")[:, 0].astype(np.int64)
    nsec = np.ascontiguousarray(head[:, 4:]).view("<u4")[:, 0].astype(np.int64)
    return np.asarray(sec * 1_000_000_000 + nsec, dtype=np.int64)

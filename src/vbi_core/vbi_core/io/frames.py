"""The topic contract's Imu frame ids (SPEC §4: ``axle_front`` on the front axle's topic,
``axle_rear`` on the rear's), and which messages of a stream carry the other axle's: its sensor
wired to this topic (the crossing is then rejected, :class:`~.assembler.CrossingAssembler`).
Read from the serialised messages' headers (CDR little endian) without decoding them."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ["AXLE_FRAMES", "other_axle_rows", "other_axle_stamps", "other_axle_stamps_packed"]

#: The Imu frame ids, front (axle 1) then rear (axle 2).
AXLE_FRAMES = ("axle_front", "axle_rear")


def other_axle_rows(raw: NDArray[np.uint8], axle: int) -> NDArray[np.bool_]:
    """Which Imu messages of one size (the rows of ``raw``, CDR little endian) carry the other
    axle's frame id (:data:`AXLE_FRAMES`): on axle ``axle``'s topic, the other sensor's data."""
    other = AXLE_FRAMES[1 - axle].encode()
    n = len(other)
    if raw.shape[1] < 16 + n:
        return np.zeros(raw.shape[0], dtype=bool)
    length = raw[:, 12:16].copy().view("<u4")[:, 0]
    return np.asarray(
        (length == n + 1) & np.all(raw[:, 16 : 16 + n] == np.frombuffer(other, np.uint8), axis=1)
    )


def other_axle_stamps(messages: Sequence[bytes | memoryview], axle: int) -> NDArray[np.int64]:
    """The header stamps [ns] of the Imu messages that carry the other axle's frame id
    (:func:`other_axle_rows`)."""
    out: list[NDArray[np.int64]] = []
    by_len: dict[int, list[int]] = {}
    for i, m in enumerate(messages):
        by_len.setdefault(len(m), []).append(i)
    for size, idx in by_len.items():
        raw = np.frombuffer(b"".join(bytes(messages[i]) for i in idx), dtype=np.uint8).reshape(len(idx), size)
        out.append(_row_stamps(raw[other_axle_rows(raw, axle)]))
    return np.concatenate(out) if out else np.empty(0, dtype=np.int64)


def _row_stamps(raw: NDArray[np.uint8]) -> NDArray[np.int64]:
    """The header stamps [ns] of CDR messages of one size (the rows of ``raw``)."""
    if raw.shape[0] == 0 or raw.shape[1] < 12:
        return np.empty(0, dtype=np.int64)
    sec = raw[:, 4:8].copy().view("<i4")[:, 0].astype(np.int64)
    nsec = raw[:, 8:12].copy().view("<u4")[:, 0].astype(np.int64)
    return np.asarray(sec * 1_000_000_000 + nsec, dtype=np.int64)


def other_axle_stamps_packed(
    data: bytes | memoryview, offsets: NDArray[np.int64], axle: int
) -> NDArray[np.int64]:
    """:func:`other_axle_stamps` of a packed batch (vectorised when its
    messages are one stream's, all of one size)."""
    off = np.asarray(offsets, dtype=np.int64)
    n = off.size - 1
    sizes = np.diff(off)
    if n > 0 and off[0] == 0 and off[-1] == len(data) and np.all(sizes == sizes[0]) and sizes[0] > 0:
        raw = np.frombuffer(data, dtype=np.uint8).reshape(n, int(sizes[0]))
        return _row_stamps(raw[other_axle_rows(raw, axle)])
    view = memoryview(data)
    return other_axle_stamps([view[a:b] for a, b in itertools.pairwise(off.tolist())], axle)

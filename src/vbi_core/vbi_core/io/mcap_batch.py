"""Many messages of one channel into rosbags' MCAP writer at once, without a Python call per
message.

An MCAP message record (https://mcap.dev/spec) is ``opcode 0x05, length (u64), channel id (u16),
sequence (u32), log time (u64), publish time (u64), data``; a chunk holds records and, after it,
one message index per channel (``log time, offset in the chunk`` per message). For a packed
batch whose messages have one size (an Imu stream) the records are built as the rows of one
array and written at once, and the chunk's message index is written from arrays when the chunk
closes (:func:`close_chunk`, which replaces the writer's own per-message loop). The file is the
one rosbags writes message by message: rosbags, the ``mcap`` library and
:class:`~vbi_core.io.mcap_salvage.McapSalvage` read it alike.
"""

from __future__ import annotations

import types
from collections import defaultdict
from io import BytesIO
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rosbags.rosbag2.storage_mcap import McapWriter, PendingChunk, write_record, write_string, write_uint32

__all__ = ["CHUNK_BYTES", "close_chunk", "install", "write_packed"]

#: A chunk is closed once it holds more than this [bytes] (rosbags' own threshold).
CHUNK_BYTES = 2**20
_HEADER = 1 + 8 + 2 + 4 + 8 + 8  # opcode, record length, channel, sequence, log and publish time


def install(storage: McapWriter) -> None:
    """Let ``storage`` (an open rosbags MCAP writer) close its chunks with :func:`close_chunk`,
    which takes the message indexes :func:`write_packed` keeps as arrays."""
    storage.close_chunk = types.MethodType(close_chunk, storage)  # type: ignore[method-assign]


def write_packed(
    storage: McapWriter,
    connection: Any,
    log_times_ns: NDArray[np.int64],
    data: bytes | memoryview,
    offsets: NDArray[np.int64],
) -> None:
    """Append the messages ``data[offsets[i]:offsets[i + 1]]``, logged at ``log_times_ns[i]``
    [ns], to ``storage``'s open chunk (closing it past :data:`CHUNK_BYTES`). Messages of one size
    are written as one block; others one by one through ``storage.write``."""
    off = np.asarray(offsets, dtype=np.int64)
    times = np.asarray(log_times_ns, dtype=np.int64)
    n = off.size - 1
    if n <= 0:
        return
    sizes = np.diff(off)
    if not (off[0] == 0 and off[-1] == len(data) and np.all(sizes == sizes[0])):
        view = memoryview(data)
        for t, a, b in zip(times.tolist(), off[:-1].tolist(), off[1:].tolist(), strict=True):
            storage.write(connection, t, view[a:b])
        return
    size = int(sizes[0])
    rec = np.empty((n, _HEADER + size), dtype=np.uint8)
    rec[:, 0] = 0x05
    rec[:, 1:9] = np.full(n, _HEADER - 9 + size, dtype="<u8").view(np.uint8).reshape(n, 8)
    rec[:, 9:11] = np.full(n, connection.id, dtype="<u2").view(np.uint8).reshape(n, 2)
    rec[:, 11:15] = 0
    stamp = times.astype("<u8").view(np.uint8).reshape(n, 8)
    rec[:, 15:23] = stamp
    rec[:, 23:31] = stamp
    rec[:, 31:] = np.frombuffer(data, dtype=np.uint8).reshape(n, size)
    chunk = storage.chunk
    start = chunk.bio.tell()
    chunk.bio.write(rec.data)
    lo, hi = int(times.min()), int(times.max())
    storage.message_start_time = min(lo, storage.message_start_time)
    storage.message_end_time = max(hi, storage.message_end_time)
    storage.channel_stats[connection.id] += n
    chunk.message_start_time = min(lo, chunk.message_start_time)
    chunk.message_end_time = max(hi, chunk.message_end_time)
    index = np.empty((n, 2), dtype="<u8")
    index[:, 0] = times
    index[:, 1] = start + np.arange(n, dtype=np.int64) * (_HEADER + size)
    chunk.msgs[connection.id].append(index)  # type: ignore[arg-type]
    if chunk.bio.tell() > CHUNK_BYTES:
        storage.close_chunk()


def _index_entries(msgs: list[Any]) -> NDArray[np.uint64]:
    """A channel's message index entries (log time, offset) of a chunk, (n, 2) little-endian
    uint64: the arrays of :func:`write_packed` and the ``(time, offset)`` tuples of
    ``McapWriter.write``, in the order written."""
    parts = []
    singles: list[tuple[int, int]] = []
    for m in msgs:
        if isinstance(m, np.ndarray):
            if singles:
                parts.append(np.array(singles, dtype="<u8"))
                singles = []
            parts.append(m)
        else:
            singles.append(m)
    if singles:
        parts.append(np.array(singles, dtype="<u8"))
    return np.concatenate(parts).astype("<u8") if parts else np.empty((0, 2), dtype="<u8")


def close_chunk(self: McapWriter) -> None:
    """``McapWriter.close_chunk`` with the message indexes written from arrays (the records and
    the summary's chunk index exactly as rosbags writes them)."""
    rec = BytesIO()
    rec.write(np.array([self.chunk.message_start_time, self.chunk.message_end_time], dtype="<u8").tobytes())
    rec.write(np.array([self.chunk.bio.tell()], dtype="<u8").tobytes())
    write_uint32(rec, 0)
    compressed = self.compressor(self.chunk.bio.getvalue())
    write_string(rec, self.compression)
    rec.write(np.array([len(compressed)], dtype="<u8").tobytes())
    rec.write(compressed)
    chunk_start = self.bio.tell()
    write_record(self.bio, 0x06, rec)
    chunk_end = self.bio.tell()
    offsets: list[tuple[int, int]] = []
    for cid, msgs in self.chunk.msgs.items():
        offsets.append((cid, self.bio.tell()))
        entries = _index_entries(msgs)
        rec = BytesIO()
        rec.write(np.array([cid], dtype="<u2").tobytes())
        write_uint32(rec, entries.shape[0] * 16)
        rec.write(entries.tobytes())
        write_record(self.bio, 0x07, rec)
    rec = BytesIO()
    header = [
        self.chunk.message_start_time,
        self.chunk.message_end_time,
        chunk_start,
        chunk_end - chunk_start,
    ]
    rec.write(np.array(header, dtype="<u8").tobytes())
    write_uint32(rec, len(offsets) * 10)
    for cid, offset in offsets:
        rec.write(np.array([cid], dtype="<u2").tobytes())
        rec.write(np.array([offset], dtype="<u8").tobytes())
    rec.write(np.array([self.bio.tell() - chunk_end], dtype="<u8").tobytes())
    write_string(rec, self.compression)
    rec.write(np.array([len(compressed), self.chunk.bio.tell()], dtype="<u8").tobytes())
    self.chunks.append(rec)
    self.chunk = PendingChunk(2**63 - 1, 0, BytesIO(), defaultdict(list))

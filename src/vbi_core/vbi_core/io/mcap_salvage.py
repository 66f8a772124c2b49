"""Read what a truncated MCAP file holds (a recorder killed before it closed the bag).

The MCAP format (https://mcap.dev/spec) is a sequence of records ``opcode (u8), length (u64 LE),
body``; readers normally seek to the summary at the end, which a killed recorder never writes.
:class:`McapSalvage` walks the records from the start instead, through the chunks (uncompressed,
zstd or lz4), and stops at the first record that is cut short. Schemas and channels precede their messages, so
every complete message before the damage is recovered with its topic and type.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from pathlib import Path

from ..errors import DataError

__all__ = ["MAGIC", "McapSalvage"]

MAGIC = b"\x89MCAP0\r\n"
_SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _DATA_END = 0x03, 0x04, 0x05, 0x06, 0x0F


def _string(buf: bytes, pos: int) -> tuple[str, int]:
    (n,) = struct.unpack_from("<I", buf, pos)
    return buf[pos + 4 : pos + 4 + n].decode(), pos + 4 + n


def _decompress(data: bytes, compression: str, path: Path) -> bytes:
    if not compression:
        return data
    try:
        if compression == "zstd":
            try:
                from compression import zstd  # type: ignore[import-not-found]  # Python 3.14
            except ImportError:
                from backports import zstd  # rosbags' dependency before 3.14

            return bytes(zstd.decompress(data))
        if compression == "lz4":
            import lz4.frame  # type: ignore[import-untyped]

            return bytes(lz4.frame.decompress(data))
    except Exception as err:  # a damaged chunk: the damage
        raise DataError(f"{path}: a {compression}-compressed chunk does not decompress: {err}") from err
    raise DataError(f"{path}: cannot salvage {compression!r}-compressed chunks")


class McapSalvage:
    """Sequential reader of an MCAP file that tolerates a missing end.

    Parameters
    ----------
    path : path-like
        The ``.mcap`` file.

    Attributes
    ----------
    messages_read : int
        Complete messages yielded so far.
    truncated : bool
        The file ended inside a record or without its footer (known after iterating).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self._data = self.path.read_bytes()
        except OSError as err:
            raise DataError(f"cannot read {self.path}: {err.strerror}") from err
        if not self._data.startswith(MAGIC):
            raise DataError(f"{self.path} is not an MCAP file (no MCAP magic at its start)")
        self.schemas: dict[int, tuple[str, str, str]] = {}  # id → name, encoding, definition
        self.channels: dict[int, tuple[str, str]] = {}
        #: ``(topic, message type, schema encoding (e.g. ``ros2msg``), message definition)`` of
        #: each channel read so far, in file order (a channel precedes its messages)
        self.definitions: list[tuple[str, str, str, str]] = []
        self.messages_read = 0
        self.truncated = True

    def messages(self) -> Iterator[tuple[str, str, int, bytes]]:
        """``(topic, message type, log time [ns], serialised message)`` in file order."""
        for op, body in self._records(self._data, len(MAGIC)):
            if op == _CHUNK:
                n = struct.unpack_from("<I", body, 28)[0]
                compression = body[32 : 32 + n].decode()
                (size,) = struct.unpack_from("<Q", body, 32 + n)
                records = _decompress(body[40 + n : 40 + n + size], compression, self.path)
                for inner_op, inner in self._records(records, 0):
                    yield from self._handle(inner_op, inner)
            elif op == _DATA_END:
                self.truncated = False
                return
            else:
                yield from self._handle(op, body)

    def _records(self, buf: bytes, pos: int) -> Iterator[tuple[int, bytes]]:
        while pos + 9 <= len(buf):
            op = buf[pos]
            (length,) = struct.unpack_from("<Q", buf, pos + 1)
            end = pos + 9 + length
            if end > len(buf):
                return  # cut short: the damage
            yield op, buf[pos + 9 : end]
            pos = end

    def _handle(self, op: int, body: bytes) -> Iterator[tuple[str, str, int, bytes]]:
        if op == _SCHEMA:
            (sid,) = struct.unpack_from("<H", body, 0)
            name, pos = _string(body, 2)
            encoding, pos = _string(body, pos)
            (n,) = struct.unpack_from("<I", body, pos)
            self.schemas[sid] = (name, encoding, body[pos + 4 : pos + 4 + n].decode(errors="replace"))
        elif op == _CHANNEL:
            cid, sid = struct.unpack_from("<HH", body, 0)
            topic, _ = _string(body, 4)
            name, encoding, definition = self.schemas.get(sid, ("", "", ""))
            self.channels[cid] = (topic, name)
            self.definitions.append((topic, name, encoding, definition))
        elif op == _MESSAGE:
            cid, _, log_time, _ = struct.unpack_from("<HIQQ", body, 0)
            if cid in self.channels:
                topic, msgtype = self.channels[cid]
                self.messages_read += 1
                yield topic, msgtype, log_time, body[22:]

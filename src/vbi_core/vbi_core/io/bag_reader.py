"""Reading rosbag2 bags (MCAP or sqlite3) into crossings, with the live identifier's assembler.

Road frame of the pipeline: odometry ``x`` is the front axle's distance from the start of the
drive, so the bridge entrance support is at ``x = bridge_start`` of the assembler.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import MessageDefinitionFormat
from rosbags.typesys import get_types_from_idl, get_types_from_msg

from ..errors import DataError
from .assembler import AssembledCrossing
from .gnss import GNSS_TOPIC, NAVSAT_TYPE
from .mcap_salvage import MAGIC as MCAP_MAGIC
from .mcap_salvage import McapSalvage
from .messages import IMU_TYPE, ODOM_TYPE, definition_difference, topic_name, typestore
from .route import Assembler, RouteAssembler

__all__ = ["read_bag_crossings"]

#: First bytes of an SQLite 3 database file.
SQLITE_MAGIC = b"SQLite format 3\x00"


def read_bag_crossings(
    path: str | Path, *, namespace: str, assembler: Assembler
) -> Iterator[AssembledCrossing]:
    """Crossings in a bag, in order, cut by ``assembler`` (the same code as the live node).

    Parameters
    ----------
    path : path
        Bag directory (rosbag2, MCAP or sqlite3).
    namespace : str
        Topic namespace of the streams (``/vbi``: ``/vbi/axle_front/imu`` ...).
    assembler : Assembler
        Cuts the streams into crossings (bridge position, sampling rate, pre-roll).

    An MCAP bag that was never closed (its recorder killed) is read up to the damage with
    :class:`~vbi_core.io.mcap_salvage.McapSalvage`; a last, rejected entry says so.
    """
    wanted = {
        topic_name(namespace, "axle_front/imu"): IMU_TYPE,
        topic_name(namespace, "axle_rear/imu"): IMU_TYPE,
        topic_name(namespace, "odom"): ODOM_TYPE,
    }
    if isinstance(assembler, RouteAssembler) and assembler.locator is not None:
        wanted[topic_name(namespace, GNSS_TOPIC)] = NAVSAT_TYPE  # bridges found by position
    try:
        reader = AnyReader([Path(path)], default_typestore=typestore())
        reader.open()
    except (AnyReaderError, sqlite3.DatabaseError, OSError) as err:
        mcaps = sorted(Path(path).glob("*.mcap")) if Path(path).is_dir() else []
        if len(mcaps) == 1 and _starts_with(mcaps[0], MCAP_MAGIC):
            # never closed: no footer, maybe no metadata.yaml; read up to the damage
            yield from _salvaged(path, mcaps[0], wanted, assembler)
            return
        dbs = sorted(Path(path).glob("*.db3")) if Path(path).is_dir() else []
        hint = ""
        if any(_starts_with(db, SQLITE_MAGIC) for db in dbs):
            hint = " (the file is truncated or corrupt, e.g. its recorder was killed before closing it)"
        raise DataError(f"cannot open bag {str(path)!r}: {err}{hint}") from err
    try:
        conns = [c for c in reader.connections if c.topic in wanted]
        found = {c.topic: c.msgtype for c in conns}
        for topic, want in wanted.items():
            if topic not in found:
                raise DataError(f"bag {str(path)!r} has no topic {topic} ({want})")
            _check_type(path, topic, found[topic], want)
        for c in conns:
            _check_definition(path, c.topic, c.msgtype, *_connection_definition(c))
        source = ((c.topic, bytes(raw)) for c, _, raw in reader.messages(connections=conns))
        yield from _assemble(source, wanted, path, assembler)
    finally:
        reader.close()


def _starts_with(path: Path, magic: bytes) -> bool:
    with path.open("rb") as fh:
        return fh.read(len(magic)) == magic


def _check_type(path: str | Path, topic: str, got: str, want: str) -> None:
    if got != want:
        raise DataError(f"bag {str(path)!r}: topic {topic} holds {got}, expected {want}")


def _check_definition(path: str | Path, topic: str, msgtype: str, encoding: str, text: str) -> None:
    """A topic whose message definition (``encoding`` ``msg`` or ``idl``, as an MCAP schema or a
    bag's metadata carries it) differs from ROS 2 Jazzy's under the same type name: its
    messages cannot be decoded as that type, an error naming the topic and the difference. Bags
    without definitions are taken as they are."""
    if encoding not in ("msg", "idl") or not text:
        return
    try:
        if encoding == "msg":
            theirs = get_types_from_msg(text, msgtype)
        else:
            sep = "=" * 80 + "\n"
            parts = (
                [p.split("\n", 1)[1] for p in text.split(sep)[1:]]
                if text.startswith(f"{sep}IDL: ")
                else [text]
            )
            theirs = {k: v for part in parts for k, v in get_types_from_idl(part).items()}
    except Exception as err:  # rosbags' parsers raise several types
        raise DataError(
            f"bag {str(path)!r}: topic {topic} carries a {msgtype} definition that cannot be read: {err}"
        ) from err
    diff = definition_difference(theirs, msgtype)
    if diff:
        raise DataError(
            f"bag {str(path)!r}: topic {topic} carries a {msgtype} definition other than ROS 2's"
            f" (Jazzy), its messages cannot be decoded: {diff}"
        )


def _connection_definition(conn: Any) -> tuple[str, str]:
    """``(encoding, text)`` of a rosbags connection's message definition (encoding ``msg``,
    ``idl`` or empty)."""
    fmt = conn.msgdef.format
    encoding = {MessageDefinitionFormat.MSG: "msg", MessageDefinitionFormat.IDL: "idl"}.get(fmt, "")
    return encoding, conn.msgdef.data or ""


def _salvaged(
    path: str | Path, mcap: Path, wanted: dict[str, str], asm: Assembler
) -> Iterator[AssembledCrossing]:
    salvage = McapSalvage(mcap)

    def source() -> Iterator[tuple[str, bytes]]:
        checked = 0  # channels whose definitions were checked
        for topic, msgtype, _, data in salvage.messages():
            for name, channel_type, encoding, text in salvage.definitions[checked:]:
                if name in wanted and channel_type == wanted[name]:
                    _check_definition(path, name, channel_type, encoding.removeprefix("ros2"), text)
            checked = len(salvage.definitions)
            if topic in wanted:
                _check_type(path, topic, msgtype, wanted[topic])
                yield topic, data

    yield from _assemble(source(), wanted, path, asm)
    if salvage.truncated:
        yield asm.problem(
            f"bag {str(path)!r} was not closed (its recorder was killed?): "
            f"{salvage.messages_read} messages read up to the damage"
        )


def _assemble(
    source: Iterator[tuple[str, bytes]], wanted: dict[str, str], path: str | Path, asm: Assembler
) -> Iterator[AssembledCrossing]:
    """Feed ``(topic, serialised message)`` pairs to ``asm`` in batches."""
    front, rear, odom, *gnss = wanted
    batch: dict[str, list[bytes]] = {topic: [] for topic in wanted}

    def flush() -> Iterator[AssembledCrossing]:
        if gnss and isinstance(asm, RouteAssembler):
            asm.add_gnss_serialized(batch[gnss[0]])
        asm.add_serialized(batch[front], batch[rear], batch[odom])
        for msgs in batch.values():
            msgs.clear()
        yield from asm.poll()

    n_read = 0
    try:
        for topic, raw in source:
            batch[topic].append(raw)
            n_read += 1
            if n_read % 8192 == 0:
                yield from flush()
    except Exception as err:  # a truncated or corrupt bag: what was read, then the damage
        if isinstance(err, DataError):
            raise
        yield from flush()
        yield from asm.finish()
        yield asm.problem(f"bag {str(path)!r} is truncated or corrupt after {n_read} messages: {err}")
        return
    yield from flush()
    yield from asm.finish()

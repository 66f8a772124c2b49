"""Reading rosbag2 bags (MCAP or sqlite3) into crossings, with the live identifier's assembler.

Road frame of the pipeline: odometry ``x`` is the front axle's distance from the start of the
drive, so the bridge entrance support is at ``x = bridge_start`` of the assembler.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from pathlib import Path

from rosbags.highlevel import AnyReader, AnyReaderError

from ..errors import DataError
from .assembler import AssembledCrossing, CrossingAssembler
from .mcap_salvage import MAGIC as MCAP_MAGIC
from .mcap_salvage import McapSalvage
from .messages import IMU_TYPE, ODOM_TYPE, topic_name, typestore

__all__ = ["read_bag_crossings"]

#: First bytes of an SQLite 3 database file.
SQLITE_MAGIC = b"SQLite format 3\x00"


def read_bag_crossings(
    path: str | Path, *, namespace: str, assembler: CrossingAssembler
) -> Iterator[AssembledCrossing]:
    """Crossings in a bag, in order, cut by ``assembler`` (the same code as the live node).

    Parameters
    ----------
    path : path
        Bag directory (rosbag2, MCAP or sqlite3).
    namespace : str
        Topic namespace of the streams (``/vbi``: ``/vbi/axle_front/imu`` ...).
    assembler : CrossingAssembler
        Cuts the streams into crossings (bridge position, sampling rate, pre-roll).

    An MCAP bag that was never closed (its recorder killed) is read up to the damage with
    :class:`~vbi_core.io.mcap_salvage.McapSalvage`; a last, rejected entry says so.
    """
    wanted = {
        topic_name(namespace, "axle_front/imu"): IMU_TYPE,
        topic_name(namespace, "axle_rear/imu"): IMU_TYPE,
        topic_name(namespace, "odom"): ODOM_TYPE,
    }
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


def _salvaged(
    path: str | Path, mcap: Path, wanted: dict[str, str], asm: CrossingAssembler
) -> Iterator[AssembledCrossing]:
    salvage = McapSalvage(mcap)

    def source() -> Iterator[tuple[str, bytes]]:
        for topic, msgtype, _, data in salvage.messages():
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
    source: Iterator[tuple[str, bytes]], wanted: dict[str, str], path: str | Path, asm: CrossingAssembler
) -> Iterator[AssembledCrossing]:
    """Feed ``(topic, serialised message)`` pairs to ``asm`` in batches."""
    front, rear, odom = wanted
    batch: dict[str, list[bytes]] = {front: [], rear: [], odom: []}

    def flush() -> Iterator[AssembledCrossing]:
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

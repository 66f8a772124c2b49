"""Writing rosbag2 bags (MCAP or sqlite3) from serialised messages, without re-serialising."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

from ..errors import ConfigError
from ..parameters import check
from . import mcap_batch
from .drive import DriveMessages
from .messages import TOPICS, topic_name, typestore

__all__ = ["COMPRESSIONS", "BagRecorder", "write_drive_bag"]

#: Chunk compressions of an MCAP bag (rosbag2's storage-level compression).
COMPRESSIONS = ("none", "zstd", "lz4")


class BagRecorder:
    """rosbag2 writer for serialised messages (no re-serialisation), MCAP or sqlite3.

    Parameters
    ----------
    path : path
        Bag directory to create (must not exist).
    storage : {"mcap", "sqlite3"}
    compression : {"none", "zstd", "lz4"}
        MCAP chunk compression (rosbag2 and the MCAP readers decompress either); sqlite3 bags
        are not compressed.

    A context manager: the bag is closed (and valid) when the block ends, also on an error.

    Examples
    --------
    >>> with BagRecorder(tmp / "bag") as rec:  # doctest: +SKIP
    ...     rec.add_topic("/vbi/odom", "nav_msgs/msg/Odometry")
    ...     rec.write("/vbi/odom", 0, data)
    """

    def __init__(
        self,
        path: str | Path,
        *,
        storage: Literal["mcap", "sqlite3"] | str = "mcap",
        compression: Literal["none", "zstd", "lz4"] | str = "none",
    ) -> None:
        check("storage", storage)
        if compression not in COMPRESSIONS:
            raise ConfigError(f"compression must be one of {', '.join(COMPRESSIONS)} (got {compression!r})")
        if compression != "none" and storage != "mcap":
            raise ConfigError(f"compression {compression!r} needs storage 'mcap' (got {storage!r})")
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        self.path = Path(path)
        if self.path.exists():
            raise ConfigError(f"bag {str(self.path)!r} already exists: give a new directory")
        if not self.path.parent.is_dir():
            raise ConfigError(
                f"cannot create bag {str(self.path)!r}: {str(self.path.parent)!r} is not a directory"
            )
        self.compression = compression
        self._writer = Writer(self.path, version=9, storage_plugin=plugin)
        if compression != "none":
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        try:
            self._writer.open()
        except (WriterError, OSError) as err:
            raise ConfigError(f"cannot create bag {str(self.path)!r}: {err}") from err
        if compression == "lz4":
            # rosbags compresses MCAP chunks with zstd only; its readers (and every MCAP reader)
            # take lz4 frames too: swap the chunk compressor of the open storage
            import lz4.frame  # type: ignore[import-untyped]

            storage_writer: Any = self._writer.storage
            storage_writer.compression, storage_writer.compressor = "lz4", lz4.frame.compress
        self._conns: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        opened: Any = self._writer.storage
        self._mcap: Any = opened if plugin == StoragePlugin.MCAP else None
        if self._mcap is not None:
            mcap_batch.install(self._mcap)

    def add_topic(self, topic: str, msgtype: str, *, offered_qos: Sequence[Any] = ()) -> None:
        """Register a topic with its type and the QoS profiles its publishers offer
        (``rosbags.interfaces.Qos``, written to the metadata so that a replay restores them);
        the message definition goes into the bag."""
        if topic not in self._conns:
            self._conns[topic] = self._writer.add_connection(
                topic, msgtype, typestore=typestore(), offered_qos_profiles=offered_qos
            )
            self.counts[topic] = 0

    def write(self, topic: str, stamp_ns: int, data: bytes | memoryview) -> None:
        """Append one serialised message received at ``stamp_ns``."""
        self._writer.write(self._conns[topic], int(stamp_ns), data)
        self.counts[topic] += 1

    def write_packed(
        self,
        topic: str,
        stamps_ns: int | NDArray[np.int64],
        data: bytes | memoryview,
        offsets: NDArray[np.int64],
    ) -> None:
        """Append the messages ``data[offsets[i]:offsets[i + 1]]`` (a packed batch) received at
        ``stamps_ns`` [ns] (one for all, or one each): into an MCAP bag as one block when they
        have one size (:func:`~vbi_core.io.mcap_batch.write_packed`), else one by one."""
        off = np.asarray(offsets, dtype=np.int64)
        n = off.size - 1
        if n <= 0:
            return
        times = np.broadcast_to(np.asarray(stamps_ns, dtype=np.int64), (n,))
        if self._mcap is not None:
            conn = self._conns[topic]
            mcap_batch.write_packed(self._mcap, conn, times, data, off)
            # the rosbag2 writer's own bookkeeping (metadata.yaml), as its write() keeps it
            writer: Any = self._writer
            writer.counts[conn.id] += n
            writer.min_timestamp = min(int(times.min()), writer.min_timestamp)
            writer.max_timestamp = max(int(times.max()), writer.max_timestamp)
        else:
            view = memoryview(data)
            for t, a, b in zip(times.tolist(), off[:-1].tolist(), off[1:].tolist(), strict=True):
                self._writer.write(self._conns[topic], t, view[a:b])
        self.counts[topic] += n

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Finish the bag (metadata.yaml); safe to call twice."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None  # type: ignore[assignment]


def write_drive_bag(
    path: str | Path, drives: list[DriveMessages], *, namespace: str, storage: str = "mcap"
) -> BagRecorder:
    """Record drives straight into a bag, as the recorder would (for tests and examples)."""
    names = ("axle_front/imu", "axle_rear/imu", "odom", "truth/midspan_displacement")
    front, rear, odom, mid = (topic_name(namespace, n) for n in names)
    with BagRecorder(path, storage=storage) as rec:
        for name in names:
            rec.add_topic(topic_name(namespace, name), TOPICS[name])
        for d in drives:
            j = 0
            for i in range(d.stamps_ns.size):
                s = int(d.stamps_ns[i])
                rec.write(front, s, d.front[i])
                rec.write(rear, s, d.rear[i])
                if j < d.odom_index.size and d.odom_index[j] == i:
                    rec.write(odom, s, d.odom[j])
                    rec.write(mid, s, d.midspan[j])
                    j += 1
    return rec

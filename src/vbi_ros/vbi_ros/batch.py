"""Batched publish and take of serialised messages: one call for many messages of one stream.

The 8192 Hz streams cost rclpy 7-10 µs of Python per message and call; the C extension
``_vbi_batch`` (``src/vbi_ros/csrc``, built into the venv by ``scripts/bootstrap.sh``) publishes
N pre-serialised messages with ``rcl_publish_serialized_message`` and takes everything a
subscription holds with ``rcl_take_serialized_message``, each in one call with the GIL
released. A batch is *packed*: the messages one after the other in one bytes-like ``data``
and ``n + 1`` byte offsets (``int64``): message ``i`` is ``data[offsets[i]:offsets[i + 1]]``.

Without the extension (not built, or ``VBI_BATCH=python`` in the environment) the same classes
use rclpy's per-message path, with the same results and one warning per process:
:class:`BatchPublisher` loops over ``Publisher.publish``, :class:`BatchSubscription` is a raw
subscription whose callback (run by the executor) queues each message for :meth:`take`.
The topic contract does not change: one message per sample, the same QoS.
"""

from __future__ import annotations

import itertools
import os
import threading
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rclpy._rclpy_pybind11 import RCLError
from rclpy.node import Node
from rclpy.qos import QoSProfile

from vbi_core.errors import ConfigError
from vbi_core.io.packed import split_packed

__all__ = ["ENV", "BatchPublisher", "BatchSubscription", "Packed", "StreamSet", "extension", "pack"]

#: Environment variable: ``python`` forces the rclpy fallback (tests run both ways).
ENV = "VBI_BATCH"

#: A packed batch: ``(data, offsets)``.
Packed = tuple[bytes | memoryview, NDArray[np.int64]]

_lock = threading.Lock()
_loaded: list[ModuleType | None] = []


def extension() -> ModuleType | None:
    """The C extension ``_vbi_batch``, or ``None`` (not built, or ``VBI_BATCH=python``); a
    missing extension is warned about once per process (rclpy's logger ``vbi_ros.batch``)."""
    with _lock:
        if not _loaded:
            _loaded.append(_load())
        return _loaded[0]


def _load() -> ModuleType | None:
    from rclpy.logging import get_logger

    if os.environ.get(ENV, "").lower() == "python":
        get_logger("vbi_ros.batch").info(f"{ENV}=python: the 8192 Hz streams use rclpy's per-message path")
        return None
    try:
        import _vbi_batch  # type: ignore[import-not-found]
    except ImportError as err:
        get_logger("vbi_ros.batch").warning(
            f"the C extension _vbi_batch is missing ({err}): the 8192 Hz streams use rclpy's "
            "per-message path, at several times the CPU (run scripts/bootstrap.sh to build it)"
        )
        return None
    return _vbi_batch


def pack(messages: list[bytes]) -> tuple[bytes, NDArray[np.int64]]:
    """Messages as a packed batch ``(data, offsets)``."""
    offsets = np.zeros(len(messages) + 1, dtype=np.int64)
    np.cumsum([len(m) for m in messages], out=offsets[1:])
    return b"".join(messages), offsets


def _rcl_error(err: Exception) -> RCLError:
    return RCLError(str(err))


def _choose(batched: bool | None) -> ModuleType | None:
    """The extension for ``batched``: None, whatever :func:`extension` says (``VBI_BATCH``);
    True, the extension (a :class:`~vbi_core.errors.ConfigError` when it is not built); False,
    none (rclpy's path)."""
    if batched is None:
        return extension()
    if not batched:
        return None
    try:
        import _vbi_batch
    except ImportError as err:
        raise ConfigError(
            f"the batched path was asked for but the C extension _vbi_batch is missing ({err}): "
            "run scripts/bootstrap.sh to build it"
        ) from err
    return _vbi_batch


class BatchPublisher:
    """A publisher of ``msg_type`` on ``topic`` (``node.create_publisher``) that publishes a
    packed batch of serialised messages in one call (:meth:`publish`).

    ``batched``: None (default) uses the extension when it is there and ``VBI_BATCH`` is not
    ``python`` (:func:`extension`), True requires it (:class:`~vbi_core.errors.ConfigError`
    without), False uses rclpy's path.

    Attributes
    ----------
    publisher : rclpy.publisher.Publisher
        The publisher itself (subscription count, ``wait_for_all_acked``).
    """

    def __init__(
        self, node: Node, msg_type: Any, topic: str, qos: QoSProfile, *, batched: bool | None = None
    ) -> None:
        self._ext = _choose(batched)
        self.publisher = node.create_publisher(msg_type, topic, qos)

    @property
    def batched(self) -> bool:
        """Whether the C extension publishes (else rclpy, per message)."""
        return self._ext is not None

    def publish(self, data: Any, offsets: NDArray[np.int64]) -> int:
        """Publish messages ``data[offsets[i]:offsets[i + 1]]`` in order; returns how many.

        ``data`` is any contiguous bytes-like object (``bytes``, a uint8 array), ``offsets``
        its ``n + 1`` byte offsets. An rcl failure raises rclpy's ``RCLError`` (as
        ``Publisher.publish`` does).
        """
        off = np.ascontiguousarray(offsets, dtype=np.int64)
        if off.size < 2:
            return 0
        if self._ext is None:
            view = memoryview(data).cast("B")
            bounds = off.tolist()
            for a, b in itertools.pairwise(bounds):
                self.publisher.publish(bytes(view[a:b]))
            return len(bounds) - 1
        handle = self.publisher.handle
        try:
            with handle:
                return int(self._ext.publish(handle.pointer, data, off))
        except self._ext.Error as err:
            raise _rcl_error(err) from err


class BatchSubscription:
    """A subscription of ``msg_type`` on ``topic`` whose messages are taken in batches, when
    the node wants them (:meth:`take`, e.g. on a timer), not one callback each.

    With the C extension the subscription is one the executor does not know (it never takes
    from it): :meth:`take` takes everything it holds in one call, the GIL released. Without, it
    is a raw subscription whose callback queues each message. Call :meth:`destroy` before the
    node is destroyed. ``batched`` as for :class:`BatchPublisher`.
    """

    def __init__(
        self, node: Node, msg_type: Any, topic: str, qos: QoSProfile, *, batched: bool | None = None
    ) -> None:
        self._ext = _choose(batched)
        self._node = node
        self._queue: list[bytes] = []
        self._queue_lock = threading.Lock()
        self._handle: Any = None
        self._subscription: Any = None
        if self._ext is not None:
            from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
            from rclpy.type_support import check_is_valid_msg_type

            check_is_valid_msg_type(msg_type)  # imports the message's type support
            with node.handle:
                self._handle = _rclpy.Subscription(node.handle, msg_type, topic, qos.get_c_qos_profile())
        else:
            self._subscription = node.create_subscription(msg_type, topic, self._queued, qos, raw=True)

    @property
    def batched(self) -> bool:
        """Whether the C extension takes (else rclpy's callbacks, per message)."""
        return self._ext is not None

    def _queued(self, data: bytes) -> None:
        with self._queue_lock:
            self._queue.append(data)

    def take(self) -> tuple[bytes, NDArray[np.int64]]:
        """Everything received since the last take, as a packed batch ``(data, offsets)``, in
        the order received (empty: ``offsets == [0]``)."""
        if self._ext is None:
            with self._queue_lock:
                got, self._queue = self._queue, []
            return pack(got)
        handle = self._handle
        if handle is None:
            return b"", np.zeros(1, dtype=np.int64)
        try:
            with handle:
                data, off = self._ext.take(handle.pointer, 0)
        except self._ext.Error as err:
            raise _rcl_error(err) from err
        return data, np.frombuffer(off, dtype=np.int64)

    def drop(self) -> int:
        """Take and discard what is held (a reset); returns how many messages."""
        return len(self.take()[1]) - 1

    def destroy(self) -> None:
        """Destroy the subscription (before its node)."""
        if self._handle is not None:
            self._handle.destroy_when_not_in_use()
            self._handle = None
        if self._subscription is not None:
            self._node.destroy_subscription(self._subscription)
            self._subscription = None


class StreamSet:
    """Streams of one message type, each a :class:`BatchSubscription`, taken together; and
    messages handed in besides them (:meth:`feed`: tests, an in-process replay), which the next
    :meth:`take` returns ahead of the stream's own."""

    def __init__(
        self,
        node: Node,
        msg_type: Any,
        topics: Sequence[str],
        qos: QoSProfile,
        *,
        batched: bool | None = None,
    ) -> None:
        self.subscriptions = [BatchSubscription(node, msg_type, t, qos, batched=batched) for t in topics]
        self._fed: list[list[bytes]] = [[] for _ in topics]
        self._lock = threading.Lock()

    def feed(self, index: int, data: bytes) -> None:
        """Hand in one message of stream ``index``."""
        with self._lock:
            self._fed[index].append(data)

    def fed(self) -> list[int]:
        """Messages handed in and not taken yet, per stream."""
        with self._lock:
            return [len(f) for f in self._fed]

    def take(self) -> list[tuple[bytes, NDArray[np.int64]]]:
        """Each stream's packed batch: what was handed in, then what it received."""
        with self._lock:
            fed, self._fed = self._fed, [[] for _ in self._fed]
        out = []
        for sub, extra in zip(self.subscriptions, fed, strict=True):
            data, offsets = sub.take()
            if extra:
                data, offsets = pack([*extra, *(bytes(m) for m in split_packed(data, offsets))])
            out.append((data, offsets))
        return out

    def drop(self) -> None:
        """Drop what was handed in and what the streams hold (a reset)."""
        self.take()

    def destroy(self) -> None:
        """Destroy the subscriptions (before their node)."""
        for sub in self.subscriptions:
            sub.destroy()

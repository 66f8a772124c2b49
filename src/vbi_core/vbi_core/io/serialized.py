"""Serialised Imu and Odometry messages decoded in batches and added (one bridge's
:class:`~.assembler.CrossingAssembler` and a route's :class:`~.route.RouteAssembler` alike)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .messages import decode_imu_lenient, decode_odometry_lenient
from .packed import decode_imu_packed_lenient, other_axle_stamps, other_axle_stamps_packed

__all__ = ["SerializedInput"]


class SerializedInput:
    """Serialised messages decoded in batches and added through the class's own ``add_imu`` and
    ``add_odometry`` (one bridge's :class:`CrossingAssembler`, or a route's assembler)."""

    def add_imu(self, axle: int, stamps_ns: NDArray[np.int64], acceleration: NDArray[np.float64]) -> None:
        raise NotImplementedError

    def add_odometry(
        self, stamps_ns: NDArray[np.int64], x: NDArray[np.float64], speed: NDArray[np.float64]
    ) -> None:
        raise NotImplementedError

    def add_other_axle_frames(self, axle: int, stamps_ns: NDArray[np.int64]) -> None:
        """Stamps of axle ``axle``'s messages that carry the other axle's frame id (the topic
        contract's ``axle_front`` / ``axle_rear``): the crossing holding them is rejected."""
        raise NotImplementedError

    def add_serialized(self, front: Sequence[bytes], rear: Sequence[bytes], odometry: Sequence[bytes]) -> int:
        """Serialised Imu (front, rear) and Odometry messages, decoded in batches and added.

        Malformed messages are skipped (the crossing they belong to shows the gap and is
        rejected); returns how many were skipped.
        """
        bad = 0
        for axle, batch in ((0, front), (1, rear)):
            if batch:
                s, a, n_bad = decode_imu_lenient(batch)
                bad += n_bad
                self.add_imu(axle, s, a)
                wrong = other_axle_stamps(batch, axle)
                if wrong.size:
                    self.add_other_axle_frames(axle, wrong)
        if odometry:
            st, x, v, n_bad = decode_odometry_lenient(odometry)
            bad += n_bad
            self.add_odometry(st, x, v)
        return bad

    def add_imu_packed(self, axle: int, data: bytes | memoryview, offsets: NDArray[np.int64]) -> int:
        """Serialised Imu messages of axle 0 (front) or 1 (rear) as one packed batch (``data``,
        ``offsets``: what a batched take returns, :func:`~vbi_core.io.messages.decode_imu_packed`),
        decoded vectorised and added. Malformed messages are skipped; returns how many."""
        if len(offsets) < 2:
            return 0
        s, a, bad = decode_imu_packed_lenient(data, offsets)
        self.add_imu(axle, s, a)
        wrong = other_axle_stamps_packed(data, offsets, axle)
        if wrong.size:
            self.add_other_axle_frames(axle, wrong)
        return bad

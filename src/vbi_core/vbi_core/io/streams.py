"""Buffers of the :class:`~vbi_core.io.assembler.CrossingAssembler`: Imu samples by clock epoch,
odometry by pass."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["RESTART_NS", "Marks", "Pass", "Stream"]

#: An Imu or odometry stamp this far behind its stream's last one means the clock restarted
#: (the simulator restarted, or another drive with the same clock follows in the bag): the
#: samples before it belong to another drive and are never mixed with the new ones.
RESTART_NS = 1_000_000_000


@dataclass
class Stream:
    """One axle's samples in chunks ``(epoch, stamps, raw z)``; the epoch counts clock restarts."""

    chunks: list[tuple[int, NDArray[np.int64], NDArray[np.float64]]] = field(default_factory=list)
    epoch: int = 0
    last: int | None = None

    def add(self, stamps: NDArray[np.int64], values: NDArray[np.float64]) -> None:
        s = np.asarray(stamps, dtype=np.int64)
        v = np.asarray(values, dtype=np.float64)
        if not s.size:
            return
        prev = np.r_[s[0] if self.last is None else self.last, s]
        starts = np.flatnonzero(np.diff(prev) < -RESTART_NS)
        bounds = sorted({0, *starts.tolist(), s.size})
        for a, b in itertools.pairwise(bounds):
            if a in starts:
                self.epoch += 1
            if b > a:
                self.chunks.append((self.epoch, s[a:b], v[a:b]))
        self.last = int(s[-1])

    def take(self, epoch: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """The samples of one epoch (merged into one chunk)."""
        mine = [c for c in self.chunks if c[0] == epoch]
        if not mine:
            return np.empty(0, dtype=np.int64), np.empty(0)
        if len(mine) > 1:
            merged = (epoch, np.concatenate([c[1] for c in mine]), np.concatenate([c[2] for c in mine]))
            older = [c for c in self.chunks if c[0] < epoch]
            self.chunks = [*older, merged, *(c for c in self.chunks if c[0] > epoch)]
            mine = [merged]
        return mine[0][1], mine[0][2]

    def drop_before(self, t_ns: int, epoch: int) -> None:
        """Forget older epochs and the samples of ``epoch`` before ``t_ns``."""
        s, v = self.take(epoch)
        keep = s >= t_ns
        rest = [c for c in self.chunks if c[0] > epoch]
        self.chunks = ([(epoch, s[keep], v[keep])] if keep.any() else []) + rest

    def held(self) -> int:
        return sum(c[1].size for c in self.chunks)


@dataclass
class Marks:
    """Stamps of one axle's samples marked by a check (messages carrying the other axle's frame
    id), each with its :class:`Stream`'s epoch: kept, scoped and dropped as the samples are."""

    epochs: NDArray[np.int64] = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    stamps: NDArray[np.int64] = field(default_factory=lambda: np.empty(0, dtype=np.int64))

    def add(self, epoch: int, stamps: NDArray[np.int64]) -> None:
        s = np.asarray(stamps, dtype=np.int64)
        self.epochs = np.r_[self.epochs, np.full(s.size, epoch, dtype=np.int64)]
        self.stamps = np.r_[self.stamps, s]

    def count(self, epoch: int, t0: int, t1: int) -> int:
        """Marked samples of ``epoch`` in ``[t0, t1]``."""
        return int(np.count_nonzero((self.epochs == epoch) & (self.stamps >= t0) & (self.stamps <= t1)))

    def drop_before(self, t_ns: int, epoch: int) -> None:
        """As :meth:`Stream.drop_before`: older epochs, and ``epoch``'s marks before ``t_ns``."""
        keep = (self.epochs > epoch) | ((self.epochs == epoch) & (self.stamps >= t_ns))
        self.epochs, self.stamps = self.epochs[keep], self.stamps[keep]


@dataclass
class Pass:
    epoch: int = 0
    stamps: Stream = field(default_factory=Stream)
    closed: bool = False  # a newer pass has begun
    done: bool = False  # its crossing was emitted
    last_x: float = -np.inf

    def add(self, t: NDArray[np.int64], x: NDArray[np.float64]) -> None:
        if t.size:
            self.stamps.chunks.append((0, np.asarray(t, dtype=np.int64), np.asarray(x, dtype=float)))
            self.last_x = float(x[-1])

    def arrays(self) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """The pass's odometry in stamp order (messages recorded out of it are sorted: the
        crossing's entrance and close times are interpolated between neighbours in time)."""
        t, x = self.stamps.take(0)
        if t.size > 1 and bool(np.any(np.diff(t) < 0)):
            order = np.argsort(t, kind="stable")
            t, x = t[order], x[order]
            self.stamps.chunks = [(0, t, x)]
        return t, x

    def drop_before(self, t_ns: int) -> None:
        """Forget the odometry before ``t_ns``."""
        t, x = self.arrays()
        if t.size:
            i = int(np.argmax(t >= t_ns)) if np.any(t >= t_ns) else t.size - 1
            self.stamps.chunks = [(0, t[i:], x[i:])]

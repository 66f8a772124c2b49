"""Cut the crossings of several bridges of one route from the same streams (issue 26).

A :class:`RouteAssembler` holds one :class:`~.assembler.CrossingAssembler` per catalogued
bridge (each its own entrance and span) and feeds them the same decoded messages, so a drive
that passes two bridges, in any order, gives two crossings, each tagged with its bridge's id
(:attr:`AssembledCrossing.bridge_id`) and numbered in the order they close. It answers the
methods the bag reader and the identifier node call on a single assembler.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .assembler import CrossingAssembler
from .crossing import AssembledCrossing
from .gnss import GnssLocator, decode_navsatfix
from .serialized import SerializedInput

__all__ = ["Assembler", "RouteAssembler"]


class RouteAssembler(SerializedInput):
    """Several bridges' assemblers fed the same streams.

    Parameters
    ----------
    assemblers : mapping of str to CrossingAssembler
        Bridge id → its assembler (``bridge_start`` its entrance in the odometry frame).
    """

    def __init__(
        self, assemblers: dict[str, CrossingAssembler], *, locator: GnssLocator | None = None
    ) -> None:
        self.assemblers = dict(assemblers)
        self._count = 0
        self.pending: list[AssembledCrossing] = []
        #: Finds the entrances of the bridges placed by position (their assemblers' ``bridge_start``
        #: is infinite until then) from ``gps/fix`` (:meth:`add_gnss`).
        self.locator = locator
        self._odom_t: list[NDArray[np.int64]] = []
        self._odom_x: list[NDArray[np.float64]] = []
        #: Bridge id → odometry x of its entrance as GNSS placed it [m].
        self.placed: dict[str, float] = {}
        self._waiting: list[tuple[str, int]] = []  # passages found, their odometry not yet come

    @property
    def discarded(self) -> int:
        """Imu samples discarded for want of odometry (the largest count over the bridges)."""
        return max((a.discarded for a in self.assemblers.values()), default=0)

    def add_imu(self, axle: int, stamps_ns: NDArray[np.int64], acceleration: NDArray[np.float64]) -> None:
        for a in self.assemblers.values():
            a.add_imu(axle, stamps_ns, acceleration)

    def add_other_axle_frames(self, axle: int, stamps_ns: NDArray[np.int64]) -> None:
        for a in self.assemblers.values():
            a.add_other_axle_frames(axle, stamps_ns)

    def add_odometry(
        self, stamps_ns: NDArray[np.int64], x: NDArray[np.float64], speed: NDArray[np.float64]
    ) -> None:
        for a in self.assemblers.values():
            a.add_odometry(stamps_ns, x, speed)
        if self.locator is not None and np.size(stamps_ns):
            self._odom_t.append(np.asarray(stamps_ns, dtype=np.int64))
            self._odom_x.append(np.asarray(x, dtype=float))
            self._place()

    def add_gnss(
        self, stamps_ns: NDArray[np.int64], lat: NDArray[np.float64], lon: NDArray[np.float64]
    ) -> None:
        """Fixes (stamps [ns], latitude, longitude [deg]) for the bridges found by position."""
        if self.locator is not None:
            self.locator.add(stamps_ns, lat, lon)
            self._place()

    def add_gnss_serialized(self, fixes: Sequence[bytes]) -> int:
        """Serialised NavSatFix messages; returns how many were skipped (malformed, no fix)."""
        if not fixes:
            return 0
        t, lat, lon, bad = decode_navsatfix(fixes)
        self.add_gnss(t, lat, lon)
        return bad

    def _place(self) -> None:
        """Give each bridge the locator found its entrance: the odometry x at the passage."""
        assert self.locator is not None
        if not self._odom_t:
            return
        t, x = np.concatenate(self._odom_t), np.concatenate(self._odom_x)
        keep = t >= t[-1] - 120 * 10**9  # bounded: two minutes of odometry
        t, x = t[keep], x[keep]
        self._odom_t, self._odom_x = [t], [x]
        self._waiting += self.locator.located()
        later = []
        for bid, stamp in self._waiting:
            if stamp > t[-1]:  # the odometry of that moment has not come yet
                later.append((bid, stamp))
            elif stamp >= t[0]:
                entrance = float(np.interp(float(stamp - t[0]), (t - t[0]).astype(float), x))
                self.assemblers[bid].bridge_start = entrance
                self.placed[bid] = entrance
        self._waiting = later

    def held(self) -> int:
        return sum(a.held() for a in self.assemblers.values())

    def _tag(self, found: list[tuple[str, AssembledCrossing]]) -> list[AssembledCrossing]:
        found.sort(key=lambda bc: (bc[1].start_ns, bc[0]))
        out = []
        for bid, c in found:
            out.append(dataclasses.replace(c, index=self._count, bridge_id=bid))
            self._count += 1
        return out

    def poll(self) -> list[AssembledCrossing]:
        """Crossings of any bridge completed since the last call, in time order."""
        return self._tag([(bid, c) for bid, a in self.assemblers.items() for c in a.poll()])

    def finish(self) -> list[AssembledCrossing]:
        return self._tag([(bid, c) for bid, a in self.assemblers.items() for c in a.finish()])

    def flush(self) -> tuple[list[AssembledCrossing], str]:
        """As :meth:`CrossingAssembler.flush`, on the bridges the vehicle is on or has just
        left (their crossing not out yet); what is missing, by bridge. A bridge ahead keeps its
        open pass (its approach road), one passed already is not cut again."""
        found, missing = [], []
        for bid, a in self.assemblers.items():
            found += [(bid, c) for c in a.poll()]  # a crossing that closed meanwhile is out first
            if not a.on_bridge():
                continue
            cs, why = a.flush()
            found += [(bid, c) for c in cs]
            if why:
                missing.append(f"{bid}: {why}")
        return self._tag(found), "; ".join(missing)

    def problem(self, reason: str) -> AssembledCrossing:
        """A crossing that could not be read at all (e.g. the rest of a damaged bag)."""
        self._count += 1
        return AssembledCrossing(self._count - 1, None, (reason,), 0, 0, 0)


#: What cuts crossings: one bridge's assembler or a route's.
Assembler = CrossingAssembler | RouteAssembler

"""When the identifier closes an open crossing because the axle streams have stopped.

A crossing normally closes by position (the rear axle past the bridge and its run-out). When the
samples stop coming, it is closed as it is (and rejected for what it lacks) after
:data:`IDLE_CLOSE_S` once no publisher of the axle streams is left (the drive ended, or its
driver died and its participant is gone), but only after :data:`IDLE_STALLED_S` while a
publisher is still there: a writer held up (a busy machine, a reader gone that it still waits
for) resumes the same crossing, and closing it early split one crossing into two rejected ones
(issue 23's fault test at load 9-12: publish calls held 3.5 s).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Literal, Protocol

__all__ = ["IDLE_CLOSE_S", "IDLE_STALLED_S", "IdleWatch"]

#: Seconds without a sample, no publisher of the axle streams left, after which an open crossing
#: is closed.
IDLE_CLOSE_S = 3.0
#: The same while a publisher is still there (a stalled stream, not an ended one).
IDLE_STALLED_S = 10.0


class _Graph(Protocol):
    def count_publishers(self, topic_name: str) -> int: ...


class IdleWatch:
    """Tracks when a sample last arrived and says when to close the open crossing.

    Parameters
    ----------
    node : rclpy Node (anything with ``count_publishers``)
    topics : sequence of str
        The axle streams' resolved topic names.
    """

    def __init__(self, node: _Graph, topics: Sequence[str]) -> None:
        self._node = node
        self._topics = tuple(topics)
        self.last = time.monotonic()
        #: True once closed (or nothing open since): no second close until samples come again.
        self.closed = True
        #: True while the streams are stalled with a publisher still there (reported once).
        self.stalled = False

    def data(self, now: float) -> None:
        """Samples arrived at ``now`` (monotonic [s])."""
        self.last, self.closed, self.stalled = now, False, False

    def poll(self, now: float) -> Literal["close", "stalled"] | None:
        """At ``now``, no sample since :attr:`last`: ``"close"`` (once per stop) when the open
        crossing is to be closed, ``"stalled"`` (once per stall) when the streams are quiet but a
        publisher is still there, else None."""
        quiet = now - self.last
        if self.closed or quiet <= IDLE_CLOSE_S:
            return None
        if quiet <= IDLE_STALLED_S and any(self._node.count_publishers(t) > 0 for t in self._topics):
            first, self.stalled = not self.stalled, True
            return "stalled" if first else None
        self.closed = True
        return "close"

    def message(self, event: str, now: float) -> str:
        """The log line of ``event`` (``"stalled"``, ``"resumed"``) at ``now``."""
        if event == "stalled":
            return (
                f"no axle sample for {IDLE_CLOSE_S:g} s while their publisher is still there: the open "
                f"crossing is kept (a stalled stream, not an ended one; closed after {IDLE_STALLED_S:g} s)"
            )
        return f"the axle streams resumed after {now - self.last:.1f} s"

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
from collections.abc import Callable, Sequence
from typing import Protocol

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
    log : callable
        Takes the stall's and the resumption's log lines.
    """

    def __init__(self, node: _Graph, topics: Sequence[str], log: Callable[[str], object]) -> None:
        self._node = node
        self._topics = tuple(topics)
        self._log = log
        self.last = time.monotonic()
        #: True once closed (or nothing open since): no second close until samples come again.
        self.closed = True
        #: True while the streams are stalled with a publisher still there (logged once).
        self.stalled = False

    def data(self, now: float) -> None:
        """Samples arrived at ``now`` (monotonic [s])."""
        if self.stalled:
            self._log(f"the axle streams resumed after {now - self.last:.1f} s")
        self.last, self.closed, self.stalled = now, False, False

    def poll(self, now: float) -> bool:
        """No sample since :attr:`last`: True (once per stop) when the open crossing is to be
        closed at ``now``; a stall with a publisher still there is logged once."""
        quiet = now - self.last
        if self.closed or quiet <= IDLE_CLOSE_S:
            return False
        if quiet <= IDLE_STALLED_S and any(self._node.count_publishers(t) > 0 for t in self._topics):
            if not self.stalled:
                self.stalled = True
                self._log(
                    f"no axle sample for {IDLE_CLOSE_S:g} s while their publisher is still there: the "
                    f"open crossing is kept (a stalled stream, not an ended one; closed after "
                    f"{IDLE_STALLED_S:g} s)"
                )
            return False
        self.closed = True
        return True

"""One pass over the bridge as the :class:`~.assembler.CrossingAssembler` emits it."""

from __future__ import annotations

from dataclasses import dataclass

from ..identification.record import AxleRecord

__all__ = ["AssembledCrossing"]


@dataclass(frozen=True, eq=False)
class AssembledCrossing:
    """One pass over the bridge.

    Attributes
    ----------
    index : int
        Running number of the crossing (0, 1, …).
    record : AxleRecord or None
        The data, ``None`` when it could not be built.
    problems : tuple of str
        Why the crossing must not be identified (empty when complete).
    start_ns, end_ns : int
        First and last sample time [ns].
    samples : int
        Front-axle samples received in the window.
    notes : tuple of str
        What was corrected in the data (e.g. an inverted sensor), for the estimate's reason.
    approach_note : str
        Why the approach road was not kept (for the calibration's reason).
    bridge_id : str
        The catalogued bridge crossed (:class:`~.route.RouteAssembler`); empty without a catalog.
    """

    index: int
    record: AxleRecord | None
    problems: tuple[str, ...]
    start_ns: int
    end_ns: int
    samples: int
    notes: tuple[str, ...] = ()
    approach_note: str = ""
    bridge_id: str = ""

    @property
    def complete(self) -> bool:
        return self.record is not None and not self.problems

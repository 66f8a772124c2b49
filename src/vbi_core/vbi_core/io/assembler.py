"""Cut the live (or replayed) axle streams into bridge crossings, checking they are complete.

Fed with decoded Imu samples of both axles and odometry (front-axle road distance), a
:class:`CrossingAssembler` emits one :class:`AssembledCrossing` per pass over the bridge: the
samples from ``pre_roll`` seconds before the front axle reaches the entrance until ``post``
metres after the rear axle leaves, as an :class:`AxleRecord` in bridge coordinates (0 at the
entrance support). A crossing with missing or duplicated samples, axles that do not line up or
no usable odometry is emitted with its problems listed, never as if complete.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .._validate import non_negative, positive
from ..errors import DataError
from ..identification.record import AxleRecord
from .messages import decode_imu_lenient, decode_odometry_lenient

__all__ = ["AssembledCrossing", "CrossingAssembler"]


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
    """

    index: int
    record: AxleRecord | None
    problems: tuple[str, ...]
    start_ns: int
    end_ns: int
    samples: int

    @property
    def complete(self) -> bool:
        return self.record is not None and not self.problems


@dataclass
class _Stream:
    stamps: list[NDArray[np.int64]] = field(default_factory=list)
    values: list[NDArray[np.float64]] = field(default_factory=list)

    def add(self, stamps: NDArray[np.int64], values: NDArray[np.float64]) -> None:
        if stamps.size:
            self.stamps.append(np.asarray(stamps, dtype=np.int64))
            self.values.append(np.asarray(values, dtype=np.float64))

    def take(self) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        if not self.stamps:
            return np.empty(0, dtype=np.int64), np.empty(0)
        s = np.concatenate(self.stamps)
        v = np.concatenate(self.values)
        self.stamps, self.values = [s], [v]
        return s, v

    def drop_before(self, t_ns: int) -> None:
        s, v = self.take()
        keep = s >= t_ns
        self.stamps, self.values = ([s[keep]], [v[keep]]) if keep.any() else ([], [])


@dataclass
class _Pass:
    stamps: _Stream = field(default_factory=_Stream)
    closed: bool = False  # a newer pass has begun
    done: bool = False  # its crossing was emitted
    last_x: float = -np.inf

    def add(self, t: NDArray[np.int64], x: NDArray[np.float64]) -> None:
        if t.size:
            self.stamps.add(t, x)
            self.last_x = float(x[-1])

    def arrays(self) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        return self.stamps.take()

    def drop_before(self, t_ns: int) -> None:
        self.stamps.drop_before(t_ns)


class CrossingAssembler:
    """Detect and cut crossings from the streams.

    Parameters
    ----------
    bridge_start : float
        Road distance of the entrance support in the odometry frame [m].
    span : float
        Bridge span [m].
    wheelbase : float
        Axle spacing [m].
    sampling_rate : float
        Nominal Imu rate [Hz].
    gravity : float
        Subtracted from the Imu z specific force [m/s²].
    pre_roll : float
        Seconds kept before the front axle enters [s].
    post : float
        Metres after the rear axle has left the bridge before the crossing closes [m].
    imu_timeout : float
        Seconds of odometry after the crossing closed to wait for late Imu samples [s].
    max_acceleration : float
        Largest plausible axle acceleration (gravity removed) [m/s²]; default 16 g, the range
        of common axle accelerometers. Larger values reject the crossing.
    """

    def __init__(
        self,
        *,
        bridge_start: float,
        span: float,
        wheelbase: float,
        sampling_rate: float,
        gravity: float,
        pre_roll: float = 0.25,
        post: float = 0.5,
        imu_timeout: float = 2.0,
        max_acceleration: float = 16.0 * 9.80665,
    ) -> None:
        self.bridge_start = float(bridge_start)
        self.span = positive("span", span)
        self.wheelbase = positive("wheelbase", wheelbase)
        self.fs = positive("sampling_rate", sampling_rate)
        self.gravity = positive("gravity", gravity)
        self.pre_roll = non_negative("pre_roll", pre_roll)
        self.post = non_negative("post", post)
        self.imu_timeout = non_negative("imu_timeout", imu_timeout)
        self.max_acceleration = positive("max_acceleration", max_acceleration)
        #: Imu samples discarded because no odometry placed them (bounded buffers).
        self.discarded = 0
        self._front = _Stream()
        self._rear = _Stream()
        # passes: odometry of each pass (x restarts at every pass); the last is the open one
        self._passes: list[_Pass] = [_Pass()]
        self._count = 0
        self.pending: list[AssembledCrossing] = []

    # ------------------------------------------------------------------ feeding
    def add_imu(self, axle: int, stamps_ns: NDArray[np.int64], acceleration: NDArray[np.float64]) -> None:
        """Samples of axle 0 (front) or 1 (rear): stamps [ns], ``linear_acceleration`` (n, 3)."""
        if axle not in (0, 1):
            raise DataError(f"axle must be 0 (front) or 1 (rear), got {axle!r}")
        acc = np.asarray(acceleration, dtype=float)
        az = acc[:, 2] if acc.ndim == 2 else acc
        (self._front if axle == 0 else self._rear).add(np.asarray(stamps_ns), az - self.gravity)

    def add_odometry(
        self, stamps_ns: NDArray[np.int64], x: NDArray[np.float64], speed: NDArray[np.float64]
    ) -> None:
        """Odometry: stamps [ns], front-axle road distance [m], speed [m/s].

        A drop of the distance by more than 1 m starts a new pass.
        """
        st = np.asarray(stamps_ns, dtype=np.int64)
        xs = np.asarray(x, dtype=float)
        start = 0
        for i in range(xs.size):
            cur = self._passes[-1]
            last = xs[i - 1] if i > start else cur.last_x
            if xs[i] < last - 1.0:
                cur.add(st[start:i], xs[start:i])
                cur.closed = True
                self._passes.append(_Pass())
                start = i
        self._passes[-1].add(st[start:], xs[start:])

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
        if odometry:
            st, x, v, n_bad = decode_odometry_lenient(odometry)
            bad += n_bad
            self.add_odometry(st, x, v)
        return bad

    # ------------------------------------------------------------------ cutting
    def poll(self) -> list[AssembledCrossing]:
        """Crossings completed since the last call."""
        self._cut()
        out, self.pending = self.pending, []
        return out

    def finish(self) -> list[AssembledCrossing]:
        """At the end of the data: close the open pass (a crossing still open is incomplete)."""
        self._passes[-1].closed = True
        self._cut(final=True)
        out, self.pending = self.pending, []
        return out

    def _cut(self, final: bool = False) -> None:
        enter_x = self.bridge_start
        close_x = self.bridge_start + self.span + self.wheelbase + self.post
        while self._passes:
            p = self._passes[0]
            t, x = p.arrays()
            if p.done or t.size < 2 or x[-1] < close_x:
                if p.closed or (final and p is self._passes[-1]):
                    if not p.done and t.size and x.max() >= enter_x:
                        self._problem(t, "the pass ended before the rear axle left the bridge")
                    self._passes.pop(0)
                    if not self._passes:
                        self._passes.append(_Pass())
                        return
                    continue
                if not p.done and t.size:
                    self._trim(t, x)
                elif not t.size and len(self._passes) == 1:
                    self._trim_without_odometry()
                return
            k = int(np.argmax(x >= close_x))
            speed = float(x[k] - x[0]) / max(float(t[k] - t[0]) * 1e-9, 1e-9)
            if x[0] > enter_x - self.pre_roll * speed:
                self._problem(t, "odometry of this pass starts too close to (or on) the bridge")
                p.done = True
                continue
            t_enter = float(np.interp(enter_x, x[: k + 1], t[: k + 1]))
            t_close = float(np.interp(close_x, x[: k + 1], t[: k + 1]))
            fs, fv = self._front.take()
            rs, rv = self._rear.take()
            lagging = (not fs.size or fs[-1] < t_close) or (not rs.size or rs[-1] < t_close)
            # wait for the Imu streams to catch up with the odometry, but not for ever: samples
            # that have not come `imu_timeout` seconds of odometry later are missing
            if lagging and not final and t[-1] < t_close + self.imu_timeout * 1e9:
                return
            self._emit(t_enter - self.pre_roll * 1e9, t_close, (t[: k + 1], x[: k + 1]), (fs, fv), (rs, rv))
            p.done = True
            self._front.drop_before(int(t_close))
            self._rear.drop_before(int(t_close))

    def _trim(self, t: NDArray[np.int64], x: NDArray[np.float64]) -> None:
        """Far before the bridge only the last seconds of samples are kept (bounded memory)."""
        if x[-1] < self.bridge_start - 1.0 and len(self._passes) == 1:
            keep_from = int(t[-1] - (self.pre_roll + 1.0) * 1e9)
            self._front.drop_before(keep_from)
            self._rear.drop_before(keep_from)
            self._passes[0].drop_before(int(t[-1] - 2e9))

    def _trim_without_odometry(self, keep_s: float = 10.0) -> None:
        """Imu arriving without any odometry: keep the last ``keep_s`` seconds only."""
        fs, _ = self._front.take()
        rs, _ = self._rear.take()
        latest = max(int(fs[-1]) if fs.size else 0, int(rs[-1]) if rs.size else 0)
        cut = int(latest - keep_s * 1e9)
        n_before = fs.size + rs.size
        self._front.drop_before(cut)
        self._rear.drop_before(cut)
        self.discarded += n_before - sum(a.size for a in (*self._front.stamps, *self._rear.stamps))

    def problem(self, reason: str) -> AssembledCrossing:
        """A crossing that could not be read at all (e.g. the rest of a damaged bag)."""
        self._count += 1
        return AssembledCrossing(self._count - 1, None, (reason,), 0, 0, 0)

    def _problem(self, t: NDArray[np.int64], reason: str) -> None:
        self.pending.append(AssembledCrossing(self._count, None, (reason,), int(t[0]), int(t[-1]), 0))
        self._count += 1

    def _emit(
        self,
        t0: float,
        t1: float,
        odom: tuple[NDArray[np.int64], NDArray[np.float64]],
        front: tuple[NDArray[np.int64], NDArray[np.float64]],
        rear: tuple[NDArray[np.int64], NDArray[np.float64]],
    ) -> None:
        problems: list[str] = []
        fs, fv = front
        rs, rv = rear
        fsel = (fs >= t0) & (fs <= t1)
        rsel = (rs >= t0) & (rs <= t1)
        fs, fv, rs, rv = fs[fsel], fv[fsel], rs[rsel], rv[rsel]
        order_f, order_r = np.argsort(fs, kind="stable"), np.argsort(rs, kind="stable")
        if np.any(order_f != np.arange(fs.size)) or np.any(order_r != np.arange(rs.size)):
            problems.append("out-of-order stamps")
            fs, fv, rs, rv = fs[order_f], fv[order_f], rs[order_r], rv[order_r]
        dup = int(np.sum(np.diff(fs) == 0) + np.sum(np.diff(rs) == 0))
        if dup:
            problems.append(f"{dup} duplicate stamp(s)")
        expected = round((t1 - t0) * 1e-9 * self.fs)
        dt = 1e9 / self.fs
        for name, s in (("front", fs), ("rear", rs)):
            if s.size < 2:
                problems.append(f"no {name}-axle samples in the crossing")
                continue
            gaps = np.diff(s) > 1.5 * dt
            if gaps.any():
                missing = int(np.sum(np.round(np.diff(s)[gaps] / dt) - 1))
                problems.append(f"{missing} {name}-axle sample(s) missing in {int(gaps.sum())} gap(s)")
            if s.size < expected - 1:
                problems.append(f"{name} axle: {s.size} samples, expected {expected}")
        if fs.size != rs.size or (fs.size and np.any(fs != rs)):
            problems.append(f"axle streams do not line up ({fs.size} front, {rs.size} rear samples)")
        for name, v in (("front", fv), ("rear", rv)):
            bad = int(np.count_nonzero(~np.isfinite(v)))
            if bad:
                problems.append(f"{bad} non-finite {name}-axle acceleration value(s) (NaN or inf)")
            finite = v[np.isfinite(v)]
            absurd = int(np.count_nonzero(np.abs(finite) > self.max_acceleration))
            if absurd:
                problems.append(
                    f"{absurd} {name}-axle acceleration(s) beyond ±{self.max_acceleration:.4g} m/s² "
                    f"(max |a| = {float(np.max(np.abs(finite))):.4g} m/s²)"
                )
        record = None
        ot, ox = odom
        if not problems:
            if np.any(np.diff(ox) <= 0):
                problems.append("odometry does not increase (zero or negative speed)")
            else:
                pos = np.interp(fs.astype(float), ot.astype(float), ox) - self.bridge_start
                try:
                    record = AxleRecord(
                        acceleration=np.stack([fv, rv], axis=1),
                        position=pos,
                        sampling_rate=self.fs,
                        t0=float(fs[0]) * 1e-9,
                    )
                except DataError as err:
                    problems.append(str(err))
        self.pending.append(
            AssembledCrossing(
                index=self._count,
                record=record,
                problems=tuple(problems),
                start_ns=int(fs[0]) if fs.size else int(t0),
                end_ns=int(fs[-1]) if fs.size else int(t1),
                samples=int(fs.size),
            )
        )
        self._count += 1

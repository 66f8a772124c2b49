"""Cut the live (or replayed) axle streams into bridge crossings, checking they are complete.

Fed with decoded Imu samples of both axles and odometry (front-axle road distance), a
:class:`CrossingAssembler` emits one :class:`AssembledCrossing` per pass over the bridge: the
samples from ``pre_roll`` seconds before the front axle reaches the entrance until ``post``
metres after the rear axle leaves, as an :class:`AxleRecord` in bridge coordinates (0 at the
entrance support). A crossing with missing or duplicated samples, axles that do not line up or
no usable odometry is emitted with its problems listed, never as if complete.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from .._validate import non_negative, positive
from ..errors import DataError
from ..identification.calibration.odometry import ODOMETRY_KNOT_SPACING, smooth_positions
from ..identification.record import AxleRecord
from .checks import (
    acceleration_problems,
    misaligned_axles,
    odometry_problems,
    ordered_samples,
    sample_problems,
    unfinished,
)
from .crossing import AssembledCrossing
from .messages import AXLE_FRAMES
from .serialized import SerializedInput
from .streams import RESTART_NS, Marks, Pass, Stream

__all__ = ["AssembledCrossing", "CrossingAssembler"]

TOO_CLOSE = "odometry of this pass starts too close to (or on) the bridge"


class CrossingAssembler(SerializedInput):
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
        Subtracted from the Imu z specific force [m/s²] (REP 145: +g at rest); an inverted
        sensor or data in g are recognised, corrected and noted (:mod:`~vbi_core.io.checks`).
    pre_roll : float
        Seconds kept before the front axle enters [s].
    approach : float
        Also keep this road before the entrance, or what there is [m] (approach-road calibration).
    post : float
        Metres after the rear axle has left the bridge before the crossing closes [m].
    min_post : float
        A pass that ends (or stops 1 s) ``min_post`` past the bridge is a crossing too [m].
    imu_timeout : float
        Seconds of odometry after the crossing closed to wait for late Imu samples [s].
    max_acceleration : float
        Largest plausible axle acceleration (gravity removed) [m/s²]; default 16 g, the range
        of common axle accelerometers. Larger values reject the crossing.
    odometry_knot_spacing : float
        The positions at the Imu stamps from the penalised cubic B-spline ``x(t)`` through the
        window's odometry messages, knots this far apart [s]
        (:func:`~vbi_core.identification.calibration.odometry.smooth_positions`); 0: linear interpolation.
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
        approach: float = 0.0,
        post: float = 0.5,
        min_post: float = 0.5,
        imu_timeout: float = 2.0,
        max_acceleration: float = 16.0 * 9.80665,
        odometry_knot_spacing: float = ODOMETRY_KNOT_SPACING,
    ) -> None:
        self.bridge_start = float(bridge_start)
        self.span = positive("span", span)
        self.wheelbase = positive("wheelbase", wheelbase)
        self.fs = positive("sampling_rate", sampling_rate)
        self.gravity = positive("gravity", gravity)
        self.pre_roll = non_negative("pre_roll", pre_roll)
        self.approach, self.post = non_negative("approach", approach), non_negative("post", post)
        self.min_post = min(non_negative("min_post", min_post), self.post)
        self.imu_timeout = non_negative("imu_timeout", imu_timeout)
        self.max_acceleration = positive("max_acceleration", max_acceleration)
        self.knot_spacing = non_negative("odometry_knot_spacing", odometry_knot_spacing)
        #: Imu samples discarded because no odometry placed them (bounded buffers).
        self.discarded = 0
        self._front, self._rear = Stream(), Stream()
        self._other_frames = (Marks(), Marks())  # :meth:`add_other_axle_frames`
        # passes: odometry of each pass (x restarts at every pass); the last is the open one
        self._passes: list[Pass] = [Pass()]
        self._odom_last: int | None = None
        self._count = 0
        self.pending: list[AssembledCrossing] = []

    # ------------------------------------------------------------------ feeding
    def add_imu(self, axle: int, stamps_ns: NDArray[np.int64], acceleration: NDArray[np.float64]) -> None:
        """Samples of axle 0 (front) or 1 (rear): stamps [ns], ``linear_acceleration`` (n, 3)."""
        if axle not in (0, 1):
            raise DataError(f"axle must be 0 (front) or 1 (rear), got {axle!r}")
        acc = np.asarray(acceleration, dtype=float)
        az = acc[:, 2] if acc.ndim == 2 else acc
        (self._front if axle == 0 else self._rear).add(np.asarray(stamps_ns), az)

    def add_other_axle_frames(self, axle: int, stamps_ns: NDArray[np.int64]) -> None:
        """Stamps of axle ``axle``'s messages with the other axle's frame id
        (:func:`~.packed.other_axle_stamps`): a crossing holding one is rejected. Another frame
        id (a second publisher's) is not checked."""
        if axle not in (0, 1):
            raise DataError(f"axle must be 0 (front) or 1 (rear), got {axle!r}")
        self._other_frames[axle].add((self._front, self._rear)[axle].epoch, stamps_ns)

    def add_odometry(
        self, stamps_ns: NDArray[np.int64], x: NDArray[np.float64], speed: NDArray[np.float64]
    ) -> None:
        """Odometry: stamps [ns], front-axle road distance [m], speed [m/s].

        A drop of the distance by more than 1 m starts a new pass; a stamp more than
        :data:`RESTART_NS` behind the last one (the clock restarted) starts a new pass of a new
        epoch, which only takes Imu samples of the matching epoch.
        """
        st = np.asarray(stamps_ns, dtype=np.int64)
        xs = np.asarray(x, dtype=float)
        start = 0
        for i in range(xs.size):
            cur = self._passes[-1]
            last = xs[i - 1] if i > start else cur.last_x
            last_t = int(st[i - 1]) if i > 0 else self._odom_last
            restart = last_t is not None and int(st[i]) < last_t - RESTART_NS
            if restart or xs[i] < last - 1.0:
                cur.add(st[start:i], xs[start:i])
                cur.closed = True
                self._passes.append(Pass(epoch=cur.epoch + int(restart)))
                start = i
        self._passes[-1].add(st[start:], xs[start:])
        if st.size:
            self._odom_last = int(st[-1])

    def held(self) -> int:
        """Samples held in the buffers (Imu of both axles and odometry): bounded at all times."""
        return self._front.held() + self._rear.held() + sum(p.stamps.held() for p in self._passes)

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

    def flush(self) -> tuple[list[AssembledCrossing], str]:
        """Close the open crossing now (the identifier's ``~/flush``) if its data suffice: the
        rear axle has left the bridge, even before ``post``. Returns the crossings and, when the
        open pass is on the bridge and does not suffice, what is missing (it then stays open)."""
        out = self.poll()
        p = self._passes[-1]
        t, x = p.arrays()
        exit_x = self.bridge_start + self.span + self.wheelbase
        if not p.done and t.size and self.bridge_start <= float(x.max()) < exit_x:
            rear = float(x.max()) - exit_x + self.span
            return out, f"rear axle at {rear:.1f} m, bridge ends at {self.span:g} m"
        min_post, self.min_post = self.min_post, 0.0
        try:
            return out + self.finish(), ""
        finally:
            self.min_post = min_post

    def on_bridge(self) -> bool:
        """The open pass has reached the bridge entrance and its crossing is not out yet (what
        :meth:`flush` would close)."""
        p = self._passes[-1]
        return not p.done and p.last_x >= self.bridge_start

    def _cut(self, final: bool = False) -> None:
        enter_x = self.bridge_start
        close_x = self.bridge_start + self.span + self.wheelbase + self.post
        while self._passes:
            p = self._passes[0]
            for stream in (self._front, self._rear):  # Imu of an older drive's clock is never used
                stream.chunks = [c for c in stream.chunks if c[0] >= p.epoch]
            t, x = p.arrays()
            reached = not p.done and t.size >= 2 and bool(np.any(x >= close_x))
            if not reached and not p.done and t.size >= 2:
                # the data end (or the vehicle stops 1 s) before `post` but `min_post` past the bridge
                short_x = close_x - self.post + self.min_post
                past = np.flatnonzero(x >= short_x)
                if past.size and (p.closed or final or t[-1] - t[past[0]] > 1e9) and past[-1] > 0:
                    close_x, reached = float(x.max()), True
            if not reached:
                if p.closed or (final and p is self._passes[-1]):
                    if not p.done and t.size and x.max() >= enter_x:
                        self._problem(t, unfinished(x))
                    self._passes.pop(0)
                    if not self._passes:
                        self._passes.append(Pass(epoch=p.epoch))
                        return
                    continue
                if t.size:
                    self._trim(p, t, x)
                elif len(self._passes) == 1:
                    self._trim_without_odometry()
                return
            k = int(np.argmax(x >= close_x))
            below = np.flatnonzero(x[:k] < enter_x)
            if not below.size:
                self._problem(
                    t, unfinished(x, "odometry of this pass starts too close to (or on) the bridge")
                )
                p.done = True
                continue
            e = int(below[-1])  # the last time the front axle passed the entrance before closing
            # stamps as integers: a float of an epoch stamp (~1.8e18 ns) is 256 ns coarse, and a
            # sample near the window's ends would be in or out of it by the epoch's rounding
            t_enter = _crossing_time(t, x, e, enter_x)
            t_close = _crossing_time(t, x, k - 1, close_x)
            t0 = t_enter - round(self.pre_roll * 1e9)
            fs, fv = self._front.take(p.epoch)
            rs, rv = self._rear.take(p.epoch)
            if self.approach > 0.0:  # the approach road, as much of it as odometry and Imu have
                far = np.flatnonzero(x[: e + 1] <= enter_x - self.approach)
                t_far = int(t[far[-1]]) if far.size else int(t[0])
                first = max([int(t[0])] + [int(s[0]) for s in (fs, rs) if s.size])
                t0 = min(t0, max(t_far, first))
            before = np.flatnonzero(t[: e + 1] <= t0)
            if not before.size:
                self._problem(t, TOO_CLOSE)
                p.done = True
                continue
            j = int(before[-1])  # the analysed window's odometry: j..k
            t_short = t_enter - round(self.pre_roll * 1e9)
            j_short = int(np.flatnonzero(t[: e + 1] <= t_short)[-1]) if t_short > t0 else j
            if not final and self._waiting(p, t, t_close, fs, rs):
                return
            short = (t_short, (t[j_short : k + 1], x[j_short : k + 1])) if j_short > j else None
            self._emit(t0, t_close, (t[j : k + 1], x[j : k + 1]), (fs, fv), (rs, rv), p.epoch, short)
            p.done = True
            self._drop_before(t_close, p.epoch)

    def _waiting(
        self, p: Pass, t: NDArray[np.int64], t_close: int, fs: NDArray[np.int64], rs: NDArray[np.int64]
    ) -> bool:
        """Wait for Imu samples lagging behind the odometry, but not for ever: samples that have
        not come ``imu_timeout`` seconds of odometry later (or after their clock restarted) are
        missing."""
        lagging = any(
            stream.epoch <= p.epoch and (not s.size or s[-1] < t_close)
            for stream, s in ((self._front, fs), (self._rear, rs))
        )
        if not lagging:
            return False
        if p is self._passes[-1]:
            return bool(int(t[-1]) < t_close + round(self.imu_timeout * 1e9))
        later = sum(float(np.ptp(q.arrays()[0])) for q in self._passes[1:] if q.arrays()[0].size)
        return later < self.imu_timeout * 1e9

    def _trim(self, p: Pass, t: NDArray[np.int64], x: NDArray[np.float64]) -> None:
        """Bounded memory on the open pass: far before the bridge, and once its crossing is
        emitted (driving on), only the last seconds of samples are kept."""
        if p.done or (x[-1] < self.bridge_start - 1.0 and len(self._passes) == 1):
            keep_s = self.pre_roll + 1.0
            if self.approach > 0.0 and not p.done:  # the approach road at the current speed
                v = float(x[-1] - x[0]) / max(float(t[-1] - t[0]) * 1e-9, 1e-9)
                keep_s += min(1.5 * self.approach / max(v, 0.5), 120.0)
            self._drop_before(int(t[-1]) - round(keep_s * 1e9), p.epoch)  # integers: epoch-free
            p.drop_before(int(t[-1]) - round(max(2.0, keep_s + 1.0) * 1e9))

    def _trim_without_odometry(self, keep_s: float = 10.0) -> None:
        """Imu arriving without any odometry: keep the last ``keep_s`` seconds only."""
        n_before = self._front.held() + self._rear.held()
        for stream, marks in zip((self._front, self._rear), self._other_frames, strict=True):
            s, _ = stream.take(stream.epoch)
            if s.size:
                for buffer in (stream, marks):
                    buffer.drop_before(int(s[-1]) - round(keep_s * 1e9), stream.epoch)
        self.discarded += n_before - (self._front.held() + self._rear.held())

    def _drop_before(self, t_ns: int, epoch: int) -> None:
        for buffer in (self._front, self._rear, *self._other_frames):
            buffer.drop_before(t_ns, epoch)

    def problem(self, reason: str) -> AssembledCrossing:
        """A crossing that could not be read at all (e.g. the rest of a damaged bag)."""
        self._count += 1
        return AssembledCrossing(self._count - 1, None, (reason,), 0, 0, 0)

    def _problem(self, t: NDArray[np.int64], reason: str) -> None:
        self.pending.append(AssembledCrossing(self._count, None, (reason,), int(t[0]), int(t[-1]), 0))
        self._count += 1

    def _emit(
        self,
        t0: int,
        t1: int,
        odom: tuple[NDArray[np.int64], NDArray[np.float64]],
        front: tuple[NDArray[np.int64], NDArray[np.float64]],
        rear: tuple[NDArray[np.int64], NDArray[np.float64]],
        epoch: int,
        short: tuple[int, tuple[NDArray[np.int64], NDArray[np.float64]]] | None = None,
    ) -> None:
        problems: list[str] = []
        notes: list[str] = []
        fs, fz = front
        rs, rz = rear
        fsel = (fs >= t0) & (fs <= t1)
        rsel = (rs >= t0) & (rs <= t1)
        for axle, marks in enumerate(self._other_frames):
            n_other = marks.count(epoch, t0, t1)
            if n_other:
                mine, other = AXLE_FRAMES[axle], AXLE_FRAMES[1 - axle]
                problems.append(
                    f"{n_other} {('front', 'rear')[axle]}-axle Imu message(s) carry frame_id {other!r}, the "
                    f"other axle's (the contract: {mine!r} on this topic): the two sensors' streams swapped?"
                )
        fs, fz, notes_f, problems_f = ordered_samples("front-axle Imu", fs[fsel], fz[fsel])
        rs, rz, notes_r, problems_r = ordered_samples("rear-axle Imu", rs[rsel], rz[rsel])
        notes += notes_f + notes_r
        problems += problems_f + problems_r
        expected = round((t1 - t0) * 1e-9 * self.fs)
        for name, s in (("front", fs), ("rear", rs)):
            problems += sample_problems(name, s, self.fs, expected)
        if fs.size != rs.size or (fs.size and np.any(fs != rs)):
            problems.append(misaligned_axles(fs, rs))
        values = []
        for name, z in (("front", fz), ("rear", rz)):
            v, corrected, wrong = acceleration_problems(name, z, self.gravity, self.max_acceleration)
            values.append(v)
            notes += corrected
            problems += wrong
        record = None
        ot, ox, notes_o, problems_o = ordered_samples("odometry", *odom)
        notes += notes_o
        problems += problems_o
        smooth = residual = None
        if fs.size >= 2 and not problems_o:  # noisy odometry: a smooth x(t)
            tf, to = (fs - ot[0]) * 1e-9, (ot - ot[0]) * 1e-9
            smooth = smooth_positions(to, ox, tf, knot_spacing=self.knot_spacing)
            inside = (to >= tf[0]) & (to <= tf[-1])
            if smooth is not None:  # its deviations at the odometry stamps the Imu spans
                residual = ox[inside] - np.interp(to[inside], tf, smooth)
        notes_o, problems_o = odometry_problems(ot, ox, residual=residual)
        notes += notes_o
        problems += problems_o
        if not problems:
            pos = np.interp((fs - ot[0]) * 1e-9, (ot - ot[0]) * 1e-9, ox) if smooth is None else smooth
            try:
                record = AxleRecord(
                    acceleration=np.stack(values, axis=1),
                    position=pos - self.bridge_start,
                    sampling_rate=self.fs,
                    t0=float(fs[0]) * 1e-9,
                )
            except DataError as err:
                problems.append(str(err))
        if problems and short is not None:  # the approach road is unusable: pre_roll only
            self._emit(short[0], t1, short[1], front, rear, epoch)
            note = f"approach road not usable ({'; '.join(problems)}): only pre_roll analysed"
            self.pending[-1] = dataclasses.replace(self.pending[-1], approach_note=note)
            return
        self.pending.append(
            AssembledCrossing(
                index=self._count,
                record=record,
                problems=tuple(problems),
                start_ns=int(fs[0]) if fs.size else int(t0),
                end_ns=int(fs[-1]) if fs.size else int(t1),
                samples=int(fs.size),
                notes=tuple(notes),
            )
        )
        self._count += 1


def _crossing_time(t: NDArray[np.int64], x: NDArray[np.float64], i: int, target: float) -> int:
    """The stamp [ns] at which ``x`` reaches ``target`` between odometry samples ``i`` and
    ``i + 1``, linearly interpolated, as an integer: the fraction of the step is taken of the
    step's integer length, so the result does not depend on the stamps' epoch."""
    frac = (target - float(x[i])) / (float(x[i + 1]) - float(x[i]))
    return int(t[i]) + round(frac * int(t[i + 1] - t[i]))

"""Plausibility checks of one crossing's streams, each returning what is wrong in words.

Used by :class:`~vbi_core.io.assembler.CrossingAssembler` on the analysed window only (from
``pre_roll`` before the front axle enters until the crossing closes): what happens elsewhere on
the drive (a stop before the bridge, driving on afterwards) does not matter to the crossing.
"""

from __future__ import annotations

import numpy as np
import scipy.ndimage
from numpy.typing import NDArray

__all__ = [
    "NOISE_OUTLIER",
    "ODOMETRY_NOISE_LIMIT",
    "RATE_TOLERANCE",
    "acceleration_problems",
    "misaligned_axles",
    "odometry_problems",
    "ordered_samples",
    "sample_problems",
    "specific_force",
    "unfinished",
]

#: Largest odometry noise [m] (robust standard deviation about the smoothed trajectory) whose
#: backward steps are accepted as noise (:func:`odometry_problems`). The intervals do not carry
#: the odometry's noise: on the 25 m bridge at 25 m/s, 200 Hz odometry, noise-free Imu, uniform
#: noise of σ 5.8 mm moved ξ by at most 0.8 % (3 seeds), of σ 2.9 cm by up to 3.7 % and of
#: σ 0.12 m by up to 16 %, each `ok` (session 35).
ODOMETRY_NOISE_LIMIT = 0.01

#: Largest deviation of an odometry position from its smoothed trajectory, in robust standard
#: deviations of them all, for backward steps to count as noise (:func:`odometry_problems`; the
#: largest of 2000 Gaussian deviations is 3.9 σ in one case of 10).
NOISE_OUTLIER = 6.0

#: Relative difference between the rate the Imu stamps show and the configured one that
#: rejects a crossing (a clock error of 0.1 % stretches the record by as much).
RATE_TOLERANCE = 1e-3


def specific_force(axle: str, z: NDArray[np.float64], gravity: float) -> tuple[NDArray[np.float64], str, str]:
    """Axle acceleration (gravity removed) from the Imu z specific force, with a note or a problem.

    REP 145: an Imu at rest reads ``+g`` on z. Over a crossing the axle's mean acceleration is
    tiny against ``g``, so the mean of z tells how the data were written. An inverted sensor
    (``−g``) or data in g (``1``) are unambiguous: corrected, and said in the note. Data whose
    gravity was already removed (``0``), or any other mean, are a problem: the sign and scale
    of the accelerations cannot be trusted.

    Returns
    -------
    acceleration, note, problem
        ``note`` and ``problem`` are empty when there is nothing to say.
    """
    finite = z[np.isfinite(z)]
    mean = float(np.mean(finite)) if finite.size else gravity
    where = f"{axle}-axle Imu z averages {mean:.4g} over the crossing"
    if abs(mean - gravity) <= 0.1 * gravity:
        return z - gravity, "", ""
    if abs(mean + gravity) <= 0.1 * gravity:
        note = f"{where} m/s² (−g: sensor upside down?); its sign was corrected"
        return -z - gravity, note, ""
    if abs(mean - 1.0) <= 0.05:
        note = f"{where} (data in g, not m/s²?); converted to m/s² with g = {gravity:g}"
        return z * gravity - gravity, note, ""
    if abs(mean) <= 0.5:
        problem = f"{where} m/s², expected +g = {gravity:g} m/s² at rest (REP 145): gravity already removed?"
    else:
        problem = f"{where} m/s², expected +g = {gravity:g} m/s² at rest (REP 145)"
    return z - gravity, "", problem


def sample_problems(name: str, stamps: NDArray[np.int64], fs: float, expected: int) -> list[str]:
    """Rate, gaps and count of one axle's (sorted) stamps in the window.

    The stamps may carry a driver's jitter about the sample clock (a sample stamped on arrival):
    the samples' offsets from a regular grid of the median step, median-filtered over
    :data:`_JITTER_WINDOW` samples, keep the clock's drift and a gap's jump of whole periods and
    lose the jitter. The gaps are those jumps, the rate the least-squares slope of the stamps
    against the samples' clock index. (Steps over 1.5× the median left out of a mean step were
    biased by jitter: σ 20 µs showed 8265.7 Hz for 8192, and 12 µs made false gaps.)"""
    if stamps.size < 2:
        return [f"no {name}-axle samples in the crossing"]
    steps = np.diff(stamps)
    period = float(np.median(steps))
    if not period > 0.0:
        return [f"{name}-axle Imu stamps do not advance (median step {period:g} ns)"]
    rel = (stamps - stamps[0]).astype(np.float64)
    raw = rel - period * np.arange(stamps.size)
    missing = _missing(raw, period)
    clock = np.arange(stamps.size) + np.concatenate([[0.0], np.cumsum(missing)])
    slope = float(np.polyfit(clock, rel, 1)[0])
    shown = 1e9 / slope if slope > 0.0 else float("inf")
    if abs(shown / fs - 1.0) > RATE_TOLERANCE:
        return [f"{name}-axle Imu stamps show {shown:.5g} Hz but sampling_rate is {fs:g} Hz"]
    out = []
    gaps = missing > 0.0
    if gaps.any():
        out.append(f"{int(missing.sum())} {name}-axle sample(s) missing in {int(gaps.sum())} gap(s)")
    if stamps.size < expected - 1:
        out.append(f"{name} axle: {stamps.size} samples, expected {expected}")
    return out


#: Samples over which :func:`sample_problems` median-filters the stamps' offsets (a driver's
#: jitter of σ drops to ~0.2 σ; a gap's jump is kept).
_JITTER_WINDOW = 33


def _missing(offset: NDArray[np.float64], period: float) -> NDArray[np.float64]:
    """Samples missing after each sample, (n − 1,), from the stamps' offsets [ns] from a grid of
    ``period``: where the median-filtered offsets move by a quarter period or more, the jump of
    the raw offsets' medians over :data:`_JITTER_WINDOW` samples each side, in whole periods (the
    filter spreads a jittered step over a few samples)."""
    n = offset.size
    out = np.zeros(max(n - 1, 0))
    if n <= 2:
        return out
    w = _JITTER_WINDOW
    smooth = scipy.ndimage.median_filter(offset, size=w, mode="nearest") if n > w else offset
    moved = np.flatnonzero(np.abs(np.diff(smooth)) >= 0.25 * period)
    if moved.size == 0:
        return out
    breaks = np.flatnonzero(np.diff(moved) > w) + 1
    for cluster in np.split(moved, breaks):
        a, b = int(cluster[0]), int(cluster[-1])
        before, after = offset[max(0, a - w + 1) : a + 1], offset[b + 1 : b + 1 + w]
        jump = round((float(np.median(after)) - float(np.median(before))) / period) if after.size else 0
        out[b] += max(jump, 0)
    return out


def ordered_samples(
    name: str, stamps: NDArray[np.int64], values: NDArray[np.float64]
) -> tuple[NDArray[np.int64], NDArray[np.float64], list[str], list[str]]:
    """One stream's samples in stamp order, exact repeats (the same stamp and value, e.g. a
    message recorded twice) dropped: ``(stamps, values, notes, problems)``. Samples that arrived
    out of stamp order are sorted (a note); one stamp with different values is a problem."""
    notes: list[str] = []
    order = np.argsort(stamps, kind="stable")
    late = int(np.count_nonzero(order != np.arange(stamps.size)))
    if late:
        notes.append(f"{late} {name} message(s) arrived out of stamp order: sorted by stamp")
        stamps, values = stamps[order], values[order]
    same = np.diff(stamps) == 0
    equal = (values[1:] == values[:-1]) | (np.isnan(values[1:]) & np.isnan(values[:-1]))
    repeat = same & equal
    if repeat.any():
        notes.append(f"{int(repeat.sum())} {name} message(s) repeated (same stamp and value): dropped")
        keep = np.r_[True, ~repeat]
        stamps, values = stamps[keep], values[keep]
        same = np.diff(stamps) == 0
    clash = int(np.count_nonzero(same))
    problems = [f"{clash} {name} stamp(s) repeated with different values"] if clash else []
    return stamps, values, notes, problems


def odometry_problems(
    t: NDArray[np.int64], x: NDArray[np.float64], *, residual: NDArray[np.float64] | None = None
) -> tuple[list[str], list[str]]:
    """Stamps and positions of the odometry in the window (in stamp order, repeats dropped:
    :func:`ordered_samples`): ``(notes, problems)``.

    Stamps must increase strictly. Positions too, unless they scatter as noise about the smooth
    trajectory the record's positions are taken from: ``residual``, the positions minus that
    trajectory at the odometry stamps (None where it does not increase strictly or smoothing is
    off). Backward steps and repeated positions are then the odometry's noise (a note) if its
    robust standard deviation (1.4826 · MAD) is at most :data:`ODOMETRY_NOISE_LIMIT` and no
    residual is beyond :data:`NOISE_OUTLIER` of them: a reading that freezes, or a vehicle that
    rolls back, leaves residuals of decimetres to metres beside millimetres of noise. So 5 mm
    of noise is accepted at 1 kHz, where it makes x go backwards, as it is at 200 Hz, where it
    does not."""
    notes: list[str] = []
    out = []
    bad_t = int(np.count_nonzero(np.diff(t) < 0))  # repeats: :func:`ordered_samples`
    if bad_t:
        out.append(f"odometry stamps out of order at {bad_t} message(s)")
    dx = np.diff(x)
    back = dx < 0
    still = int(np.count_nonzero(dx == 0))
    scatter = ""
    if (back.any() or still) and residual is not None and residual.size >= 8:
        dev = np.abs(residual - np.median(residual))
        sigma = 1.4826 * float(np.median(dev))
        if 0.0 < sigma <= ODOMETRY_NOISE_LIMIT and float(dev.max()) <= NOISE_OUTLIER * sigma:
            worst = float(-dx.min()) if back.any() else 0.0
            notes.append(
                f"odometry x is noisy (σ ≈ {sigma:.2g} m about its smoothed trajectory): it goes backwards "
                f"at {int(back.sum())} and stands still at {still} of {dx.size} steps (by up to {worst:.3g} "
                "m); the positions are the smoothed trajectory"
            )
            return notes, out
        scatter = (
            f"; it scatters by σ ≈ {sigma:.2g} m, at most {float(dev.max()):.2g} m, about its smoothed "
            f"trajectory (taken as noise: σ ≤ {ODOMETRY_NOISE_LIMIT:g} m, none beyond {NOISE_OUTLIER:g} σ)"
        )
    if back.any():
        runs = int(np.count_nonzero(np.diff(np.r_[0, back.astype(np.int8)]) == 1))
        if runs >= 3:
            out.append(
                f"odometry x is noisy: it goes backwards at {int(back.sum())} of {dx.size} steps, by up to "
                f"{float(-dx.min()):.3g} m{scatter or ' (x must increase along the drive)'}"
            )
        else:
            total = float(-dx[back].sum())
            out.append(f"odometry x goes backwards by {total:.3g} m (negative speed){scatter}")
    if still:
        out.append(f"odometry x stands still at {still} step(s) (zero speed){scatter}")
    return notes, out


def misaligned_axles(fs: NDArray[np.int64], rs: NDArray[np.int64]) -> str:
    """Why the two axles' stamps do not line up (the contract: the same stamps)."""
    common = np.intersect1d(fs, rs).size
    text = f"axle streams do not line up ({fs.size} front, {rs.size} rear samples, {common} stamps in common"
    if fs.size and rs.size and common < min(fs.size, rs.size):
        i = np.clip(np.searchsorted(rs, fs), 1, max(rs.size - 1, 1))
        near = np.where(np.abs(rs[i - 1] - fs) <= np.abs(rs[i] - fs), rs[i - 1], rs[i]) if rs.size > 1 else rs
        lag = np.asarray(near - fs, dtype=np.int64)  # the nearest rear stamp's, signed
        text += f"; the rear stamps {float(np.median(lag)) * 1e-3:+.4g} µs from the front's, median"
    return text + "): the contract gives both Imu streams the same stamps"


def acceleration_problems(
    axle: str, z: NDArray[np.float64], gravity: float, max_acceleration: float
) -> tuple[NDArray[np.float64], list[str], list[str]]:
    """The axle's acceleration from its Imu z (:func:`specific_force`), what was corrected (notes)
    and what rejects it: non-finite values, values beyond ``±max_acceleration`` [m/s²]."""
    v, note, problem = specific_force(axle, z, gravity)
    problems = [problem] if problem else []
    bad = int(np.count_nonzero(~np.isfinite(v)))
    if bad:
        problems.append(f"{bad} non-finite {axle}-axle acceleration value(s) (NaN or inf)")
    finite = v[np.isfinite(v)]
    absurd = int(np.count_nonzero(np.abs(finite) > max_acceleration))
    if absurd:
        problems.append(
            f"{absurd} {axle}-axle acceleration(s) beyond ±{max_acceleration:.4g} m/s² "
            f"(max |a| = {float(np.max(np.abs(finite))):.4g} m/s²)"
        )
    return v, [note] if note else [], problems


def unfinished(x: NDArray[np.float64], reason: str = "") -> str:
    """Why a pass with front-axle positions ``x`` [m] gave no crossing (``reason`` unless the
    odometry counts down)."""
    dx = np.diff(x)
    if dx.size >= 2 and np.median(dx) < 0:
        return (
            f"odometry x decreases (from {x[0]:.4g} to {x[-1]:.4g} m): a drive in the opposite "
            "direction? x must increase towards the bridge"
        )
    return reason or "the pass ended before the rear axle left the bridge"

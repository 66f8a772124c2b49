"""Plausibility checks of one crossing's streams, each returning what is wrong in words.

Used by :class:`~vbi_core.io.assembler.CrossingAssembler` on the analysed window only (from
``pre_roll`` before the front axle enters until the crossing closes): what happens elsewhere on
the drive (a stop before the bridge, driving on afterwards) does not matter to the crossing.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "RATE_TOLERANCE",
    "acceleration_problems",
    "odometry_problems",
    "sample_problems",
    "specific_force",
    "unfinished",
]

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
    """Rate, gaps and count of one axle's (sorted) stamps in the window."""
    if stamps.size < 2:
        return [f"no {name}-axle samples in the crossing"]
    steps = np.diff(stamps)
    median = float(np.median(steps))
    regular = steps[(steps > 0) & (steps < 1.5 * median)]  # gaps left out
    shown = 1e9 / float(np.mean(regular)) if regular.size else float("inf")
    if abs(shown / fs - 1.0) > RATE_TOLERANCE:
        return [f"{name}-axle Imu stamps show {shown:.5g} Hz but sampling_rate is {fs:g} Hz"]
    out = []
    dt = 1e9 / fs
    gaps = steps > 1.5 * dt
    if gaps.any():
        missing = int(np.sum(np.round(steps[gaps] / dt) - 1))
        out.append(f"{missing} {name}-axle sample(s) missing in {int(gaps.sum())} gap(s)")
    if stamps.size < expected - 1:
        out.append(f"{name} axle: {stamps.size} samples, expected {expected}")
    return out


def odometry_problems(t: NDArray[np.int64], x: NDArray[np.float64]) -> list[str]:
    """Stamps and positions of the odometry in the window: both must increase strictly."""
    out = []
    bad_t = int(np.count_nonzero(np.diff(t) <= 0))
    if bad_t:
        out.append(f"odometry stamps out of order or repeated at {bad_t} message(s)")
    dx = np.diff(x)
    back = dx < 0
    if back.any():
        runs = int(np.count_nonzero(np.diff(np.r_[0, back.astype(np.int8)]) == 1))
        if runs >= 3:
            out.append(
                f"odometry x is noisy: it goes backwards at {int(back.sum())} of {dx.size} steps, by up to "
                f"{float(-dx.min()):.3g} m (x must increase along the drive)"
            )
        else:
            out.append(f"odometry x goes backwards by {float(-dx[back].sum()):.3g} m (negative speed)")
    still = int(np.count_nonzero(dx == 0))
    if still:
        out.append(f"odometry x stands still at {still} step(s) (zero speed)")
    return out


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

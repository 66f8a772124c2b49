"""Road profiles: ISO 8608 random roughness, the paper's pothole, smooth roads, measured files.

A :class:`RoadProfile` is elevation [m] (positive up) sampled on a uniform grid of road distance
``x`` [m], where ``x = 0`` is the bridge entrance support. Between the samples it is a cubic
spline; its slope is that spline's derivative, so the elevation and its rate seen by a moving
wheel are consistent.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Literal

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from .._validate import finite_array, non_negative, positive
from ..errors import ConfigError, DataError

__all__ = [
    "ISO8608_CLASSES",
    "RoadClass",
    "RoadProfile",
    "iso8608_profile",
    "iso8608_psd",
    "load_profile",
    "pothole",
    "smooth_profile",
]

Float = np.float64
RoadClass = Literal["A", "B", "C", "D", "E", "F", "G", "H"]

#: Geometric-mean G_d(n0) [m³] of each ISO 8608 class at n0 = 0.1 cycle/m (A = 16e-6, ×4 per class).
ISO8608_CLASSES: dict[str, float] = {c: 16e-6 * 4.0**i for i, c in enumerate("ABCDEFGH")}
ISO8608_N0 = 0.1


@dataclass(frozen=True, eq=False)
class RoadProfile:
    """Elevation on a uniform grid.

    Parameters
    ----------
    x0 : float
        Road distance of the first sample [m].
    dx : float
        Grid spacing [m].
    elevation : ndarray, shape (n,)
        Elevation [m], positive up.
    """

    x0: float
    dx: float
    elevation: NDArray[Float]

    def __post_init__(self) -> None:
        positive("profile.dx", self.dx)
        elev = finite_array("profile.elevation", self.elevation, ndim=1)
        if elev.size < 2:
            raise DataError("profile.elevation needs at least 2 samples")
        object.__setattr__(self, "elevation", elev)

    @property
    def x(self) -> NDArray[Float]:
        """Grid positions [m], shape (n,)."""
        return self.x0 + self.dx * np.arange(self.elevation.size, dtype=np.float64)

    @property
    def x_end(self) -> float:
        """Last grid position [m]."""
        return self.x0 + self.dx * (self.elevation.size - 1)

    @cached_property
    def _spline(self) -> scipy.interpolate.CubicSpline:
        return scipy.interpolate.CubicSpline(self.x, self.elevation, extrapolate=False)

    def __call__(self, x: ArrayLike) -> NDArray[Float]:
        """Elevation at ``x`` [m] (cubic spline through the samples)."""
        return self._eval(x, 0)

    def slope(self, x: ArrayLike) -> NDArray[Float]:
        """``dr/dx`` at ``x`` [-]: the derivative of the spline of :meth:`__call__`."""
        return self._eval(x, 1)

    def _eval(self, x: ArrayLike, nu: int) -> NDArray[Float]:
        xs = np.asarray(x, dtype=float)
        if xs.size and (xs.min() < self.x0 - 1e-9 or xs.max() > self.x_end + 1e-9):
            raise DataError(
                f"road profile covers [{self.x0:g}, {self.x_end:g}] m; asked for "
                f"[{xs.min():g}, {xs.max():g}] m"
            )
        return np.asarray(self._spline(np.clip(xs, self.x0, self.x_end), nu), dtype=float)

    def __add__(self, other: RoadProfile) -> RoadProfile:
        """Sum of two profiles on this profile's grid."""
        return RoadProfile(self.x0, self.dx, self.elevation + other(self.x))

    def covers(self, lo: float, hi: float) -> bool:
        """Whether ``[lo, hi]`` lies within the profile."""
        return self.x0 <= lo and hi <= self.x_end

    def with_footprint(self, length: float = 0.24) -> RoadProfile:
        """Moving average over a tyre footprint of ``length`` [m], centred (odd sample count)."""
        half = round(positive("footprint", length) / (2.0 * self.dx))
        if half == 0:
            return self
        n = 2 * half + 1
        kernel = np.ones(n) / n
        padded = np.pad(self.elevation, (half, half), mode="edge")
        return RoadProfile(self.x0, self.dx, np.convolve(padded, kernel, mode="valid"))


def iso8608_psd(n: ArrayLike, road_class: str) -> NDArray[Float]:
    """ISO 8608 displacement PSD ``G_d(n) = G_d(n0) (n/n0)^-2`` [m³], ``n`` in cycle/m."""
    gd0 = _class_value(road_class)
    return gd0 * (np.asarray(n, dtype=float) / ISO8608_N0) ** -2.0


def iso8608_profile(
    road_class: str,
    x0: float,
    x1: float,
    *,
    seed: int,
    dx: float = 0.005,
    n_min: float = 0.01,
    n_max: float = 4.0,
) -> RoadProfile:
    """Random ISO 8608 profile on ``[x0, x1]``: a sum of cosines with uniform random phases.

    ``r(x) = Σ_k sqrt(2 G_d(n_k) Δn) cos(2π n_k (x - x0) + φ_k)`` over ``n_min ≤ n_k ≤ n_max``
    (ISO 8608:2016, annex; SPEC §1). The frequencies are the harmonics ``k Δn`` of the record
    length so the sum is evaluated exactly on the grid by one inverse FFT.

    Parameters
    ----------
    road_class : {"A", ..., "H"}
    x0, x1 : float
        Start and end of the profile [m].
    seed : int
        Seed of the phases; the same seed gives the same profile.
    dx : float
        Grid spacing [m]; must resolve ``n_max`` (``dx ≤ 1/(4 n_max)``).
    n_min, n_max : float
        Band of spatial frequencies [cycle/m].
    """
    gd0 = _class_value(road_class)
    positive("road.dx", dx)
    positive("road.n_min", n_min)
    if not n_max > n_min:
        raise ConfigError(f"road.n_max must be > road.n_min = {n_min:g} (got {n_max!r})")
    if dx > 1.0 / (4.0 * n_max):
        raise ConfigError(f"road.dx must be <= 1/(4 n_max) = {1 / (4 * n_max):g} m (got {dx!r})")
    if not x1 > x0:
        raise ConfigError(f"profile end must be > start {x0:g} m (got {x1!r})")
    # record long enough that the lowest band frequency is resolved by ≥ 10 harmonics
    length = max(x1 - x0, 10.0 / n_min)
    n_grid = int(np.ceil(length / dx))
    n_grid += n_grid % 2
    dn = 1.0 / (n_grid * dx)
    k = np.arange(n_grid // 2 + 1)
    n = k * dn
    band = (n >= n_min) & (n <= n_max)
    amp = np.zeros(n.size)
    amp[band] = np.sqrt(2.0 * gd0 * (n[band] / ISO8608_N0) ** -2.0 * dn)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * np.pi, n.size)
    spectrum = 0.5 * n_grid * amp * np.exp(1j * phase)
    elevation = np.fft.irfft(spectrum, n=n_grid)
    n_keep = int(np.floor((x1 - x0) / dx)) + 2
    return RoadProfile(x0, dx, elevation[:n_keep])


def smooth_profile(x0: float, x1: float, *, dx: float = 0.005) -> RoadProfile:
    """A perfectly smooth (zero) profile on ``[x0, x1]``."""
    n = int(np.floor((x1 - x0) / positive("road.dx", dx))) + 2
    return RoadProfile(x0, dx, np.zeros(n))


def pothole(
    x0: float,
    x1: float,
    *,
    end: float = -0.5,
    depth: float = 0.02,
    ramp: float = 0.1,
    flat: float = 0.1,
    dx: float = 0.005,
) -> RoadProfile:
    """The paper's pothole (section 4.8, after Cantero et al.) on an otherwise flat road.

    A ``ramp`` [m] linear descent to ``-depth`` [m], ``flat`` [m] at that depth and a ``ramp``
    back up, ending at road distance ``end`` [m] (default 0.5 m before the entrance support).
    """
    non_negative("pothole.depth", depth)
    positive("pothole.ramp", ramp)
    non_negative("pothole.flat", flat)
    prof = smooth_profile(x0, x1, dx=dx)
    x = prof.x
    start = end - 2.0 * ramp - flat
    knots_x = [start, start + ramp, start + ramp + flat, end]
    knots_y = [0.0, -depth, -depth, 0.0]
    return RoadProfile(x0, dx, np.interp(x, knots_x, knots_y, left=0.0, right=0.0))


def load_profile(path: str | Path, *, dx: float = 0.005) -> RoadProfile:
    """A measured profile from a text file of two columns: distance [m], elevation [m].

    Comma, semicolon or whitespace separated; lines starting with ``#`` are comments. Distances
    must be strictly increasing; the profile is resampled linearly onto a grid of ``dx`` [m].
    """
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as err:
        raise DataError(f"cannot read road profile file {str(p)!r}: {err.strerror}") from err
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        s = line.split("#", 1)[0].strip()
        if not s:
            continue
        parts = s.replace(",", " ").replace(";", " ").split()
        if len(parts) != 2:
            raise DataError(f"{p}:{lineno}: expected 2 columns (distance, elevation), got {len(parts)}")
        try:
            rows.append((float(parts[0]), float(parts[1])))
        except ValueError as err:
            raise DataError(f"{p}:{lineno}: not a number: {s!r}") from err
    if len(rows) < 2:
        raise DataError(f"{p}: a profile needs at least 2 rows (got {len(rows)})")
    data = np.array(rows)
    if not np.all(np.isfinite(data)):
        bad = np.flatnonzero(~np.all(np.isfinite(data), axis=1))[0]
        raise DataError(f"{p}: row {bad + 1} holds NaN or inf")
    if np.any(np.diff(data[:, 0]) <= 0.0):
        bad = int(np.flatnonzero(np.diff(data[:, 0]) <= 0.0)[0])
        raise DataError(
            f"{p}: distances must be strictly increasing (row {bad + 2}: "
            f"{data[bad + 1, 0]:g} m after {data[bad, 0]:g} m)"
        )
    positive("road.dx", dx)
    n = int(np.floor((data[-1, 0] - data[0, 0]) / dx)) + 1
    x = data[0, 0] + dx * np.arange(n)
    return RoadProfile(float(data[0, 0]), dx, np.interp(x, data[:, 0], data[:, 1]))


def _class_value(road_class: str) -> float:
    if road_class not in ISO8608_CLASSES:
        raise ConfigError(f"road.road_class must be one of {', '.join(ISO8608_CLASSES)} (got {road_class!r})")
    return ISO8608_CLASSES[road_class]

"""Bridges found by position (issue 26, item 2): where along the odometry the drive passed each
catalogued bridge's entrance, from ``sensor_msgs/NavSatFix`` fixes (``gps/fix``).

A drive may then start anywhere: the odometry's distance from the drive's start no longer has
to match the catalog's ``entrance``. For a bridge with ``latitude``/``longitude``, the fixes are
projected on a local east-north plane around its entrance (equirectangular: metres, exact to
1e-6 over a few hundred metres) and onto the direction of travel (the catalog's ``direction``
when given, else the track's own direction there); the moment the along-track coordinate
crosses zero within ``radius`` metres across the track is fitted by least squares over the
fixes within ``window`` metres (GNSS noise averages out), and the odometry at that moment is
the entrance's position in this drive's odometry frame. With a catalogued ``direction``, a
pass in another direction (beyond 60°) is not taken. The GNSS antenna is taken to be over the
front axle (its offset is what the calibration's bridge-position search absorbs, ±3 m).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..config.catalog import CatalogBridge
from .messages import NAVSAT_TYPE, header, typestore

__all__ = ["GNSS_TOPIC", "NAVSAT_TYPE", "GnssLocator", "decode_navsatfix", "encode_navsatfix", "local_metres"]

GNSS_TOPIC = "gps/fix"
EARTH_RADIUS = 6_371_008.8  # mean Earth radius [m]


def local_metres(
    lat: NDArray[np.float64], lon: NDArray[np.float64], lat0: float, lon0: float
) -> NDArray[np.float64]:
    """East and north of (lat0, lon0) [m], shape (n, 2) (equirectangular projection)."""
    east = np.radians(np.asarray(lon) - lon0) * math.cos(math.radians(lat0)) * EARTH_RADIUS
    north = np.radians(np.asarray(lat) - lat0) * EARTH_RADIUS
    return np.stack([east, north], axis=1)


def encode_navsatfix(stamp_ns: int, lat: float, lon: float, frame: str = "gps") -> bytes:
    """A serialised NavSatFix (status FIX, GPS service)."""
    ts = typestore()
    t = ts.types
    msg = t[NAVSAT_TYPE](
        header=header(stamp_ns, frame),
        status=t["sensor_msgs/msg/NavSatStatus"](status=0, service=1),
        latitude=float(lat),
        longitude=float(lon),
        altitude=0.0,
        position_covariance=np.zeros(9),
        position_covariance_type=0,
    )
    return bytes(ts.serialize_cdr(msg, NAVSAT_TYPE))


def decode_navsatfix(
    messages: Sequence[bytes | memoryview],
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64], int]:
    """Stamps [ns], latitudes, longitudes [deg] of the fixes with a fix (status >= 0, finite);
    and how many were skipped (malformed, no fix)."""
    ts = typestore()
    out: list[tuple[int, float, float]] = []
    for m in messages:
        try:
            msg: Any = ts.deserialize_cdr(bytes(m), NAVSAT_TYPE)
        except Exception:  # rosbags raises several types on malformed data
            continue
        if msg.status.status < 0 or not (math.isfinite(msg.latitude) and math.isfinite(msg.longitude)):
            continue
        stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        out.append((stamp, float(msg.latitude), float(msg.longitude)))
    return (
        np.array([o[0] for o in out], dtype=np.int64),
        np.array([o[1] for o in out]),
        np.array([o[2] for o in out]),
        len(messages) - len(out),
    )


class GnssLocator:
    """Finds the moment the drive passes each bridge's entrance from the fixes.

    Parameters
    ----------
    bridges : sequence of CatalogBridge
        Those with ``latitude`` and ``longitude``.
    radius : float
        Largest distance across the track from the entrance [m].
    window : float
        Fixes within this along-track distance of the entrance enter the fit [m].
    """

    def __init__(self, bridges: Sequence[CatalogBridge], *, radius: float, window: float = 15.0) -> None:
        self.bridges = [b for b in bridges if math.isfinite(b.latitude) and math.isfinite(b.longitude)]
        self.radius, self.window = float(radius), float(window)
        self._t: list[NDArray[np.int64]] = []
        self._lat: list[NDArray[np.float64]] = []
        self._lon: list[NDArray[np.float64]] = []
        self._found: dict[str, int] = {}  # bridge → last stamp located (one pass each until reset)

    def add(self, stamps_ns: NDArray[np.int64], lat: NDArray[np.float64], lon: NDArray[np.float64]) -> None:
        if stamps_ns.size:
            self._t.append(np.asarray(stamps_ns, dtype=np.int64))
            self._lat.append(np.asarray(lat, dtype=float))
            self._lon.append(np.asarray(lon, dtype=float))

    def _arrays(self) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
        if not self._t:
            return np.empty(0, dtype=np.int64), np.empty(0), np.empty(0)
        t, la, lo = np.concatenate(self._t), np.concatenate(self._lat), np.concatenate(self._lon)
        order = np.argsort(t, kind="stable")
        return t[order], la[order], lo[order]

    def located(self) -> list[tuple[str, int]]:
        """Bridges whose entrance the drive has passed (and left ``window`` behind) since the last
        call: ``(bridge id, stamp of the passage [ns])``."""
        t, lat, lon = self._arrays()
        out = []
        for b in self.bridges:
            if t.size < 3:
                break
            p = local_metres(lat, lon, b.latitude, b.longitude)
            d = np.hypot(p[:, 0], p[:, 1])
            near = np.flatnonzero(d <= self.window)
            if near.size < 3 or (b.id in self._found and t[near[-1]] <= self._found[b.id]):
                continue
            if d[-1] <= self.window:
                continue  # still near the entrance: wait until the drive has left it
            sel = near[t[near] > self._found.get(b.id, -(2**62))]
            if sel.size < 3:
                continue
            dp = p[sel[-1]] - p[sel[0]]
            track = dp / max(float(np.hypot(*dp)), 1e-9)  # the drive's direction near the entrance
            u = track
            if math.isfinite(b.direction):
                h = math.radians(b.direction)
                u = np.array([math.sin(h), math.cos(h)])  # east, north of the direction of travel
                if float(track @ u) < 0.5:  # more than 60 degrees off: another way over or past it
                    self._found[b.id] = int(t[sel[-1]])
                    continue
            along, across = p[sel] @ u, p[sel] @ np.array([-u[1], u[0]])
            tt = (t[sel] - t[sel[0]]) * 1e-9
            slope, icpt = np.polyfit(tt, along, 1)
            self._found[b.id] = int(t[sel[-1]])
            if slope <= 0.0 or float(np.median(np.abs(across))) > self.radius:
                continue  # driving the other way, or passing by
            if not (along.min() < 0.0 < along.max()):
                continue
            out.append((b.id, int(t[sel[0]] + round(-icpt / slope * 1e9))))
        keep_from = int(t[-1]) - 120 * 10**9 if t.size else 0
        if t.size:  # bounded: the last two minutes of fixes
            k = t >= keep_from
            self._t, self._lat, self._lon = [t[k]], [lat[k]], [lon[k]]
        return out

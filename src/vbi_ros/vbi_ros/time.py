"""Nanoseconds and seconds ↔ ``builtin_interfaces/msg/Time``: the one copy of the conversion.

``sec`` is the floor of the time in seconds and ``nanosec`` in [0, 1e9), as rclpy's
``Time.to_msg`` gives them (so a time before the epoch has a negative ``sec``).
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time

__all__ = ["NS_PER_S", "ns_from_time", "seconds_from_time", "time_from_ns", "time_from_seconds"]

NS_PER_S = 1_000_000_000


def time_from_ns(ns: int) -> Time:
    """``Time`` of an integer number of nanoseconds."""
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def time_from_seconds(t_s: float) -> Time:
    """``Time`` of ``t_s`` seconds, rounded to the nanosecond; a non-finite time gives ``Time()``
    (zero: unknown)."""
    if not math.isfinite(t_s):
        return Time()
    return time_from_ns(round(t_s * NS_PER_S))


def ns_from_time(stamp: Time) -> int:
    """Integer nanoseconds of a ``Time``."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def seconds_from_time(stamp: Time) -> float:
    """Seconds of a ``Time``."""
    return ns_from_time(stamp) / NS_PER_S

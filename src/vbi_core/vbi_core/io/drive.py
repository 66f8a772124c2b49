"""A simulated drive as the serialised messages of the topic contract (SPEC §4)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..simulation.crossing import Crossing
from .messages import AXLE_FRAMES, encode_imu, encode_odometry, header, typestore

__all__ = ["DriveMessages", "drive_messages"]


@dataclass(frozen=True, eq=False)
class DriveMessages:
    """A simulated drive as serialised messages, ready to publish or record.

    Attributes
    ----------
    stamps_ns : (n,) sample times [ns]
    front, rear : n serialised Imu messages each
    odom_index : (m,) sample indices at which odometry (and truth, clock) is published
    odom : m serialised Odometry messages
    midspan : m serialised Vector3Stamped (z = midspan displacement [m], positive up)
    true_damping : float
    """

    stamps_ns: Any
    front: list[bytes]
    rear: list[bytes]
    odom_index: Any
    odom: list[bytes]
    midspan: list[bytes]
    true_damping: float


def drive_messages(
    crossing: Crossing, *, bridge_start: float, t0_ns: int = 0, odom_rate: float = 100.0
) -> DriveMessages:
    """Serialise a simulated :class:`~vbi_core.simulation.crossing.Crossing` for the topic contract.

    Stamps start at ``t0_ns``; odometry x is the distance from the start of the drive, so the
    bridge entrance is at ``x = bridge_start`` [m].
    """
    sc = crossing.scenario
    fs = sc.sampling_rate
    stamps = t0_ns + np.round(crossing.time * 1e9).astype(np.int64)
    g = sc.gravity
    var = crossing.noise_sigma**2
    acc = crossing.measured_acceleration
    front = encode_imu(stamps, g + acc[:, 0], AXLE_FRAMES[0], variance=float(var[0]))
    rear = encode_imu(stamps, g + acc[:, 1], AXLE_FRAMES[1], variance=float(var[1]))
    step = max(1, round(fs / odom_rate))
    idx = np.arange(0, stamps.size, step)
    if idx[-1] != stamps.size - 1:
        idx = np.r_[idx, stamps.size - 1]
    x_road = crossing.position + bridge_start
    speed = crossing.speed
    odom = [encode_odometry(int(stamps[i]), float(x_road[i]), float(speed[i])) for i in idx]
    ts = typestore()
    t = ts.types
    mids = []
    for i in idx:
        msg = t["geometry_msgs/msg/Vector3Stamped"](
            header=header(int(stamps[i]), "bridge"),
            vector=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=float(crossing.midspan_displacement[i])),
        )
        mids.append(bytes(ts.serialize_cdr(msg, "geometry_msgs/msg/Vector3Stamped")))
    return DriveMessages(stamps, front, rear, idx, odom, mids, sc.bridge.damping_ratio)

"""ROS 2 message types and CDR encoding/decoding of the pipeline's streams, without rclpy.

The topic contract is SPEC §4. Imu messages follow REP 145: ``linear_acceleration`` is the
specific force in the sensor frame, z up, so an axle at rest reads ``+g`` on z;
``orientation_covariance[0] = -1`` (no orientation) and ``angular_velocity_covariance[0] = -1``
(no gyro). Encoding and decoding of the 8192 Hz streams work on whole batches with numpy: every
message of one frame id has the same CDR layout, so a template is patched at fixed offsets.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import cache
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from ..errors import DataError

__all__ = [
    "AXLE_FRAMES",
    "ESTIMATE_TYPE",
    "GLOBAL_TOPICS",
    "IMU_TYPE",
    "NAVSAT_TYPE",
    "ODOM_TYPE",
    "TOPICS",
    "decode_imu",
    "decode_imu_lenient",
    "decode_odometry",
    "decode_odometry_lenient",
    "definition_difference",
    "encode_imu",
    "encode_imu_rows",
    "encode_odometry",
    "header_stamp_ns",
    "topic_name",
    "typestore",
]

IMU_TYPE = "sensor_msgs/msg/Imu"
ODOM_TYPE = "nav_msgs/msg/Odometry"
ESTIMATE_TYPE = "vbi_interfaces/msg/DampingEstimate"
BRIDGE_ESTIMATE_TYPE = "vbi_interfaces/msg/BridgeEstimate"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
PATH_TYPE = "nav_msgs/msg/Path"
DIAGNOSTICS_TYPE = "diagnostic_msgs/msg/DiagnosticArray"
FLOAT64_TYPE = "std_msgs/msg/Float64"
VECTOR_STAMPED_TYPE = "geometry_msgs/msg/Vector3Stamped"
NAVSAT_TYPE = "sensor_msgs/msg/NavSatFix"

#: The Imu frame ids of the topic contract (SPEC §4), front (axle 1) then rear (axle 2): a
#: stream carrying the other axle's is the other sensor's (:func:`~.packed.other_axle_stamps`).
AXLE_FRAMES = ("axle_front", "axle_rear")

#: Topic (relative to the namespace, default ``/vbi``) → message type.
TOPICS: dict[str, str] = {
    "axle_front/imu": IMU_TYPE,
    "axle_rear/imu": IMU_TYPE,
    "odom": ODOM_TYPE,
    "damping_estimate": ESTIMATE_TYPE,
    "bridge_estimate": BRIDGE_ESTIMATE_TYPE,
    "road_profile/front": PATH_TYPE,
    "road_profile/rear": PATH_TYPE,
    "truth/damping": FLOAT64_TYPE,
    "truth/midspan_displacement": VECTOR_STAMPED_TYPE,
    "gps/fix": NAVSAT_TYPE,  # optional (SPEC §4): a GNSS driver's, where bridges are found by position
}

#: Absolute topics of the pipeline (outside its namespace) → message type: the data's clock and
#: the nodes' 1 Hz status, where diagnostic_aggregator and rqt_robot_monitor look.
GLOBAL_TOPICS: dict[str, str] = {"/clock": CLOCK_TYPE, "/diagnostics": DIAGNOSTICS_TYPE}


def topic_name(namespace: str, name: str) -> str:
    """Full topic name of a pipeline topic: ``topic_name("/vbi", "odom")`` is ``/vbi/odom``."""
    return f"{namespace.rstrip('/')}/{name}"


def header_stamp_ns(data: bytes | memoryview) -> int:
    """Stamp [ns] of a serialised (CDR little endian) message whose first field is a
    ``builtin_interfaces/Time`` or a ``std_msgs/Header`` (Imu, Odometry, Clock, …)."""
    sec = int.from_bytes(data[4:8], "little", signed=True)
    return sec * 1_000_000_000 + int.from_bytes(data[8:12], "little")


@cache
def typestore() -> Typestore:
    """ROS 2 Jazzy types plus the ``vbi_interfaces`` messages."""
    store = get_typestore(Stores.ROS2_JAZZY)
    for msgtype in (ESTIMATE_TYPE, BRIDGE_ESTIMATE_TYPE):
        name = msgtype.rsplit("/", 1)[1]
        text = (resources.files("vbi_core") / "data" / f"{name}.msg").read_text()
        store.register(get_types_from_msg(text, msgtype))
    return store


def _field_type(spec: Any) -> str:
    """A rosbags field type as a ``.msg`` file writes it: ``float64[9]``, ``std_msgs/msg/Header``."""
    kind, detail = spec
    if kind == Nodetype.BASE:
        name, bound = detail
        return f"{name}<={bound}" if bound else str(name)
    if kind == Nodetype.NAME:
        return str(detail)
    inner, count = detail
    if kind == Nodetype.ARRAY:
        return f"{_field_type(inner)}[{count}]"
    return f"{_field_type(inner)}[<={count}]" if count else f"{_field_type(inner)}[]"


def definition_difference(theirs: Mapping[str, Any], msgtype: str) -> str:
    """How the message definitions ``theirs`` (type name → rosbags field definitions, as a bag's
    schema parses) describe ``msgtype`` and the types it holds otherwise than
    :func:`typestore` does, in words; empty when they agree (on the fields, which make the wire
    format; types ``theirs`` does not define are taken as ours)."""
    ours = typestore().fielddefs
    todo, seen = [msgtype], set()
    while todo:
        name = todo.pop()
        seen.add(name)
        if name not in theirs or name not in ours:
            continue
        mine = [(f, _field_type(spec)) for f, spec in ours[name][1]]
        other = [(f, _field_type(spec)) for f, spec in theirs[name][1]]
        if mine != other:
            have, want = dict(other), dict(mine)
            said = [f"no field {f} ({t})" for f, t in mine if f not in have]
            said += [f"field {f} ({t}) that {name} has not" for f, t in other if f not in want]
            said += [f"field {f} is {have[f]}, expected {t}" for f, t in mine if f in have and have[f] != t]
            fields = ", ".join(f"{t} {f}" for f, t in other)
            if len(said) > 3:  # another message altogether
                return f"{name} has the fields {fields}; expected " + ", ".join(f"{t} {f}" for f, t in mine)
            return (
                f"{name}: " + ("; ".join(said) or "its fields in another order") + f" (its fields: {fields})"
            )
        for _, spec in ours[name][1]:
            inner: Any = spec
            while inner[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE):
                inner = inner[1][0]
            if inner[0] == Nodetype.NAME and inner[1] not in seen:
                todo.append(str(inner[1]))
    return ""


def _imu_message(frame_id: str, variance: float) -> Any:
    ts = typestore()
    t = ts.types
    zero9 = np.zeros(9)
    return t[IMU_TYPE](
        header=t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id=frame_id
        ),
        orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=np.r_[-1.0, np.zeros(8)],
        angular_velocity=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
        angular_velocity_covariance=np.r_[-1.0, np.zeros(8)],
        linear_acceleration=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
        linear_acceleration_covariance=zero9 if variance <= 0 else np.diag([variance] * 3).ravel(),
    )


def _imu_offsets(frame_len: int) -> tuple[int, int]:
    """Byte offsets of ``orientation`` and ``linear_acceleration`` for a frame id of that length."""
    end = 16 + frame_len + 1  # 4 encapsulation + 8 stamp + 4 length + chars + NUL
    start = 4 + ((end - 4 + 7) // 8) * 8  # doubles align to 8 from the end of the 4-byte header
    return start, start + 200


def encode_imu_rows(
    stamps_ns: NDArray[np.int64],
    specific_force_z: NDArray[np.float64],
    frame_id: str,
    *,
    variance: float = 0.0,
) -> NDArray[np.uint8]:
    """Serialised ``sensor_msgs/Imu`` (CDR little endian), one per sample, as the rows of one
    contiguous array (every message of a frame id has the same size): row ``i`` is sample
    ``i``'s message; ``rows.reshape(-1)`` with offsets ``arange(n + 1) * rows.shape[1]`` is the
    packed form that :func:`decode_imu_packed` reads.

    Parameters
    ----------
    stamps_ns : ndarray of int, shape (n,)
        Sample times [ns].
    specific_force_z : ndarray, shape (n,)
        ``g + a_z`` [m/s²] (REP 145: +g at rest).
    frame_id : str
    variance : float
        ``linear_acceleration_covariance`` diagonal [(m/s²)²] (0 = unknown).

    Returns
    -------
    ndarray of uint8, shape (n, message size)
    """
    template = typestore().serialize_cdr(_imu_message(frame_id, variance), IMU_TYPE)
    n = stamps_ns.size
    buf = np.tile(np.frombuffer(template, dtype=np.uint8), (n, 1))
    sec, nsec = np.divmod(stamps_ns.astype(np.int64), 1_000_000_000)
    buf[:, 4:8] = sec.astype("<i4").view(np.uint8).reshape(n, 4)
    buf[:, 8:12] = nsec.astype("<u4").view(np.uint8).reshape(n, 4)
    _, acc = _imu_offsets(len(frame_id))
    z = np.ascontiguousarray(specific_force_z, dtype="<f8")
    buf[:, acc + 16 : acc + 24] = z.view(np.uint8).reshape(n, 8)
    return buf


def encode_imu(
    stamps_ns: NDArray[np.int64],
    specific_force_z: NDArray[np.float64],
    frame_id: str,
    *,
    variance: float = 0.0,
) -> list[bytes]:
    """Serialised ``sensor_msgs/Imu`` (CDR little endian), one per sample: the rows of
    :func:`encode_imu_rows` (same parameters) as ``bytes``."""
    return [
        row.tobytes() for row in encode_imu_rows(stamps_ns, specific_force_z, frame_id, variance=variance)
    ]


def _decode_imu_rows(raw: NDArray[np.uint8], stamps: NDArray[np.int64], acc: NDArray[np.float64]) -> None:
    """Decode messages of one size, the rows of ``raw``, into ``stamps`` and ``acc`` (same rows)."""
    size = raw.shape[1]
    if size < 28 or np.any(raw[:, 1] != 1):
        raise DataError(f"not a little-endian CDR sensor_msgs/Imu ({size} bytes)")
    frame_len = raw[:, 12:16].copy().view("<u4")[:, 0].astype(np.int64) - 1
    # frame ids of different lengths can pad to the same size (axle_front, axle_front1):
    # each length has its own layout
    lengths = np.unique(frame_len)
    for n_frame in lengths:
        sel = slice(None) if lengths.size == 1 else frame_len == n_frame
        _, off = _imu_offsets(int(n_frame))
        if off + 24 + 72 != size:
            raise DataError(f"not a sensor_msgs/Imu: {size} bytes, expected {off + 96}")
        rows = raw[sel]
        sec = rows[:, 4:8].copy().view("<i4")[:, 0].astype(np.int64)
        nsec = rows[:, 8:12].copy().view("<u4")[:, 0].astype(np.int64)
        stamps[sel] = sec * 1_000_000_000 + nsec
        acc[sel] = rows[:, off : off + 24].copy().view("<f8")


def decode_imu(
    messages: Sequence[bytes | memoryview], *, check_finite: bool = True
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Stamps [ns] and ``linear_acceleration`` (n, 3) [m/s²] of serialised Imu messages.

    Raises
    ------
    DataError
        A message that is not a little-endian CDR ``sensor_msgs/Imu``, or (``check_finite``)
        a NaN or infinite acceleration.
    """
    n = len(messages)
    stamps = np.empty(n, dtype=np.int64)
    acc = np.empty((n, 3))
    if n == 0:
        return stamps, acc
    by_len: dict[int, list[int]] = {}
    for i, m in enumerate(messages):
        by_len.setdefault(len(m), []).append(i)
    for size, idx in by_len.items():
        raw = np.frombuffer(b"".join(bytes(messages[i]) for i in idx), dtype=np.uint8).reshape(len(idx), size)
        s, a = np.empty(len(idx), dtype=np.int64), np.empty((len(idx), 3))
        _decode_imu_rows(raw, s, a)
        stamps[idx], acc[idx] = s, a
    _check_finite(acc, check_finite)
    return stamps, acc


def _check_finite(acc: NDArray[np.float64], check: bool) -> None:
    if check and not np.all(np.isfinite(acc)):
        raise DataError(f"{int(np.count_nonzero(~np.isfinite(acc)))} non-finite acceleration value(s)")


def header(stamp_ns: int, frame_id: str) -> Any:
    """A rosbags ``std_msgs/Header`` stamped ``stamp_ns`` [ns]."""
    t = typestore().types
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return t["std_msgs/msg/Header"](
        stamp=t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=frame_id
    )


def encode_odometry(stamp_ns: int, x: float, speed: float) -> bytes:
    """Serialised ``nav_msgs/Odometry``: front-axle road distance [m] and speed [m/s]."""
    ts = typestore()
    t = ts.types
    msg = t[ODOM_TYPE](
        header=header(stamp_ns, "odom"),
        child_frame_id=AXLE_FRAMES[0],
        pose=t["geometry_msgs/msg/PoseWithCovariance"](
            pose=t["geometry_msgs/msg/Pose"](
                position=t["geometry_msgs/msg/Point"](x=float(x), y=0.0, z=0.0),
                orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            ),
            covariance=np.zeros(36),
        ),
        twist=t["geometry_msgs/msg/TwistWithCovariance"](
            twist=t["geometry_msgs/msg/Twist"](
                linear=t["geometry_msgs/msg/Vector3"](x=float(speed), y=0.0, z=0.0),
                angular=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
            ),
            covariance=np.zeros(36),
        ),
    )
    return bytes(ts.serialize_cdr(msg, ODOM_TYPE))


def decode_odometry(
    messages: Sequence[bytes | memoryview],
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """Stamps [ns], positions [m] and speeds [m/s] of serialised Odometry messages."""
    ts = typestore()
    n = len(messages)
    stamps = np.empty(n, dtype=np.int64)
    x = np.empty(n)
    v = np.empty(n)
    for i, m in enumerate(messages):
        try:
            msg: Any = ts.deserialize_cdr(bytes(m), ODOM_TYPE)
        except Exception as err:  # rosbags raises assorted errors on malformed CDR
            raise DataError(f"not a nav_msgs/Odometry message: {err}") from err
        stamps[i] = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        x[i] = msg.pose.pose.position.x
        v[i] = msg.twist.twist.linear.x
        if not (np.isfinite(x[i]) and np.isfinite(v[i])):
            raise DataError(f"odometry with a non-finite position or speed ({x[i]!r}, {v[i]!r})")
    return stamps, x, v


def decode_imu_lenient(
    messages: Sequence[bytes | memoryview],
) -> tuple[NDArray[np.int64], NDArray[np.float64], int]:
    """:func:`decode_imu` for live or recorded streams: malformed messages are skipped and
    counted (their samples then show as missing), non-finite values are kept (the crossing that
    holds them is rejected by :class:`~vbi_core.assembler.CrossingAssembler`).

    Returns stamps [ns], ``linear_acceleration`` (n, 3) [m/s²] and the number skipped.
    """
    try:
        s, a = decode_imu(messages, check_finite=False)
        return s, a, 0
    except DataError:
        good = [m for m in messages if _imu_ok(m)]
        s, a = decode_imu(good, check_finite=False)
        return s, a, len(messages) - len(good)


def _imu_ok(m: bytes | memoryview) -> bool:
    try:
        decode_imu([m], check_finite=False)
    except DataError:
        return False
    return True


def decode_odometry_lenient(
    messages: Sequence[bytes | memoryview],
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64], int]:
    """:func:`decode_odometry` skipping (and counting) malformed or non-finite messages."""
    out: list[tuple[int, float, float]] = []
    for m in messages:
        try:
            s, x, v = decode_odometry([m])
        except DataError:
            continue
        out.append((int(s[0]), float(x[0]), float(v[0])))
    stamps = np.array([o[0] for o in out], dtype=np.int64)
    return stamps, np.array([o[1] for o in out]), np.array([o[2] for o in out]), len(messages) - len(out)

"""The identifier's outputs as ROS messages: the estimate, the fused estimate, the road profiles."""

from __future__ import annotations

import math
from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path

from vbi_core.identification import DampingEstimate as Estimate
from vbi_core.identification.combine import CombinedEstimate
from vbi_core.identification.profiles import estimated_profiles
from vbi_core.io.assembler import AssembledCrossing
from vbi_core.pipeline.config import PipelineConfig
from vbi_interfaces.msg import BridgeEstimate, DampingEstimate
from vbi_ros.time import time_from_ns, time_from_seconds

__all__ = [
    "BRIDGE_FRAME",
    "bridge_id",
    "bridge_message",
    "crossing_end",
    "profile_paths",
    "publish_profiles",
    "to_message",
]

#: Frame of the estimate and the road profiles: x = 0 at the bridge's entrance support.
BRIDGE_FRAME = "bridge"
#: Poses per published road profile at most (the record decimated to this).
PROFILE_POSES = 2000
STATUS = {
    "ok": DampingEstimate.STATUS_OK,
    "low_confidence": DampingEstimate.STATUS_LOW_CONFIDENCE,
    "rejected": DampingEstimate.STATUS_REJECTED,
    "model_mismatch": DampingEstimate.STATUS_MODEL_MISMATCH,
}


def bridge_id(cfg: PipelineConfig) -> str:
    """The configured bridge's name, e.g. ``bridge_15m`` (without a catalog)."""
    return cfg.default_bridge_id


def crossing_end(est: Estimate, crossing: AssembledCrossing | None) -> Time:
    """The crossing's end on the data's clock: the rear axle leaving the bridge, else the last
    sample of the record, else zero (unknown)."""
    if math.isfinite(est.exit_time):
        return time_from_seconds(est.exit_time)
    return time_from_ns(crossing.end_ns) if crossing is not None else Time()


def to_message(est: Estimate, crossing: AssembledCrossing | None, bridge: str) -> DampingEstimate:
    """The ROS message of a :class:`vbi_core.DampingEstimate`."""
    msg = DampingEstimate()
    msg.header.stamp = crossing_end(est, crossing)
    msg.header.frame_id = BRIDGE_FRAME
    msg.bridge_id = bridge
    msg.crossing_index = crossing.index if crossing else 0
    msg.crossing_start = time_from_seconds(est.enter_time)
    msg.crossing_end = msg.header.stamp
    msg.speed = float(est.speed)
    msg.samples = crossing.samples if crossing else 0
    msg.damping = float(est.damping)
    msg.damping_refined = float(est.damping_refined)
    msg.stiffness_factor = math.nan
    msg.std = float(est.std)
    msg.interval_low, msg.interval_high = (float(v) for v in est.interval)
    msg.noise_front, msg.noise_rear = (float(v) for v in est.noise)
    msg.grid = [float(v) for v in est.grid]
    msg.error = [float(v) for v in est.error]
    msg.depth = float(est.depth)
    msg.sharpness = float(est.sharpness)
    msg.dynamic_fraction = float(est.dynamic_fraction)
    cal = est.calibration
    msg.calibration_k1_factor = float(cal.k1_factor)
    msg.calibration_k2_factor = float(cal.k2_factor)
    msg.calibration_c1_factor = float(cal.c1_factor)
    msg.calibration_c2_factor = float(cal.c2_factor)
    msg.calibration_distance_factor = float(cal.distance_factor)
    msg.calibration_entrance_offset = float(cal.entrance_offset)
    msg.calibration_time_offset = float(cal.time_offset)
    msg.calibration_approach_residual = float(cal.approach_residual)
    msg.calibration_status = str(cal.status)
    msg.calibration_reason = str(cal.reason)
    msg.status = STATUS[est.status]
    msg.reason = est.reason
    return msg


def profile_paths(
    crossing: AssembledCrossing, est: Estimate, cfg: PipelineConfig
) -> tuple[Path, Path] | None:
    """The road profiles estimated under the front and the rear wheel at the identified damping,
    as two ``nav_msgs/Path`` (x = road position [m], z = elevation [m], frame ``bridge``, each
    pose stamped with its sample time); ``None`` when there is nothing to show."""
    if crossing.record is None or not math.isfinite(est.damping_refined):
        return None
    sc = cfg.scenario
    prof = estimated_profiles(
        crossing.record,
        sc.vehicle,
        cfg.bridge_for(crossing.bridge_id),
        est.damping_refined,
        options=cfg.identification_options(),
    )
    times = crossing.record.time
    step = max(1, -(-times.size // PROFILE_POSES))
    stamp = crossing_end(est, crossing)
    out = []
    for axle in (0, 1):
        path = Path()
        path.header.stamp = stamp
        path.header.frame_id = BRIDGE_FRAME
        for i in range(0, times.size, step):
            pose = PoseStamped()
            pose.header.stamp = time_from_seconds(float(times[i]))
            pose.header.frame_id = BRIDGE_FRAME
            pose.pose.position.x = float(prof.position[i, axle])
            pose.pose.position.z = float(prof.profile[i, axle])
            pose.pose.orientation.w = 1.0
            path.poses.append(pose)
        out.append(path)
    return out[0], out[1]


def publish_profiles(
    pubs: tuple[Any, Any], crossing: AssembledCrossing, est: Estimate, cfg: PipelineConfig, logger: Any
) -> None:
    """Publish the road profiles of :func:`profile_paths` on the front and rear publishers; a
    failure is logged (the estimate is out; a plot must not stop the node)."""
    try:
        paths = profile_paths(crossing, est, cfg)
    except Exception as err:
        logger.error(f"road profiles failed: {err!r}")
        return
    if paths is not None:
        for pub, path in zip(pubs, paths, strict=True):
            pub.publish(path)


def bridge_message(comb: CombinedEstimate, bridge: str, stamp: Time) -> BridgeEstimate:
    """The running joint estimate of the crossings: their likelihoods fused, outliers left out
    (:class:`vbi_core.identification.fusion.Fusion`)."""
    msg = BridgeEstimate()
    msg.header.stamp = stamp
    msg.header.frame_id = BRIDGE_FRAME
    msg.bridge_id = bridge
    msg.damping = float(comb.damping)
    msg.interval_low, msg.interval_high = (float(v) for v in comb.interval)
    msg.std = float(comb.std)
    msg.spread = float(comb.spread)
    msg.n_used = int(comb.n_used)
    msg.n_low_confidence = int(comb.n_low_confidence)
    msg.n_rejected = int(comb.n_rejected)
    return msg

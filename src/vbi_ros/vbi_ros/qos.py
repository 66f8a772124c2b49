"""Every QoS profile of the topic contract (SPEC §4), defined once for publishers and subscribers.

- :data:`SENSOR_QOS`: the axle Imu streams (one message per sample, 8192 Hz), and what the
  recorder and player use for every stream;
- :data:`ODOM_QOS`: odometry and the other 100 Hz streams (midspan displacement);
- :data:`LATCHED_QOS`: outputs kept for late joiners (estimates, diagnostics, the simulator's
  ground truth): a recorder that matched after the first crossing still gets them;
- :data:`CLOCK_QOS`: ``/clock`` (sim time).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ["CLOCK_QOS", "LATCHED_QOS", "LATCHED_TOPICS", "ODOM_QOS", "SENSOR_QOS", "profile_for"]

SENSOR_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=16384)
ODOM_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1000)
LATCHED_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
CLOCK_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=100)

#: Pipeline topics (relative to the namespace) published with :data:`LATCHED_QOS`.
LATCHED_TOPICS = ("truth/damping", "damping_estimate", "diagnostics")


def profile_for(topic: str) -> QoSProfile:
    """The profile to record or replay ``topic`` with: latched for :data:`LATCHED_TOPICS`, else
    :data:`SENSOR_QOS` (the deepest stream queue)."""
    return LATCHED_QOS if topic.endswith(LATCHED_TOPICS) else SENSOR_QOS

"""Every QoS profile of the topic contract (SPEC §4), defined once for publishers and subscribers.

- :data:`SENSOR_QOS`: the axle Imu streams (one message per sample, 8192 Hz), and what the
  recorder and player use for a stream they do not know;
- :data:`ODOM_QOS`: odometry and the other 100 Hz streams (midspan displacement);
- :data:`LATCHED_QOS`: outputs kept for late joiners (estimates, road profiles, the simulator's
  ground truth): a recorder that matched after the first crossing still gets them;
- :data:`CLOCK_QOS`: ``/clock`` (the data's clock);
- :data:`DIAGNOSTICS_QOS`: ``/diagnostics`` (what diagnostic_aggregator subscribes with);
- :data:`GNSS_QOS`: ``gps/fix`` (sensor_msgs/NavSatFix), best effort: a subscription matches a
  GNSS driver's publisher whether it offers best effort (the usual sensor-data profile) or
  reliable.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = [
    "CLOCK_QOS",
    "DIAGNOSTICS_QOS",
    "GNSS_QOS",
    "LATCHED_QOS",
    "LATCHED_TOPICS",
    "ODOM_QOS",
    "SENSOR_QOS",
    "profile_for",
]

SENSOR_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=16384)
ODOM_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1000)
LATCHED_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
CLOCK_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=100)
DIAGNOSTICS_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10
)
GNSS_QOS = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST, depth=100)

#: Pipeline topics (relative to the namespace) published with :data:`LATCHED_QOS`.
LATCHED_TOPICS = (
    "truth/damping",
    "damping_estimate",
    "bridge_estimate",
    "road_profile/front",
    "road_profile/rear",
)
#: Pipeline topics (relative) published with :data:`ODOM_QOS`.
ODOM_TOPICS = ("odom", "truth/midspan_displacement")


def profile_for(topic: str) -> QoSProfile:
    """The profile ``topic`` is published with, to record or replay it with: ``/clock``,
    ``/diagnostics``, latched outputs, the 100 Hz streams, ``gps/fix`` (:data:`GNSS_QOS`), else
    :data:`SENSOR_QOS` (the deepest stream queue)."""
    if topic == "/clock":
        return CLOCK_QOS
    if topic == "/diagnostics":
        return DIAGNOSTICS_QOS
    if topic.endswith(LATCHED_TOPICS):
        return LATCHED_QOS
    if topic.endswith(ODOM_TOPICS):
        return ODOM_QOS
    if topic.endswith("gps/fix"):
        return GNSS_QOS
    return SENSOR_QOS

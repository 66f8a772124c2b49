"""The Fast DDS profiles the bringup ships (issues 13, 11): they parse, are the default writer and
reader profiles, lift the resource limits to every depth of vbi_ros.qos, and a process that loads
them holds a whole SENSOR_QOS burst that Fast DDS's default 5000-sample cap would cut; the
writers' heartbeat and the UDPv4 socket buffer keep a reliable stream whole on a busy host, and
the data never takes shared memory (which a killed reader can block)."""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

PROFILES = Path(__file__).parents[1] / "src" / "vbi_bringup" / "config" / "fastdds_profiles.xml"
NS = {"dds": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def _deepest_qos_depth() -> int:
    from rclpy.qos import QoSProfile

    import vbi_ros.qos as qos

    depths = [int(v.depth) for v in vars(qos).values() if isinstance(v, QoSProfile)]
    assert len(depths) >= 5
    return max(depths)


@pytest.mark.parametrize("entity", ["data_writer", "data_reader"])
def test_the_shipped_profile_is_the_default_and_fits_every_qos_depth(entity: str) -> None:
    root = ET.parse(PROFILES).getroot()
    assert root.tag == f"{{{NS['dds']}}}dds"
    (profile,) = root.findall(f"dds:profiles/dds:{entity}", NS)
    assert profile.get("is_default_profile") == "true"
    found = profile.find("dds:topic/dds:resourceLimitsQos", NS)
    assert found is not None
    limits = {e.tag.split("}")[1]: int(e.text or "") for e in found}
    depth = _deepest_qos_depth()
    assert limits["max_samples_per_instance"] >= depth
    assert limits["max_samples"] >= limits["max_instances"] * limits["max_samples_per_instance"]  # consistent
    assert profile.find("dds:qos", NS) is None  # the code's QoS applies: no QoS policies here


def test_the_demo_points_fast_dds_at_the_shipped_profiles_unless_the_user_named_a_file() -> None:
    from vbi_bringup.fastdds import PROFILES_ENV, profiles_file, use_profiles

    assert profiles_file().read_bytes() == PROFILES.read_bytes()
    env: dict[str, str] = {}
    assert use_profiles(env) == str(profiles_file())
    assert env == dict.fromkeys(PROFILES_ENV, str(profiles_file()))
    mine = {"FASTRTPS_DEFAULT_PROFILES_FILE": "/etc/my_profiles.xml"}
    assert use_profiles(mine) == "/etc/my_profiles.xml"
    assert set(mine.values()) == {"/etc/my_profiles.xml"}


BURST = """
import sys
import time
import rclpy
from rclpy.experimental import EventsExecutor
from sensor_msgs.msg import Imu
from vbi_ros.qos import SENSOR_QOS
n = int(sys.argv[1])
rclpy.init()
node = rclpy.create_node("burst")
got = []
node.create_subscription(Imu, "burst/imu", got.append, SENSOR_QOS, raw=True)
pub = node.create_publisher(Imu, "burst/imu", SENSOR_QOS)
while pub.get_subscription_count() < 1:
    time.sleep(0.01)
for _ in range(n):  # nobody takes them meanwhile: the reader's history must hold them
    pub.publish(Imu())
pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
ex = EventsExecutor()
ex.add_node(node)
end = time.monotonic() + 5
while len(got) < n and time.monotonic() < end:
    ex.spin_once(timeout_sec=0.1)
print("held", len(got))
"""


def test_a_process_loading_the_profiles_holds_a_burst_beyond_the_default_cap(ros_env: dict[str, str]) -> None:
    n = 6000  # > Fast DDS's default max_samples (5000), < SENSOR_QOS depth
    env = {**os.environ, **ros_env, "FASTRTPS_DEFAULT_PROFILES_FILE": str(PROFILES)}
    env.pop("RMW_FASTRTPS_USE_QOS_FROM_XML", None)
    out = subprocess.run(
        [sys.executable, "-c", BURST, str(n)],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    assert "XMLPARSER" not in out.stdout + out.stderr  # Fast DDS read the file without error
    assert f"held {n}" in out.stdout, out.stdout + out.stderr


def _seconds(duration: ET.Element) -> float:
    sec, nanosec = (duration.findtext(f"dds:{k}", namespaces=NS) for k in ("sec", "nanosec"))
    return int(sec or "") + int(nanosec or "") * 1e-9


def test_a_gap_is_asked_for_well_within_the_writer_history_and_the_data_never_takes_shared_memory() -> None:
    """A reliable reader asks for a lost sample on the writer's next heartbeat: it must come
    well before the sample leaves the writer's KEEP_LAST history (2 s of one axle stream). The
    data goes by UDPv4 only (a reader killed while holding its shared-memory port's mutex blocks
    every writer sending to it: tests/test_faults.py), whose socket buffer holds half a second
    of both axle streams' payload; no shared-memory transport of ours."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Imu

    from vbi_core.pipeline.config import PipelineConfig
    from vbi_ros.qos import SENSOR_QOS

    rate = PipelineConfig.from_params({}).scenario.sampling_rate  # [Hz], one stream
    root = ET.parse(PROFILES).getroot()
    heartbeat = root.find("dds:profiles/dds:data_writer/dds:times/dds:heartbeatPeriod", NS)
    assert heartbeat is not None
    assert _seconds(heartbeat) <= SENSOR_QOS.depth / rate / 10
    (participant,) = root.findall("dds:profiles/dds:participant", NS)
    assert participant.get("is_default_profile") == "true"
    assert (
        participant.findtext("dds:rtps/dds:useBuiltinTransports", namespaces=NS) == "false"
    )  # these replace them
    used = [e.text for e in participant.findall("dds:rtps/dds:userTransports/dds:transport_id", NS)]
    path = "dds:profiles/dds:transport_descriptors/dds:transport_descriptor"
    descriptors = {d.findtext("dds:transport_id", namespaces=NS): d for d in root.findall(path, NS)}
    assert {descriptors[t].findtext("dds:type", namespaces=NS) for t in used} == {"UDPv4"}
    assert not [d for d in descriptors.values() if d.findtext("dds:type", namespaces=NS) == "SHM"]
    # every endpoint announces UDPv4 locators only: no writer sends it data by shared memory
    locators = participant.findall("dds:rtps/dds:defaultUnicastLocatorList/dds:locator", NS)
    assert locators
    assert all([child.tag for child in loc] == [f"{{{NS['dds']}}}udpv4"] for loc in locators)
    (udp,) = (descriptors[t] for t in used)
    imu = len(serialize_message(Imu())) + 64  # + the RTPS header and DATA submessage
    assert int(udp.findtext("dds:receiveBufferSize", namespaces=NS) or "") >= 2 * rate * 0.5 * imu

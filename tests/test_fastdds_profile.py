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
from rosutil import wait_for_line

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


def test_a_gap_is_asked_for_well_within_the_writer_history_and_every_endpoint_announces_udp_only() -> None:
    """A reliable reader asks for a lost sample on the writer's next heartbeat: it must come
    well before the sample leaves the writer's KEEP_LAST history (2 s of one axle stream). The
    data goes by UDPv4 only (a reader killed while holding its shared-memory port's mutex blocks
    every writer sending to it: tests/test_faults.py); the transports stay Fast DDS's (or
    rmw_fastrtps's) with the OS's socket buffers. That the data then takes one datagram per
    sample is measured by the next test."""

    from vbi_core.pipeline.config import PipelineConfig
    from vbi_ros.qos import SENSOR_QOS

    rate = PipelineConfig.from_params({}).scenario.sampling_rate  # [Hz], one stream
    root = ET.parse(PROFILES).getroot()
    heartbeat = root.find("dds:profiles/dds:data_writer/dds:times/dds:heartbeatPeriod", NS)
    assert heartbeat is not None
    assert _seconds(heartbeat) <= SENSOR_QOS.depth / rate / 10
    (participant,) = root.findall("dds:profiles/dds:participant", NS)
    assert participant.get("is_default_profile") == "true"
    # Fast DDS's (or rmw_fastrtps's) transports: a UDPv4 one of ours would be a second one under
    # LOCALHOST discovery, and every datagram would go out twice
    assert root.find("dds:profiles/dds:transport_descriptors", NS) is None
    assert participant.find("dds:rtps/dds:userTransports", NS) is None
    assert participant.findtext("dds:rtps/dds:useBuiltinTransports", namespaces=NS) in (None, "true")
    # every endpoint announces UDPv4 locators only: no writer sends it data by shared memory
    locators = participant.findall("dds:rtps/dds:defaultUnicastLocatorList/dds:locator", NS)
    assert locators
    assert all([child.tag for child in loc] == [f"{{{NS['dds']}}}udpv4"] for loc in locators)
    # no socket buffer size: under SUBNET it would also size the shared-memory segment (2x)
    assert participant.find("dds:rtps/dds:listenSocketBufferSize", NS) is None


PAIR = """
import sys, time
import rclpy
from rclpy.experimental import EventsExecutor
from sensor_msgs.msg import Imu
from vbi_ros.qos import SENSOR_QOS
rclpy.init()
node = rclpy.create_node(sys.argv[1])
if sys.argv[1] == "sub":
    got = []
    node.create_subscription(Imu, "pair/imu", got.append, SENSOR_QOS, raw=True)
    ex = EventsExecutor()
    ex.add_node(node)
    print("listening", flush=True)
    end = time.monotonic() + 60
    while len(got) < int(sys.argv[2]) and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.1)
    print("got", len(got), flush=True)
    ex.shutdown()
    node.destroy_node()
    rclpy.shutdown()
else:
    from rclpy.serialization import serialize_message
    pub = node.create_publisher(Imu, "pair/imu", SENSOR_QOS)
    while pub.get_subscription_count() < 1:
        time.sleep(0.01)
    def udp_out():
        rows = [line.split() for line in open("/proc/net/snmp") if line.startswith("Udp:")]
        return int(rows[1][rows[0].index("OutDatagrams")])
    data, n = serialize_message(Imu()), int(sys.argv[2])
    before = udp_out()
    for _ in range(n):
        pub.publish(data)
    print("datagrams per sample", (udp_out() - before) / n, flush=True)
    pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10))
"""


def test_a_sample_to_another_process_is_one_udp_datagram_never_shared_memory(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    """With LOCALHOST discovery (rmw_fastrtps adds its shared-memory and UDPv4 transports):
    0 datagrams would be shared memory, 2 a second UDPv4 transport sending everything again."""
    n = 5000
    env = {**os.environ, **ros_env, "FASTRTPS_DEFAULT_PROFILES_FILE": str(PROFILES)}
    log = (tmp_path / "sub.log").open("wb")
    sub = subprocess.Popen(
        [sys.executable, "-c", PAIR, "sub", str(n)], env=env, stdout=log, stderr=subprocess.STDOUT
    )
    try:
        pub = subprocess.run(
            [sys.executable, "-c", PAIR, "pub", str(n)], env=env, capture_output=True, text=True, timeout=60
        )
        # the reader's count is the event waited for; its exit is not what is tested (once, with
        # one core busy, the reader was still alive 60 s after the writer had ended)
        got = wait_for_line(tmp_path / "sub.log", r"got (\d+)", 90)
    finally:
        if sub.poll() is None:
            sub.kill()
        sub.wait()
    assert got is not None, (tmp_path / "sub.log").read_text()
    assert int(got.group(1)) == n, (tmp_path / "sub.log").read_text()
    ratio = float(pub.stdout.split("datagrams per sample")[1])
    # 0 (shared memory), 1 or 2 (a second UDPv4 transport); heartbeats and other traffic add a little
    assert 0.9 < ratio < 1.9, pub.stdout + pub.stderr

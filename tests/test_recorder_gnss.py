"""The recorder records ``gps/fix`` (issue 26): a drive whose odometry starts anywhere, its
fixes published by a GNSS driver's best-effort publisher, recorded with the axle streams and
the odometry; read back offline over a catalog of latitude/longitude only, the bag's fixes
place both bridges and both crossings are cut."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosutil import spin_until
from test_catalog import SPEED, _drives
from test_gnss import START, _catalog, _latlon, _x

from vbi_core.io.bag_reader import read_bag_crossings
from vbi_core.io.gnss import GNSS_TOPIC, encode_navsatfix
from vbi_core.io.messages import typestore
from vbi_core.pipeline.config import PipelineConfig

rclpy = pytest.importorskip("rclpy")


def test_the_recorder_records_gps_fix_and_the_bag_finds_the_bridges_by_position(
    context: Any, tmp_path: Path
) -> None:
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import qos_profile_sensor_data
    from rosbags.highlevel import AnyReader
    from sensor_msgs.msg import NavSatFix

    from vbi_ros.qos import ODOM_QOS
    from vbi_tools.recorder import RecorderNode

    drives, entrances, _ = _drives()
    bag = tmp_path / "bag"
    rec = RecorderNode(context=context, parameter_overrides=[Parameter("bag", value=str(bag))])
    driver = rclpy.create_node("gnss_driver", namespace="/vbi", context=context)
    gps = driver.create_publisher(NavSatFix, GNSS_TOPIC, qos_profile_sensor_data)  # a driver's QoS
    from nav_msgs.msg import Odometry

    odom = driver.create_publisher(Odometry, "odom", ODOM_QOS)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(rec)
    ex.add_node(driver)
    rng = np.random.default_rng(26)
    sent = {"fix": 0, "odom": 0}
    counts = rec.bag.counts
    topic = {"fix": "/vbi/gps/fix", "odom": "/vbi/odom"}
    try:
        assert spin_until(ex, lambda: gps.get_subscription_count() == odom.get_subscription_count() == 1, 10)
        for d in drives:
            x = np.interp(d.stamps_ns, d.stamps_ns[d.odom_index], [_x(m) for m in d.odom])
            lat, lon = _latlon(START + x + rng.normal(0, 1.5, x.size), 1.5 + rng.normal(0, 1.5, x.size))
            every = round(8192 / 10)  # 10 Hz fixes
            for i in range(0, d.stamps_ns.size, 8192):  # one second of data at a time
                for k in range(i, min(i + 8192, d.stamps_ns.size)):
                    rec.streams.feed(0, d.front[k])  # the axle streams as the readers hold them
                    rec.streams.feed(1, d.rear[k])
                rec.take_streams()
                for j, k in enumerate(d.odom_index):
                    if i <= k < i + 8192:
                        odom.publish(d.odom[j])  # serialised, as recorded
                        sent["odom"] += 1
                for k in range(i, min(i + 8192, d.stamps_ns.size), every):
                    s = int(d.stamps_ns[k])
                    gps.publish(encode_navsatfix(s, float(lat[k]), float(lon[k])))
                    sent["fix"] += 1
                want = dict(sent)  # what has been sent so far is written before the next second
                written = lambda w=want: all(counts[topic[n]] == w[n] for n in w)  # noqa: E731
                assert spin_until(ex, written, 10), (counts, want)
    finally:
        ex.remove_node(rec)
        ex.remove_node(driver)
        rec.destroy_node()  # closes the bag
        driver.destroy_node()
        ex.shutdown()
    with AnyReader([bag], default_typestore=typestore()) as r:
        recorded = {c.topic: c.msgcount for c in r.connections}
        (conn,) = [c for c in r.connections if c.topic == "/vbi/gps/fix"]
        assert conn.msgtype == "sensor_msgs/msg/NavSatFix"
    assert recorded["/vbi/gps/fix"] == sent["fix"] > 50
    assert recorded["/vbi/axle_front/imu"] == sum(d.stamps_ns.size for d in drives)

    # offline over a catalog of positions only: the recorded fixes place both bridges
    (tmp_path / "route.yaml").write_text(_catalog(entrances))
    cfg = PipelineConfig.from_params(
        {"speed": SPEED, "bridge_catalog": str(tmp_path / "route.yaml"), "gnss_radius": 10.0}
    )
    asm = cfg.route_assembler()
    crossings = list(read_bag_crossings(bag, namespace=cfg.namespace, assembler=asm))
    assert [c.bridge_id for c in crossings] == ["north_18m", "south_27m"]
    assert all(c.complete for c in crossings), [c.problems for c in crossings]
    placed = getattr(asm, "placed", {})
    for bid, entrance in entrances.items():  # within the fixes' noise of the true entrance
        assert math.isfinite(placed[bid])
        assert placed[bid] == pytest.approx(entrance, abs=2.0)

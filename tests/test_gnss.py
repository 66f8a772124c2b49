"""Bridges found by position (issue 26, item 2): a catalog that gives only each bridge's entrance
latitude/longitude and direction; the drive's odometry starts anywhere; ``gps/fix`` (10 Hz,
1.5 m noise, 1.5 m off the route's line) places both bridges and both are identified."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from test_catalog import BRIDGES, SPEED, _drives

from vbi_core.config.catalog import parse_catalog
from vbi_core.errors import ConfigError
from vbi_core.io.bag_writer import BagRecorder
from vbi_core.io.gnss import EARTH_RADIUS, GNSS_TOPIC, NAVSAT_TYPE, GnssLocator, encode_navsatfix
from vbi_core.io.messages import TOPICS, topic_name
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_bag

LAT0, LON0, HEADING = 47.3769, 8.5417, 70.0  # the route's origin [deg] and direction [deg from north]
START = 1234.5  # the drive starts this far along the route [m]: odometry 0 is not the route's 0


def _latlon(s: np.ndarray, lateral: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    h = math.radians(HEADING)
    east = s * math.sin(h) + lateral * math.cos(h)
    north = s * math.cos(h) - lateral * math.sin(h)
    lat = LAT0 + np.degrees(north / EARTH_RADIUS)
    lon = LON0 + np.degrees(east / (EARTH_RADIUS * math.cos(math.radians(LAT0))))
    return lat, lon


def _catalog(entrances: dict[str, float]) -> str:
    lines = ["bridges:"]
    for name in ("south_27m", "north_18m"):
        lat, lon = _latlon(np.array([START + entrances[name]]), np.array([0.0]))
        lines += [
            f"  - id: {name}",
            f"    latitude: {float(lat[0])!r}",
            f"    longitude: {float(lon[0])!r}",
            f"    direction: {HEADING}",
        ]
        lines += [f"    {k}: {v!r}" for k, v in BRIDGES[name].items() if k != "damping_ratio"]
    return "\n".join(lines) + "\n"


def test_bridges_found_by_gnss_are_cut_and_identified_wherever_the_drive_starts(tmp_path: Path) -> None:
    drives, entrances, _ = _drives()
    (tmp_path / "route.yaml").write_text(_catalog(entrances))
    cfg = PipelineConfig.from_params(
        {"speed": SPEED, "bridge_catalog": str(tmp_path / "route.yaml"), "gnss_radius": 10.0}
    )
    rng = np.random.default_rng(4)
    bag = tmp_path / "drive"
    names = ("axle_front/imu", "axle_rear/imu", "odom")
    with BagRecorder(bag) as rec:
        for n in names:
            rec.add_topic(topic_name(cfg.namespace, n), TOPICS[n])
        gps = topic_name(cfg.namespace, GNSS_TOPIC)
        rec.add_topic(gps, NAVSAT_TYPE)
        for d in drives:
            x = np.interp(d.stamps_ns, d.stamps_ns[d.odom_index], [_x(m) for m in d.odom])
            every = round(8192 / 10)  # 10 Hz fixes
            fix_i = set(range(0, d.stamps_ns.size, every))
            lat, lon = _latlon(START + x + rng.normal(0, 1.5, x.size), 1.5 + rng.normal(0, 1.5, x.size))
            j = 0
            for i in range(d.stamps_ns.size):
                s = int(d.stamps_ns[i])
                rec.write(topic_name(cfg.namespace, names[0]), s, d.front[i])
                rec.write(topic_name(cfg.namespace, names[1]), s, d.rear[i])
                if j < d.odom_index.size and d.odom_index[j] == i:
                    rec.write(topic_name(cfg.namespace, names[2]), s, d.odom[j])
                    j += 1
                if i in fix_i:
                    rec.write(gps, s, encode_navsatfix(s, float(lat[i]), float(lon[i])))
    found = identify_bag(bag, cfg)
    assert [c.bridge_id for c, _ in found] == ["north_18m", "south_27m"]
    for crossing, est in found:
        assert crossing.complete, crossing.problems
        truth = BRIDGES[crossing.bridge_id]["damping_ratio"]
        assert est.status == "ok", est.reason
        assert est.damping_refined == pytest.approx(truth, rel=0.02)
        # the calibration's bridge-position search found the entrance GNSS placed within ±1 m
        assert abs(est.calibration.entrance_offset) < 1.0


def _x(odom: bytes) -> float:
    from vbi_core.io.messages import decode_odometry

    return float(decode_odometry([odom])[1][0])


def test_a_pass_the_other_way_or_beside_the_bridge_does_not_place_it() -> None:
    (bridge,) = parse_catalog(
        "- {id: b, latitude: 47.0, longitude: 8.0, direction: 90.0, span: 20.0}\n"
    ).bridges
    t = np.arange(0, 100) * 10**8  # 10 Hz, 10 s
    for east0, step, north, placed in (
        (-50.0, 2.0, 0.0, True),
        (50.0, -2.0, 0.0, False),
        (-50.0, 2.0, 30.0, False),
    ):
        loc = GnssLocator([bridge], radius=10.0)
        east = east0 + step * np.arange(t.size)
        lat = 47.0 + np.degrees(north / EARTH_RADIUS) * np.ones(t.size)
        lon = 8.0 + np.degrees(east / (EARTH_RADIUS * math.cos(math.radians(47.0))))
        loc.add(t, lat, lon)
        got = loc.located()
        assert bool(got) is placed, (east0, step, north)
        if placed:
            ((_, stamp),) = got
            assert stamp == pytest.approx(2.5e9, abs=2e6)  # east = 0 at 25 fixes, 2.5 s


def test_a_bridge_without_an_entrance_needs_gnss(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text("- {id: b, latitude: 47.0, longitude: 8.0, span: 20.0}\n")
    with pytest.raises(ConfigError, match="b has no entrance; give one, or set gnss_radius"):
        PipelineConfig(bridge_catalog=str(path))
    assert PipelineConfig(bridge_catalog=str(path), gnss_radius=8.0).catalog() is not None

"""Shared fixtures: short, fast scenarios."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from vbi_core import Bridge, RoadSpec, Scenario, simulate_crossing
from vbi_core.io.drive import DriveMessages, drive_messages
from vbi_core.pipeline.config import PipelineConfig


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Every test that runs ROS 2 nodes asks for :func:`ros_env`: mark it ``live``.

    ``run-tests.sh`` runs the other tests on every core first (pytest-xdist), then the live
    ones one at a time, so that no node shares the machine with the rest of the suite."""
    for item in items:
        if "ros_env" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.live)


@pytest.fixture
def short_scenario() -> Scenario:
    """15 m bridge, 20 m/s, class A, 10 m approach (fast to simulate)."""
    return Scenario(bridge=Bridge.preset("15m"), road=RoadSpec(road_class="A", seed=3), approach=10.0)


@pytest.fixture
def ros_env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[dict[str, str]]:
    """Isolated ROS graph: localhost discovery, a domain id of its own (reserved against every
    other test and benchmark running on the machine: :func:`rosutil.reserved_domain`), logs in
    tmp; Fast DDS with the bringup's profiles (history limits at the QoS depths, its transport
    and heartbeat), as the launch file and the demo run the nodes: without them a reader holds
    5000 samples, which in-process nodes sharing one executor overflow."""
    from rosutil import reserved_domain

    from vbi_bringup.fastdds import use_profiles

    with reserved_domain() as domain:
        env = {
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
            "ROS_DOMAIN_ID": str(domain),
            "ROS_LOG_DIR": str(tmp_path / "roslog"),
        }
        profiles: dict[str, str] = {}
        use_profiles(profiles)
        env.update(profiles)
        for k, v in env.items():
            monkeypatch.setenv(k, v)
        yield env


@pytest.fixture
def context(ros_env: dict[str, str]) -> Iterator[Any]:
    """An rclpy context of the test's own graph."""
    import rclpy  # a hard dependency: fail, never skip (issue 14 item 16)

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


@pytest.fixture(scope="module")
def cfg() -> PipelineConfig:
    """The corpus' pipeline: 25 m bridge, 25 m/s, 15 m approach."""
    return PipelineConfig.from_file(None, {"approach": 15.0, "bridge.preset": "25m", "speed": 25.0})


@pytest.fixture(scope="module")
def drive(cfg: PipelineConfig) -> DriveMessages:
    """One simulated drive of :func:`cfg` as the topic contract's messages."""
    return drive_messages(simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start)

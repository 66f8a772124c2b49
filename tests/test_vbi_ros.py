"""vbi_ros, the helpers every node uses: parameter precedence (command line, then config_file,
then the built-in default), time stamps, QoS profiles."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

rclpy = pytest.importorskip("rclpy")


def _config(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "scenario.yaml"
    path.write_text("/**:\n  ros__parameters:\n" + "".join(f"    {line}\n" for line in body.splitlines()))
    return path


@pytest.fixture
def start_identifier(ros_env: dict[str, str]) -> Iterator[Any]:
    """``start(*ros_args, overrides=[...])``: an IdentifyNode of a context initialised with the
    command line ``--ros-args *ros_args`` (rclpy parses it as for a node's process)."""
    from vbi_identify_node.node import IdentifyNode

    made: list[tuple[Any, Any]] = []

    def start(*ros_args: str, overrides: list[Any] | None = None) -> Any:
        ctx = rclpy.context.Context()
        rclpy.init(context=ctx, args=["vbi_identify_node", "--ros-args", *ros_args])
        node = IdentifyNode(context=ctx, parameter_overrides=overrides or [])
        made.append((ctx, node))
        return node

    yield start
    for ctx, node in made:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def test_a_command_line_value_equal_to_the_built_in_default_beats_the_config_file(
    start_identifier: Any, tmp_path: Path
) -> None:
    cfg = _config(tmp_path, "speed: 15.0\ncrossings: 3")
    node = start_identifier("-p", f"config_file:={cfg}", "-p", "speed:=20.0", "-p", "crossings:=1")
    assert node.cfg.scenario.speed == 20.0  # 20.0 is the built-in default
    assert node.cfg.crossings == 1  # so is 1
    assert node.get_parameter("speed").value == 20.0


def test_the_config_file_beats_the_built_in_default_and_the_parameters_show_what_runs(
    start_identifier: Any, tmp_path: Path
) -> None:
    cfg = _config(tmp_path, "speed: 15\nbridge:\n  preset: 25m")
    node = start_identifier("-p", f"config_file:={cfg}", "-p", "bridge.damping_ratio:=0.05")
    assert node.cfg.scenario.speed == 15.0
    assert node.get_parameter("speed").value == 15.0  # a float, as declared, from `15` in the file
    assert node.get_parameter("bridge.preset").value == "25m"
    assert node.get_parameter("bridge.span").value == node.cfg.scenario.bridge.span == 25.0  # the preset's
    assert node.get_parameter("bridge.damping_ratio").value == 0.05
    assert node.get_parameter("real_time_factor").value == 1.0  # the built-in default


def test_parameter_overrides_and_a_params_file_count_as_given_at_start_up(
    start_identifier: Any, tmp_path: Path
) -> None:
    from rclpy.parameter import Parameter

    cfg = _config(tmp_path, "speed: 15.0\napproach: 30.0\nlowpass: 50.0")
    ros_params = tmp_path / "ros_params.yaml"
    ros_params.write_text("/**:\n  ros__parameters:\n    approach: 100.0\n")
    node = start_identifier(
        "--params-file",
        str(ros_params),
        overrides=[Parameter("config_file", value=str(cfg)), Parameter("speed", value=20.0)],
    )
    assert node.cfg.scenario.speed == 20.0  # parameter_overrides= (the demo's --set)
    assert node.cfg.scenario.approach == 100.0  # --params-file (what a launch file passes)
    assert node.cfg.lowpass == 50.0  # the config file, given nothing else


def test_the_simulator_started_with_a_config_file_and_p_speed_20_runs_20(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    cfg = _config(tmp_path, "speed: 15.0\napproach: 5.0\nbridge:\n  n_elements: 10")
    args = [
        sys.executable, "-m", "vbi_sim_node.node", "--ros-args",
        "-p", f"config_file:={cfg}", "-p", "speed:=20.0",
        "-p", "subscribers:=0", "-p", "real_time_factor:=0.0", "-p", "exit_when_done:=true",
    ]  # fmt: skip
    res = subprocess.run(args, env={**os.environ, **ros_env}, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "crossing 1/1:" in res.stderr, res.stderr
    assert ", 20 m/s" in res.stderr, res.stderr


def test_time_stamps_from_nanoseconds_and_seconds_round_trip() -> None:
    from vbi_ros.time import ns_from_time, seconds_from_time, time_from_ns, time_from_seconds

    for ns in (0, 1, 999_999_999, 1_000_000_000, 1_000_000_000_123, -1):
        t = time_from_ns(ns)
        assert 0 <= t.nanosec < 1_000_000_000
        assert ns_from_time(t) == ns
    assert (time_from_ns(-1).sec, time_from_ns(-1).nanosec) == (-1, 999_999_999)
    t = time_from_seconds(12.5)
    assert (t.sec, t.nanosec) == (12, 500_000_000)
    assert seconds_from_time(t) == 12.5
    assert time_from_seconds(float("nan")) == time_from_seconds(float("inf")) == time_from_ns(0)


def test_latched_topics_are_recorded_and_replayed_with_the_latched_profile() -> None:
    from rclpy.qos import DurabilityPolicy

    from vbi_ros.qos import LATCHED_QOS, SENSOR_QOS, profile_for

    assert profile_for("/vbi/damping_estimate") is LATCHED_QOS
    assert profile_for("/vbi/truth/damping") is LATCHED_QOS
    assert profile_for("/vbi/axle_front/imu") is SENSOR_QOS
    assert LATCHED_QOS.durability == DurabilityPolicy.TRANSIENT_LOCAL


@pytest.mark.filterwarnings("ignore::pytest.PytestUnhandledThreadExceptionWarning")  # Failing's boom
def test_the_simulator_and_the_player_stop_their_publishing_thread_through_one_base(context: Any) -> None:
    import threading
    import time

    from vbi_ros.publishing import PublishingNode
    from vbi_sim_node.node import SimNode
    from vbi_tools.player import PlayerNode

    for cls in (SimNode, PlayerNode):
        assert issubclass(cls, PublishingNode)
        assert not {"stop", "shutdown_gracefully", "destroy_node"} & set(vars(cls)), cls

    class Ticker(PublishingNode):
        ticks = 0

        def publish_loop(self) -> None:
            while not self.stopping():
                self.ticks += 1
                time.sleep(0.001)

    node = Ticker("ticker", context=context)
    node.start_publishing("ticker")
    end = time.monotonic() + 5
    while not node.ticks and time.monotonic() < end:
        time.sleep(0.01)
    assert node.ticks
    assert not node.done.is_set()
    node.shutdown_gracefully(None)  # what run_node calls at SIGINT/SIGTERM
    assert node.done.is_set()
    assert "ticker" not in {t.name for t in threading.enumerate()}
    node.destroy_node()

    class Failing(PublishingNode):
        def publish_loop(self) -> None:
            raise RuntimeError("boom")

    failing = Failing("failing", context=context)
    failing.start_publishing("failing")
    assert failing.done.wait(5)  # set however the thread ends
    failing.destroy_node()


def test_the_spin_takes_no_messages_while_an_identification_has_priority(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``spin_in_slices(yielding=…)``: while ``priority_left()`` is positive the executor is not
    spun (the samples wait in the subscriptions' queues); then it is, towards the wake future."""
    import time

    from rclpy.task import Future

    from vbi_ros import entry

    monkeypatch.setattr(rclpy, "ok", lambda: True)
    t0 = time.monotonic()
    spins: list[tuple[float, Any]] = []

    class Executor:
        def spin_until_future_complete(self, future: Any, timeout_sec: float) -> None:
            spins.append((time.monotonic() - t0, future))
            time.sleep(timeout_sec)

    class Node:
        wake = Future()

        def wake_future(self) -> Future:
            return self.wake

        def priority_left(self) -> float:
            return max(0.0, 0.15 - (time.monotonic() - t0))

    entry.spin_in_slices(Executor(), 0.01, lambda: time.monotonic() - t0 > 0.3, yielding=Node())
    assert spins, "the executor was never spun"
    assert spins[0][0] >= 0.15
    assert all(f is Node.wake for _, f in spins)


def test_only_the_shared_memory_files_of_dead_processes_are_removed(tmp_path: Path) -> None:
    """Fast DDS's layout: a segment's owner holds an exclusive flock on its ``_el`` file, a port's
    readers on its ``_el``/``_sl`` file, writers map a port without a lock."""
    import fcntl
    import mmap

    from vbi_ros.shm import dead_files, remove_dead_files

    def make(*names: str, size: int = 4096, age: float = 60.0) -> None:
        for name in names:
            (tmp_path / name).write_bytes(b"\0" * size)
            os.utime(tmp_path / name, (time.time() - age, time.time() - age))

    alive, dead = "fastrtps_0123456789abcdef", "fastrtps_fedcba9876543210"
    make(alive, f"{alive}_el", dead, f"{dead}_el")
    make("fastrtps_port7000", "fastrtps_port7000_el", "sem.fastrtps_port7000_mutex")  # reader died
    make("fastrtps_port7002", "fastrtps_port7002_sl")  # a living reader's
    make("fastrtps_port7004", "sem.fastrtps_port7004_mutex")  # a living writer maps it, no lock
    make("lttng-ust-wait-6", "unrelated_el")  # not Fast DDS's
    young = "fastrtps_00000000000000ff"
    make(young, f"{young}_el", age=0.0)  # being created now: its owner may not have locked it yet
    held = [open(tmp_path / f"{alive}_el", "rb"), open(tmp_path / "fastrtps_port7002_sl", "rb")]  # noqa: SIM115
    fcntl.flock(held[0], fcntl.LOCK_EX)
    fcntl.flock(held[1], fcntl.LOCK_SH)
    writer = open(tmp_path / "fastrtps_port7004", "r+b")  # noqa: SIM115
    mapping = mmap.mmap(writer.fileno(), 4096)
    try:
        port = ("fastrtps_port7000", "fastrtps_port7000_el", "sem.fastrtps_port7000_mutex")
        expected = {dead, f"{dead}_el", *port}
        assert {p.name for p in dead_files(tmp_path)} == expected
        removed = remove_dead_files(tmp_path)
        assert (removed.files, removed.bytes) == (5, 5 * 4096)
        assert not [name for name in expected if (tmp_path / name).exists()]
        assert remove_dead_files(tmp_path).files == 0  # nothing left to remove; the living kept
        assert {p.name for p in tmp_path.iterdir()} == {
            alive, f"{alive}_el", "fastrtps_port7002", "fastrtps_port7002_sl", "fastrtps_port7004",
            "sem.fastrtps_port7004_mutex", "lttng-ust-wait-6", "unrelated_el", young, f"{young}_el",
        }  # fmt: skip
    finally:
        mapping.close()
        writer.close()
        for f in held:
            f.close()
    # once their owners are gone, they are dead too (the writer's port: once nobody maps it)
    assert {p.name for p in dead_files(tmp_path)} >= {alive, "fastrtps_port7002", "fastrtps_port7004"}
    fifo = tmp_path / "fastrtps_port7010_el"
    os.mkfifo(fifo)
    os.utime(fifo, (time.time() - 60, time.time() - 60))
    make("fastrtps_port7010")
    # a FIFO is no lock file (and never opened blocking)
    assert "fastrtps_port7010" not in {p.name for p in dead_files(tmp_path)}


def test_shared_memory_clean_up_is_a_no_op_without_the_directory(tmp_path: Path) -> None:
    from vbi_ros.shm import Removed, remove_dead_files

    assert remove_dead_files(tmp_path / "absent") == Removed(files=0, bytes=0)


def test_every_node_process_runs_blas_on_one_thread() -> None:
    pytest.importorskip("threadpoolctl")
    # a process of its own: scipy's OpenBLAS may not be loaded yet when a node starts
    script = """
import json

import vbi_ros.entry as entry
from threadpoolctl import threadpool_info

class StartedError(Exception):
    pass

def stop_here():  # run_node's next step after the BLAS limit
    raise StartedError

entry.install_stop_handlers = stop_here
try:
    entry.run_node("vbi_test", lambda: None, lambda executor, node: None)
except StartedError:
    pass
import scipy.linalg  # whatever the node loads later
blas = [i for i in threadpool_info() if i["user_api"] == "blas"]
print(json.dumps(sorted([i["filepath"].rsplit("/", 1)[-1], i["num_threads"]] for i in blas)))
"""
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    libs = json.loads(res.stdout)  # [library, threads] of each
    assert libs, "no BLAS library found"
    assert {n for _, n in libs} == {1}, libs

"""The readers of the live pipeline the fault benchmarks kill and restart: the identifier, the
recorder and a third reliable subscriber of both axle streams (a script), each a process of its
own in one ROS graph (``benchmarks/fault_pipeline.py``, ``benchmarks/soak_pipeline.py``)."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from rosutil import reap, spawn, spawn_script, wait_for_line

#: Each reader's line that says it listens: the identifier, the recorder, the subscriber.
READY = ("watching", "recording", "listening")


class Readers:
    """The three readers, each restartable (:meth:`start` again after a kill).

    Parameters
    ----------
    env : dict
        The ROS graph's environment (domain, discovery range, Fast DDS profiles).
    work : Path
        Where the logs (``NAME<k>.log``) and the recorder's bags (``bag<k>``) go.
    identifier : dict
        The identifier's parameters.
    subscriber : (str, str)
        The third reader: its name and its script (``python -c``).
    """

    def __init__(
        self, env: dict[str, str], work: Path, *, identifier: dict[str, Any], subscriber: tuple[str, str]
    ) -> None:
        self.env, self.work = env, work
        self.identifier = identifier
        self.subscriber, self.script = subscriber
        self.ready = dict(zip(("identifier", "recorder", self.subscriber), READY, strict=True))
        self.procs: dict[str, subprocess.Popen[bytes]] = {}
        self.logs: dict[str, list[Path]] = {k: [] for k in self.ready}
        self.bags: list[Path] = []
        #: Monotonic times of each reader's ready lines.
        self.started: dict[str, list[float]] = {k: [] for k in self.ready}

    def start(self, name: str) -> float:
        """Start ``name``; seconds until its ready line."""
        log = self.work / f"{name}{len(self.logs[name])}.log"
        self.logs[name].append(log)
        t0 = time.monotonic()
        if name == "identifier":
            p = spawn("vbi_identify_node.node", self.identifier, self.env, log)
        elif name == "recorder":
            bag = self.work / f"bag{len(self.bags)}"
            self.bags.append(bag)
            p = spawn("vbi_tools.recorder", {"bag": str(bag)}, self.env, log)
        else:
            p = spawn_script(self.script, self.env, log)
        self.procs[name] = p
        if wait_for_line(log, self.ready[name], 60) is None:
            raise RuntimeError(f"{name} did not start: {log.read_text(errors='replace')[-500:]}")
        self.started[name].append(time.monotonic())
        return time.monotonic() - t0

    def stop(self, timeout: float = 30.0) -> None:
        """SIGINT every reader; kill what has not ended after ``timeout`` [s]."""
        for p in self.procs.values():
            p.send_signal(signal.SIGINT)
        for p in self.procs.values():
            try:
                p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                reap(p)


def cpu_s(pid: int) -> float:
    """CPU time [s] process ``pid`` has used so far (user + system, ``/proc/PID/stat``); 0 once
    it is gone."""
    import os

    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def graph_env(domain: int, tmp: Path) -> dict[str, str]:
    """The environment of one benchmark's ROS graph: LOCALHOST discovery, its own ``domain``,
    the logs under ``tmp`` and the bringup's Fast DDS profiles (as the tests run the nodes)."""
    from vbi_bringup.fastdds import use_profiles

    env = {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "ROS_DOMAIN_ID": str(domain),
        "ROS_LOG_DIR": str(tmp / "log"),
    }
    use_profiles(env)
    return env


def simulator_cpu_s(log: Path) -> float:
    """The process CPU time [s] of the simulator's last crossing, from its ``out:`` log line
    (NaN if the line has none)."""
    import re

    found = re.findall(r"out: .*; CPU ([\d.]+) s\)", log.read_text(errors="replace"))
    return float(found[-1]) if found else float("nan")

"""Helpers for tests that run ROS 2 nodes as separate processes."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any


def spawn(
    module: str, params: dict[str, Any], env: dict[str, str], log: Path, ros_args: tuple[str, ...] = ()
) -> subprocess.Popen[bytes]:
    """``python -m module --ros-args *ros_args -p k:=v …`` with ``env`` added, output to ``log``."""
    args = [sys.executable, "-m", module, "--ros-args", *ros_args]
    for k, v in params.items():
        val = str(v).lower() if isinstance(v, bool) else str(v)
        args += ["-p", f"{k}:={val}"]
    return subprocess.Popen(args, env={**os.environ, **env}, stdout=log.open("wb"), stderr=subprocess.STDOUT)


def spawn_script(code: str, env: dict[str, str], log: Path) -> subprocess.Popen[bytes]:
    """``python -c code`` with ``env`` added, output to ``log``."""
    return subprocess.Popen(
        [sys.executable, "-c", code],
        env={**os.environ, **env},
        stdout=log.open("wb"),
        stderr=subprocess.STDOUT,
    )


def reap(*procs: subprocess.Popen[bytes] | None) -> None:
    """Never leave a node behind: kill what still runs."""
    for p in procs:
        if p is not None and p.poll() is None:
            p.kill()
            p.wait(timeout=10)


def wait_for_line(log: Path, pattern: str, timeout: float) -> re.Match[str] | None:
    """Poll ``log`` until a line matches ``pattern`` (or ``timeout`` [s])."""
    import time

    end = time.monotonic() + timeout
    rx = re.compile(pattern)
    while time.monotonic() < end:
        if log.exists():
            m = rx.search(log.read_text(errors="replace"))
            if m:
                return m
        time.sleep(0.02)
    return None


def spin_until(executor: Any, done: Any, timeout: float, slice_s: float = 0.05) -> bool:
    """``spin_once`` until ``done()`` or ``timeout`` [s]; whether ``done()`` came true."""
    import time

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if done():
            return True
        executor.spin_once(timeout_sec=slice_s)
    return bool(done())

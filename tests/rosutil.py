"""Helpers for tests that run ROS 2 nodes as separate processes."""

from __future__ import annotations

import fcntl
import os
import random
import re
import subprocess
import sys
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

#: The ROS domain ids a test's or benchmark's graph may take: ROS 2's safe range on Linux (a
#: domain over 101 may take ports of the ephemeral range) without 0, every stock tool's default.
DOMAIN_IDS = (*range(1, 102), *range(215, 233))
#: Where the reservations are held (one lock file per domain id, shared by every clone).
DOMAIN_LOCKS = Path(tempfile.gettempdir()) / "vbi_ros_domains"


@contextmanager
def reserved_domain(ids: Sequence[int] = DOMAIN_IDS) -> Iterator[int]:
    """A ROS domain id that no other holder of a reservation has, until the block ends (an
    exclusive ``flock`` on its lock file in :data:`DOMAIN_LOCKS`; a process that dies releases
    it). Tests and benchmarks running at once on one machine then never share a graph: a
    random id once gave a fault test's recorder 11061 samples of another test's simulator."""
    DOMAIN_LOCKS.mkdir(exist_ok=True)
    for domain in random.sample(list(ids), len(ids)):
        lock = (DOMAIN_LOCKS / f"{domain}.lock").open("a")
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:  # another holder has it
            lock.close()
            continue
        try:
            yield domain
        finally:
            lock.close()
        return
    raise RuntimeError(f"every ROS domain id of {len(ids)} is reserved (lock files in {DOMAIN_LOCKS})")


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

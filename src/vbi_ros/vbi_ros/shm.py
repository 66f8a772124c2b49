"""The shared-memory files of Fast DDS that dead processes left behind, found and removed.

Every Fast DDS participant with a shared-memory transport (with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` rmw_fastrtps always adds one) creates in
``/dev/shm`` a segment ``fastrtps_<16 hex digits>`` (512 KB by default) with its lock file
``…_el``, and a reader a port ``fastrtps_port<N>`` with lock files ``…_el`` / ``…_sl`` and a
named semaphore ``sem.fastrtps_port<N>_mutex``. A process that exits cleanly removes its own; a
process that is killed (SIGKILL, a crash, the OOM killer) leaves them for good, so a vehicle
computer that restarts nodes for months fills ``/dev/shm``. The owner of a segment holds an
exclusive ``flock`` on its ``_el`` file as long as it lives, a port's readers a lock on its
``_el`` / ``_sl`` file: a file whose lock can be taken has no living owner (the test Fast DDS's
own ``fastdds shm clean`` makes). Writers map a port without a lock, so a port is also in use
while any process maps it (``/proc/<pid>/maps``; a process this one may not inspect, another
user's, is taken to map none: run the nodes of one vehicle as one user).

:func:`remove_dead_files` runs in every vbi node before its participant is created
(:func:`vbi_ros.entry.run_node`): it never touches a file a living process owns or maps.
"""

from __future__ import annotations

import errno
import fcntl
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

__all__ = ["SHM_DIR", "Removed", "dead_files", "mapped_files", "remove_dead_files"]

#: Where Fast DDS keeps its shared memory on Linux.
SHM_DIR = Path("/dev/shm")
_SEGMENT_LOCK = re.compile(r"^(fastrtps_[0-9a-f]{16})_el$")
_PORT = re.compile(r"^fastrtps_port\d+$")


@dataclass(frozen=True)
class Removed:
    """What :func:`remove_dead_files` removed: the number of files and their bytes."""

    files: int
    bytes: int

    def __str__(self) -> str:
        return f"{self.files} file(s), {self.bytes / 1e6:.1f} MB"


def _unlocked(lock: Path) -> bool:
    """Whether ``lock`` exists and nobody holds a ``flock`` on it (its owner is dead)."""
    try:
        fd = os.open(lock, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as err:
        if err.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
            return False
        raise
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return True
    finally:
        os.close(fd)


def mapped_files(directory: Path = SHM_DIR) -> set[str]:
    """Names of the files under ``directory`` that a living process maps or holds open (of the
    processes this one may inspect: its user's, or all as root)."""
    names: set[str] = set()
    prefix = f"{directory}/"
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            maps = (proc / "maps").read_text(errors="replace")
            fds = list((proc / "fd").iterdir())
        except OSError:  # exited meanwhile, or another user's process
            continue
        paths = [line.split(maxsplit=5)[-1] for line in maps.splitlines() if prefix in line]
        for fd in fds:
            try:
                paths.append(os.readlink(fd))
            except OSError:  # closed meanwhile
                continue
        names.update(p[len(prefix) :].removesuffix(" (deleted)") for p in paths if p.startswith(prefix))
    return names


def dead_files(directory: Path = SHM_DIR) -> list[Path]:
    """The Fast DDS files under ``directory`` that no living process owns or maps."""
    try:
        names = {p.name for p in directory.iterdir()}
    except OSError:  # no /dev/shm (not Linux)
        return []
    in_use = mapped_files(directory)
    dead: list[Path] = []
    for name in sorted(names):
        segment = _SEGMENT_LOCK.match(name)
        if segment and _unlocked(directory / name):
            dead += [directory / segment[1], directory / name]
        elif _PORT.match(name):
            locks = [directory / f"{name}{s}" for s in ("_el", "_sl") if f"{name}{s}" in names]
            if name in in_use or not all(_unlocked(lock) for lock in locks):
                continue
            mutex = f"sem.{name}_mutex"
            dead += [directory / name, *locks, *([directory / mutex] if mutex in names else [])]
    return dead


def _removed(paths: list[Path]) -> Iterator[int]:
    for path in paths:
        try:
            size = path.stat().st_size
            path.unlink()
        except OSError:  # removed meanwhile, or not ours to remove
            continue
        yield size


def remove_dead_files(directory: Path = SHM_DIR) -> Removed:
    """Remove the Fast DDS shared-memory files of dead processes from ``directory``.

    Examples
    --------
    >>> removed = remove_dead_files()  # doctest: +SKIP
    >>> print(f"removed {removed}")  # doctest: +SKIP
    removed 4 file(s), 35.1 MB
    """
    sizes = list(_removed(dead_files(directory)))
    return Removed(files=len(sizes), bytes=sum(sizes))

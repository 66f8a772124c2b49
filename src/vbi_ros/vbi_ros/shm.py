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
user's, is taken to map none: run the nodes of one vehicle as one user). A file younger than
:data:`MIN_AGE_S`, or mapped by a living process, is never removed.

:func:`remove_dead_files` runs in every vbi node before its participant is created
(:func:`vbi_ros.entry.run_node`): it never touches a file a living process owns or maps.
"""

from __future__ import annotations

import fcntl
import os
import re
import stat
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

__all__ = ["SHM_DIR", "Removed", "dead_files", "mapped_files", "remove_dead_files"]

#: Where Fast DDS keeps its shared memory on Linux.
SHM_DIR = Path("/dev/shm")
_SEGMENT_LOCK = re.compile(r"^(fastrtps_[0-9a-f]{16})_el$")
_PORT = re.compile(r"^fastrtps_port\d+$")
#: Files younger than this [s] are left alone: a process may be creating them.
MIN_AGE_S = 2.0


@dataclass(frozen=True)
class Removed:
    """What :func:`remove_dead_files` removed: the number of files and their bytes."""

    files: int
    bytes: int

    def __str__(self) -> str:
        return f"{self.files} file(s), {self.bytes / 1e6:.1f} MB"


def _unlocked(lock: Path) -> bool:
    """Whether ``lock`` is a regular file nobody holds a ``flock`` on (its owner is dead)."""
    try:
        fd = os.open(lock, os.O_RDONLY | os.O_NONBLOCK | os.O_NOFOLLOW)
    except OSError:
        return False
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return False
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:  # held (EWOULDBLOCK), or not lockable: leave it
        return False
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return True
    finally:
        os.close(fd)


def _settled(path: Path, now: float) -> bool:
    """Whether ``path`` was last modified more than :data:`MIN_AGE_S` ago (not a lock file a
    process is creating now: Fast DDS opens a lock file before it takes the lock)."""
    try:
        return now - path.stat().st_mtime > MIN_AGE_S
    except OSError:
        return False


def mapped_files(directory: Path = SHM_DIR) -> set[str]:
    """Names of the files under ``directory`` that a living process maps or holds open (of the
    processes this one may inspect: its user's, or all as root)."""
    names: set[str] = set()
    prefix = f"{directory}/"
    for proc in Path("/proc").glob("[0-9]*"):
        try:  # the fds first: a process between mmap and close is seen in one of them
            fds = list((proc / "fd").iterdir())
            maps = (proc / "maps").read_text(errors="replace")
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
    in_use, now = mapped_files(directory), time.time()
    dead: list[Path] = []
    for name in sorted(names):
        segment = _SEGMENT_LOCK.match(name)
        if segment:
            # the lock file's age (a segment's own mtime moves with its writes, up to its owner's death)
            files = [directory / segment[1], directory / name]
            settled = _settled(directory / name, now)
            if settled and not {f.name for f in files} & in_use and _unlocked(directory / name):
                dead += files
        elif _PORT.match(name):
            locks = [directory / f"{name}{s}" for s in ("_el", "_sl") if f"{name}{s}" in names]
            if name in in_use or not _settled(directory / name, now):
                continue
            if not all(_settled(lock, now) and _unlocked(lock) for lock in locks):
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
    """Remove the Fast DDS shared-memory files of dead processes from ``directory``; never
    raises (a node must start whatever ``/dev/shm`` holds): a failure removes nothing.

    Examples
    --------
    >>> removed = remove_dead_files()  # doctest: +SKIP
    >>> print(f"removed {removed}")  # doctest: +SKIP
    removed 4 file(s), 35.1 MB
    """
    try:
        sizes = list(_removed(dead_files(directory)))
    except Exception:  # a clean-up must never keep a node from starting
        return Removed(files=0, bytes=0)
    return Removed(files=len(sizes), bytes=sum(sizes))

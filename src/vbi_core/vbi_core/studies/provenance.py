"""What made a study's results: the project's commit, the package versions, the machine's cores
and the wall time (issue 27), written beside the results as ``provenance.json`` and stated at the
head of the report."""

from __future__ import annotations

import datetime
import fcntl
import json
import os
import platform
import subprocess
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["PACKAGES", "commit", "provenance", "provenance_lines", "read_provenance", "write_provenance"]

#: The packages whose versions the report states.
PACKAGES: tuple[str, ...] = ("vbi_core", "numpy", "scipy", "matplotlib", "threadpoolctl")

_HERE = Path(__file__).resolve().parent


def commit(path: str | Path = _HERE) -> str:
    """The git commit (hex) of the checkout holding ``path``, ``+`` when its ``src/`` or
    ``benchmarks/`` have uncommitted changes; ``"unknown"`` outside a git checkout."""
    try:
        head = subprocess.run(
            ["git", "-C", str(path), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        top = subprocess.run(
            ["git", "-C", str(path), "rev-parse", "--show-toplevel"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", top, "status", "--porcelain", "--", "src", "benchmarks"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("+" if dirty else "")


def _version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "not installed"


def provenance(
    *,
    command: Sequence[str],
    studies: Sequence[str],
    backend: str,
    workers: int | None,
    wall: float,
    made_at: str | None = None,
) -> dict[str, Any]:
    """The facts of one ``vbi study`` invocation (JSON-ready).

    Parameters
    ----------
    command : sequence of str
        The ``vbi study`` arguments.
    studies : sequence of str
        The studies it ran.
    backend : str
    workers : int, optional
        Local worker processes asked for (None: all cores).
    wall : float
        Wall time of the invocation [s].
    made_at : str, optional
        The commit when it started (default: now, :func:`commit`).
    """
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        usable = os.cpu_count() or 1
    return {
        "command": "vbi study " + " ".join(command),
        "studies": list(studies),
        "commit": made_at if made_at is not None else commit(),
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "python": platform.python_version(),
        "packages": {p: _version(p) for p in PACKAGES},
        "cores": os.cpu_count() or 1,
        "usable_cores": usable,
        "machine": f"{platform.system()} {platform.machine()}",
        "backend": backend,
        "workers": workers,
        "wall_s": wall,
    }


def write_provenance(out_dir: str | Path, facts: dict[str, Any]) -> Path:
    """Add an invocation to ``out_dir/provenance.json``: earlier invocations keep the studies
    it did not rerun (and are dropped when none is left). ``vbi study`` writes it after each
    study (the same invocation with one study more replaces its previous entry)."""
    p = Path(out_dir) / "provenance.json"
    p.parent.mkdir(parents=True, exist_ok=True)
    rerun = set(facts.get("studies", ()))
    with (p.parent / ".provenance.lock").open("w") as lock:  # invocations sharing the folder
        fcntl.flock(lock, fcntl.LOCK_EX)
        kept = []
        for old in read_provenance(out_dir) or []:
            left = [n for n in old.get("studies", ()) if n not in rerun]
            if left:
                kept.append({**old, "studies": left})
        tmp = p.with_suffix(".tmp")
        tmp.write_text(json.dumps({"invocations": [*kept, facts]}, indent=1) + "\n")
        os.replace(tmp, p)
    return p


def read_provenance(out_dir: str | Path) -> list[dict[str, Any]] | None:
    """The invocations written by :func:`write_provenance` (oldest first), or None."""
    try:
        data = json.loads((Path(out_dir) / "provenance.json").read_text())
    except (OSError, ValueError):
        return None
    runs = data.get("invocations") if isinstance(data, dict) else None
    return [r for r in runs if isinstance(r, dict)] if isinstance(runs, list) else None


def provenance_lines(invocations: Sequence[dict[str, Any]]) -> list[str]:
    """The report's statement of what made it (markdown lines), one paragraph per invocation."""
    lines: list[str] = []
    for facts in invocations:
        pkgs = ", ".join(f"{k} {v}" for k, v in facts["packages"].items())
        workers = 1 if facts["backend"] == "serial" else facts["workers"] or facts["usable_cores"]
        studies = facts.get("studies", [])
        lines += [
            f"`{facts['command']}` on {facts['date']} made {', '.join(studies)}: commit "
            f"`{facts['commit']}`; Python {facts['python']}; {pkgs}; {facts['machine']}, {facts['cores']} "
            f"cores ({facts['usable_cores']} usable); {facts['backend']} backend, {workers} worker(s); "
            f"wall time of the invocation {facts['wall_s']:.0f} s.",
            "",
        ]
    return lines

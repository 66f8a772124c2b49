"""What the A/B benchmarks share (``ab_core.py``, ``ab_calibrated.py``): another commit's
``vbi_core`` checked out into a temporary git worktree (A) beside this tree's (B), and a workload
run in a fresh subprocess with one or the other on ``PYTHONPATH``, alternating A and B round by
round so that the machine's load (2 cores, often shared) hits both alike."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


@contextmanager
def sides(base: str, tmp: Path) -> Iterator[dict[str, Path]]:
    """``{"A": base's vbi_core, "B": this tree's}``, ``base`` checked out under ``tmp`` meanwhile."""
    wt = tmp / "base"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", str(wt), base], check=True)
    try:
        yield {"A": wt / "src" / "vbi_core", "B": ROOT / "src" / "vbi_core"}
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)], check=True)


def run_workload(core: Path, workload: str, *args: str) -> dict[str, Any]:
    """Run ``workload`` (``python -c``, ``args`` its argv) with ``core`` first on the path; the
    JSON object its last line prints, less its ``file`` (checked to be ``core``'s)."""
    env = dict(os.environ, PYTHONPATH=str(core))
    res = subprocess.run(
        [sys.executable, "-c", workload, *args], env=env, capture_output=True, text=True, check=True
    )
    data: dict[str, Any] = json.loads(res.stdout.strip().splitlines()[-1])
    if not str(data.pop("file")).startswith(str(core)):
        raise SystemExit(f"the workload did not import vbi_core from {core}")
    return data


def alternate(
    cores: dict[str, Path], rounds: int, run: Callable[[Path], dict[str, Any]]
) -> Iterator[tuple[str, dict[str, Any]]]:
    """``(side, run(core))`` for A then B, ``rounds`` times."""
    for _ in range(rounds):
        for side, core in cores.items():
            yield side, run(core)

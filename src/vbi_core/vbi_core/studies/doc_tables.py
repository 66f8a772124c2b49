"""Tables of the documentation that a study makes, kept in step with its committed summary.

A markdown table preceded by the marker line ``<!-- study-table: NAME -->`` (a blank line may
follow it) is the table of ``STUDY_DIR/NAME/summary.json`` as the report renders it
(:func:`~vbi_core.studies.report.study_table`). After ``vbi study … --out STUDY_DIR``,
``python -m vbi_core.studies.doc_tables STUDY_DIR FILE…`` rewrites every marked table of the
files from the summaries; :func:`stale_tables` names the marked tables that differ (the tests'
check), ignoring columns of timings (``… time [s]``), which no two runs share.
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Sequence
from pathlib import Path

from ..errors import ConfigError

__all__ = ["MARKER", "expected_table", "marked_tables", "stale_tables", "sync_tables"]

#: The marker line before a table made by a study.
MARKER = re.compile(r"^<!-- study-table: ([\w-]+) -->\s*$")


def marked_tables(lines: Sequence[str]) -> list[tuple[str, int, int]]:
    """``(study name, first line, end line)`` of every marked table (0-based, end exclusive)."""
    out = []
    for i, line in enumerate(lines):
        m = MARKER.match(line)
        if m is None:
            continue
        j = i + 1
        while j < len(lines) and not lines[j].strip():
            j += 1
        k = j
        while k < len(lines) and lines[k].lstrip().startswith("|"):
            k += 1
        if k == j:
            raise ConfigError(f"line {i + 1}: the study-table marker of {m.group(1)} is followed by no table")
        out.append((m.group(1), j, k))
    return out


def expected_table(name: str, study_dir: str | Path) -> list[str]:
    """The table of study ``name`` from ``study_dir/name/summary.json``."""
    from .report import study_table

    path = Path(study_dir) / name / "summary.json"
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise ConfigError(f"no readable summary of study {name!r} at {path}: {err}") from err
    return study_table(summary)


def _without_timing(table: Sequence[str]) -> list[list[str]]:
    cells = [[c.strip() for c in row.strip().strip("|").split("|")] for row in table]
    keep = [j for j, head in enumerate(cells[0]) if "time [s]" not in head] if cells else []
    return [[row[j] for j in keep if j < len(row)] for row in cells]


def stale_tables(path: str | Path, study_dir: str | Path) -> list[str]:
    """The marked tables of the markdown file ``path`` that differ from their study's summary
    (timing columns aside), each as ``FILE:LINE: study NAME``."""
    lines = Path(path).read_text().splitlines()
    return [
        f"{path}:{start + 1}: study {name}"
        for name, start, end in marked_tables(lines)
        if _without_timing(lines[start:end]) != _without_timing(expected_table(name, study_dir))
    ]


def sync_tables(path: str | Path, study_dir: str | Path) -> int:
    """Rewrite the marked tables of ``path`` from the summaries; returns how many changed."""
    p = Path(path)
    lines = p.read_text().splitlines()
    changed = 0
    for name, start, end in reversed(marked_tables(lines)):
        new = expected_table(name, study_dir)
        if lines[start:end] != new:
            lines[start:end] = new
            changed += 1
    if changed:
        p.write_text("\n".join(lines) + "\n")
    return changed


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m vbi_core.studies.doc_tables STUDY_DIR FILE…``"""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) < 2:
        print("usage: python -m vbi_core.studies.doc_tables STUDY_DIR FILE...", file=sys.stderr)
        return 2
    study_dir, files = args[0], args[1:]
    for f in files:
        n = sync_tables(f, study_dir)
        if n:
            print(f"{f}: {n} table(s) rewritten from {study_dir}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

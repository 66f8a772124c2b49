"""The core installs whole from a wheel (every subpackage and data file), not only editable."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "src" / "vbi_core"


def test_the_core_wheel_holds_every_subpackage_and_data_file(tmp_path: Path) -> None:
    src = tmp_path / "vbi_core"  # a copy: building leaves build/ and egg-info beside setup.py
    shutil.copytree(CORE, src, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "-q",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            str(tmp_path),
            str(src),
        ],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("vbi_core-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    sources = {
        str(p.relative_to(CORE))
        for p in (CORE / "vbi_core").rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    }
    assert sources <= names, sorted(sources - names)
    assert any(n.endswith("entry_points.txt") for n in names)

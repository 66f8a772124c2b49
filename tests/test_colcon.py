"""ros2_ws builds with colcon (from PyPI) against the venv's ament prefix, with and without
``--symlink-install``, and a node starts from ``install/`` (what a ROS user does on Jazzy).

The interface package (ament_cmake, a C++ build of ~2 min) is left out: the Python packages
built here do not depend on it, and the bootstrap builds it the same way with cmake.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ["vbi_core", "vbi_ros", "vbi_sim_node"]


@pytest.mark.parametrize("symlink", [True, False], ids=["symlink-install", "install"])
def test_the_workspace_builds_with_colcon_and_a_node_runs_from_install(
    tmp_path: Path, ros_env: dict[str, str], symlink: bool
) -> None:
    colcon = Path(sys.prefix) / "bin" / "colcon"
    ws = tmp_path / "ws"
    shutil.copytree(ROOT / "ros2_ws" / "src", ws / "src", symlinks=False)
    env = dict(
        os.environ, AMENT_PREFIX_PATH=sys.prefix, PATH=f"{Path(sys.prefix) / 'bin'}:{os.environ['PATH']}"
    )
    cmd = [str(colcon), "build", "--packages-select", *PACKAGES, *(["--symlink-install"] if symlink else [])]
    res = subprocess.run(cmd, cwd=ws, env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert f"Summary: {len(PACKAGES)} packages finished" in res.stdout
    node = ws / "install" / "vbi_sim_node" / "lib" / "vbi_sim_node" / "vbi_sim_node"
    run = (
        f"source {ws / 'install' / 'setup.bash'} && "
        'python -c "import vbi_core as c, vbi_sim_node as s; print(c.__file__); print(s.__file__)" && '
        f"{node} --ros-args -p crossings:=1 -p exit_when_done:=true -p startup_wait:=0.0 "
        "-p subscribers:=0 -p real_time_factor:=0.0 -p approach:=10.0"
    )
    out = subprocess.run(["bash", "-c", run], cwd=ws, env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    files = out.stdout.splitlines()[:2]
    assert all(str(ws) in f for f in files), files  # imported from the workspace, not the editable install
    assert "done: published" in out.stdout + out.stderr

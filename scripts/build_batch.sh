#!/usr/bin/env bash
# Build the C extension _vbi_batch (src/vbi_ros/csrc: batched publish/take over rcl) into the
# venv's site-packages, with the cmake and compiler that build vbi_interfaces.
# Usage: scripts/build_batch.sh VENV   (called by scripts/bootstrap.sh after build_interfaces.sh)
# A failed build is not fatal: vbi_ros.batch then falls back to rclpy's per-message path and
# warns once per process (VBI_BATCH=python forces that fallback).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$1"
PY="$VENV/bin/python"
CMAKE="$(command -v cmake || echo "$VENV/bin/cmake")"
SITE="$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["platlib"])')"
PYINC="$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')"
SUFFIX="$("$PY" -c 'import sysconfig; print(sysconfig.get_config_var("EXT_SUFFIX"))')"
BUILD="$VENV/build/vbi_batch"
rm -rf "$BUILD"
mkdir -p "$BUILD"
export AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV" PATH="$VENV/bin:$PATH"
if {
  "$CMAKE" -S "$ROOT/src/vbi_ros/csrc" -B "$BUILD" -DVBI_ROS_PREFIX="$VENV" -DVBI_PYTHON_INCLUDE="$PYINC" -DVBI_EXT_SUFFIX="$SUFFIX" \
    -DCMAKE_BUILD_TYPE=Release -DVBI_BATCH_DESTINATION="$SITE" \
    -DCMAKE_INSTALL_RPATH="$VENV/lib" -DCMAKE_BUILD_WITH_INSTALL_RPATH=ON
  "$CMAKE" --build "$BUILD" -j 2
  "$CMAKE" --install "$BUILD"
} > "$BUILD/build.log" 2>&1 && "$PY" -c "import rclpy, _vbi_batch" >> "$BUILD/build.log" 2>&1; then
  echo "build_batch: _vbi_batch built into $SITE" >&2
else
  echo "build_batch: the C extension _vbi_batch did not build (see $BUILD/build.log); the nodes use rclpy's per-message path" >&2
  tail -5 "$BUILD/build.log" >&2 || true
fi

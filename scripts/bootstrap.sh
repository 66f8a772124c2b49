#!/usr/bin/env bash
# Create or reuse .venv with the pinned requirements and the project's packages (editable).
# Sourced by ./run-demo.sh and ./run-tests.sh; safe to run again (reuses what is there).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
STAMP="$VENV/.vbi-installed"

pick_python() {
  for py in python3.11 python3; do
    if command -v "$py" >/dev/null 2>&1 && "$py" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
      echo "$py"; return 0
    fi
  done
  return 1
}

install_inputs() {
  cat "$ROOT/requirements.txt" "$ROOT/scripts/build_interfaces.sh"
  cat "$ROOT"/src/vbi_interfaces/msg/*.msg "$ROOT"/src/vbi_interfaces/CMakeLists.txt
  cat "$ROOT/scripts/build_batch.sh" "$ROOT"/src/vbi_ros/csrc/*
  for f in "$ROOT"/src/*/pyproject.toml "$ROOT"/src/*/setup.py "$ROOT"/src/*/setup.cfg; do
    if [ -f "$f" ]; then echo "$f"; cat "$f"; fi
  done
}
want="$(install_inputs | sha256sum | cut -d' ' -f1)"
if [ -x "$VENV/bin/python" ] && [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want" ]; then
  return 0 2>/dev/null || exit 0
fi

PY="$(pick_python)" || {
  echo "bootstrap: Python 3.11 is required (the ros-jazzy wheels are built for it); found: $(python3 --version 2>&1)" >&2
  exit 1
}
if [ ! -x "$VENV/bin/python" ]; then
  if ! "$PY" -m venv "$VENV" 2>/dev/null; then
    # Debian's python3 ships venv/ensurepip separately
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
      echo "bootstrap: installing python3-venv with apt-get" >&2
      apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
      rm -rf "$VENV"; "$PY" -m venv "$VENV"
    else
      echo "bootstrap: '$PY -m venv' failed; install python3-venv (sudo apt-get install python3-venv)" >&2
      exit 1
    fi
  fi
fi
echo "bootstrap: installing pinned dependencies into $VENV (first run takes about a minute)" >&2
"$VENV/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip >/dev/null
"$VENV/bin/python" -m pip install -q --disable-pip-version-check -r "$ROOT/requirements.txt"
echo "bootstrap: building the message package vbi_interfaces" >&2
bash "$ROOT/scripts/build_interfaces.sh" "$VENV"
echo "bootstrap: building the batched publish/take extension _vbi_batch" >&2
bash "$ROOT/scripts/build_batch.sh" "$VENV"
for pkg in "$ROOT"/src/*/; do
  if [ -f "$pkg/pyproject.toml" ] || [ -f "$pkg/setup.py" ]; then
    "$VENV/bin/python" -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e "$pkg"
  fi
done
echo "$want" > "$STAMP"

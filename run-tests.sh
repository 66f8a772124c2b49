#!/usr/bin/env bash
# Lint (ruff), type-check (mypy) and the whole test suite (pytest); installs what it needs.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck source=scripts/bootstrap.sh
source "$ROOT/scripts/bootstrap.sh"
cd "$ROOT"
echo "== ruff"; .venv/bin/ruff check src tests benchmarks
echo "== ruff format"; .venv/bin/ruff format --check src tests benchmarks
echo "== mypy"; .venv/bin/mypy
if [ $# -gt 0 ]; then echo "== pytest $*"; exec .venv/bin/pytest "$@"; fi
# The tests without ROS nodes on every core (pytest-xdist), then the ones that run nodes
# (marked live, tests/conftest.py) one at a time: a live test waits for events, never for a
# fixed time, but its nodes are not made to share the machine with the rest of the suite.
status=0
echo "== pytest, tests without nodes, on every core"; .venv/bin/pytest -n auto -m "not live" || status=$?
echo "== pytest, tests that run ROS 2 nodes, one at a time"; .venv/bin/pytest -m live || status=$?
exit "$status"

#!/usr/bin/env bash
# Regenerate the committed study results (issue 27): every study of `vbi study all`,
# recomputed without cache into docs/study/ (results.csv,
# figures, summaries, provenance.json, report.md), then the tables of README.md and docs/*.md
# marked `<!-- study-table: NAME -->` rewritten from those summaries.
# tests/test_committed_results.py fails until this has been run after a change of the numbers.
# Usage: scripts/regenerate-study.sh [vbi study options, e.g. --workers 2]
# (estimated from this session's runs: ~40 CPU-minutes, ~20 min on 2 idle cores; far longer on a loaded machine)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
rm -rf docs/study/*/ docs/study/provenance.json docs/study/report.md
nice -n 10 .venv/bin/vbi study all --out docs/study --no-cache --no-progress "$@"
.venv/bin/python -m vbi_core.studies.doc_tables docs/study README.md docs/*.md

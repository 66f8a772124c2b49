"""A/B benchmark of the core against another commit: simulation and identification times.

    .venv/bin/python benchmarks/ab_core.py BASE_REV [--rounds N]

Checks ``BASE_REV`` out into a temporary git worktree and times the same workload (simulate a
crossing of each paper bridge at 20 m/s; identify it) with that commit's ``vbi_core`` and with
this tree's, in fresh subprocesses, alternating A and B for ``--rounds`` rounds so that the
machine's load (2 cores, often shared) hits both alike. Prints the minimum and median of each and
the ratio of the minima (B/A; < 1 is faster). Uses only the public API that both commits share.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

from ab import alternate, run_workload, sides

WORKLOAD = r"""
import json, sys, time
import vbi_core
from vbi_core import AxleRecord, Bridge, Scenario, identify_damping, simulate_crossing
out = {"file": vbi_core.__file__}
for span in ("15m", "25m", "35m"):
    sc = Scenario(bridge=Bridge.preset(span, damping_ratio=0.03), speed=20.0)
    t0 = time.perf_counter(); cr = simulate_crossing(sc); t1 = time.perf_counter()
    rec, _ = AxleRecord.from_crossing(cr)
    t2 = time.perf_counter(); est = identify_damping(rec, sc.vehicle, sc.bridge); t3 = time.perf_counter()
    out[f"simulate {span}"] = t1 - t0
    out[f"identify {span}"] = t3 - t2
    out[f"estimate {span}"] = est.damping_refined
print(json.dumps(out))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("base", help="git revision to compare against (A)")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    times: dict[str, dict[str, list[float]]] = {"A": {}, "B": {}}
    with tempfile.TemporaryDirectory() as tmp, sides(args.base, Path(tmp)) as cores:
        for side, data in alternate(cores, args.rounds, lambda core: run_workload(core, WORKLOAD)):
            for key, val in data.items():
                times[side].setdefault(key, []).append(val)
    print(f"A = {args.base}, B = this tree; {args.rounds} alternating rounds, fresh process each")
    print("| workload | A min [s] | A median [s] | B min [s] | B median [s] | B/A (min) |")
    print("|---|---|---|---|---|---|")
    for key in times["A"]:
        if key.startswith("estimate"):
            same = times["A"][key][0] == times["B"][key][0]
            print(
                f"| {key} | {times['A'][key][0]:.6f} | | {times['B'][key][0]:.6f} | | {'identical' if same else 'DIFFERENT'} |"
            )
            continue
        a, b = times["A"][key], times["B"][key]
        print(
            f"| {key} | {min(a):.3f} | {statistics.median(a):.3f} | {min(b):.3f} | "
            f"{statistics.median(b):.3f} | {min(b) / min(a):.2f} |"
        )


if __name__ == "__main__":
    main()

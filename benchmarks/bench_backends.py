"""The same study on the three backends: wall time and whether the results are identical.

    .venv/bin/python benchmarks/bench_backends.py [--study fig10] [--workers 2]

Runs the study serially, on a local process pool and on a Dask ``LocalCluster`` (processes, one
thread each), without the cache, and compares every result field bit for bit.
"""

from __future__ import annotations

import argparse
import json

from vbi_core.studies.definitions import PAPER_STUDIES
from vbi_core.studies.runner import execute


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--study", default="fig10")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    from distributed import LocalCluster

    jobs = PAPER_STUDIES[args.study].jobs()
    runs = {
        "serial": execute(jobs, backend="serial"),
        "local": execute(jobs, backend="local", workers=args.workers),
    }
    with LocalCluster(
        n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    ) as cluster:
        runs["dask"] = execute(jobs, backend="dask", dask_address=cluster.scheduler_address)
    ref = json.dumps([r.to_dict() for r in runs["serial"].results])
    print(f"study {args.study}: {len(jobs)} runs, {args.workers} workers")
    print("| backend | wall [s] | speed-up vs serial | results identical to serial |")
    print("|---|---|---|---|")
    for name, run in runs.items():
        same = json.dumps([r.to_dict() for r in run.results]) == ref
        print(
            f"| {name} | {run.wall:.1f} | {runs['serial'].wall / run.wall:.2f} | {'yes' if same else 'NO'} |"
        )


if __name__ == "__main__":
    main()

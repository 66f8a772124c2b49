"""``vbi study``: the paper's parametric studies and studies of one's own."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from ..errors import ConfigError


def _study_parser(sub: Any) -> None:
    p = sub.add_parser(
        "study",
        help="run the paper's parametric studies (or your own) with figures and a report",
        description="Run studies: 'all', paper study names (see 'vbi study list') or YAML study files.",
    )
    p.add_argument("names", nargs="+", help="'list', 'all', study names or .yaml files")
    p.add_argument("--out", default="study-results", help="output folder (default: %(default)s)")
    p.add_argument("--cache", help="result cache folder (default: OUT/.cache)")
    p.add_argument("--no-cache", action="store_true", help="recompute every run")
    p.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    p.add_argument("--serial", action="store_true", help="run in this process only")
    p.add_argument("--dask", metavar="ADDRESS", help="run on the Dask scheduler at ADDRESS")
    p.add_argument("--reduced", action="store_true", help="a small grid of each study (quick check)")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--no-progress", action="store_true")


def _cmd_study(args: argparse.Namespace) -> int:
    from ..studies.campaign import run_study
    from ..studies.definitions import PAPER_STUDIES, select
    from ..studies.provenance import commit, provenance, write_provenance
    from ..studies.report import render_report
    from ..studies.runner import Backend, ResultCache

    if args.names == ["list"]:
        for name, st in PAPER_STUDIES.items():
            print(f"{name:<16} {st.figure:<12} {len(st.jobs()):>4} runs  {st.title}")
        return 0
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be ≥ 1 (got {args.workers})")
    if sum(bool(v) for v in (args.serial, args.dask)) > 1:
        raise ConfigError("choose one of --serial and --dask")
    backend: Backend = "serial" if args.serial else "dask" if args.dask else "local"
    studies = select(args.names)
    if args.reduced:
        studies = [st.reduced() for st in studies]
    out = Path(args.out)
    cache = None if args.no_cache else ResultCache(args.cache or out / ".cache")
    t0 = time.perf_counter()
    made_at = commit()  # the code that runs: what the checkout holds when it starts
    done: list[str] = []
    for st in studies:
        summary = run_study(
            st,
            out,
            cache=cache,
            backend=backend,
            workers=args.workers,
            dask_address=args.dask,
            progress=not args.no_progress,
            figures=not args.no_figures,
            made_at=made_at,
        )
        print(f"{st.name}: {summary['runs']} runs ({summary['cached']} cached) in {summary['wall_s']:.1f} s")
        done.append(st.name)
        # after each study, so that an interrupted invocation still says what made what it finished
        facts = provenance(
            command=[*args.names, *(["--reduced"] if args.reduced else [])],
            studies=done,
            backend=backend,
            workers=args.workers,
            wall=time.perf_counter() - t0,
            made_at=made_at,
        )
        write_provenance(out, facts)
    report = render_report(out)
    print(f"report: {report}")
    return 0

"""``vbi history STORE`` and ``vbi report STORE --out DIR``: what the estimate store says of
each bridge (issue 26)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from .common import _json


def _change_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("store", type=Path, help="SQLite estimate store (vbi identify --store, the nodes' store)")
    p.add_argument("--bridge", metavar="ID", help="this bridge only")
    p.add_argument(
        "--false-alarm-rate",
        type=float,
        default=1e-3,
        help="change test: alarms per crossing of a bridge that does not change (default %(default)g)",
    )
    p.add_argument(
        "--reference", type=int, default=40, help="change test: reference crossings (default %(default)d)"
    )
    p.add_argument(
        "--shift",
        type=float,
        default=1.0,
        help="change test: the change it is tuned for, in standard errors of one crossing "
        "(default %(default)g)",
    )


def _monitoring_parsers(sub: Any) -> None:
    p = sub.add_parser("history", help="each bridge's fused estimate, trend and change verdict from a store")
    _change_args(p)
    p.add_argument("--json", action="store_true", help="machine-readable output")
    r = sub.add_parser("report", help="static HTML report of an estimate store: one page per bridge")
    _change_args(r)
    r.add_argument("--out", type=Path, required=True, help="output directory (created)")


def _histories(args: argparse.Namespace) -> list[Any]:
    from ..monitoring.change import ChangeOptions
    from ..monitoring.history import bridge_history
    from ..monitoring.store import EstimateStore

    if not args.store.is_file():
        raise ConfigError(f"estimate store {str(args.store)!r} does not exist")
    opts = ChangeOptions(false_alarm_rate=args.false_alarm_rate, reference=args.reference, shift=args.shift)
    with EstimateStore(args.store) as store:
        ids = store.bridges()
        if args.bridge is not None:
            if args.bridge not in ids:
                raise ConfigError(
                    f"bridge {args.bridge!r} is not in the store (bridges: {', '.join(ids) or 'none'})"
                )
            ids = [args.bridge]
        return [bridge_history(b, store.records(b), options=opts) for b in ids]


def _pct(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{100 * v:.3f} %"


def _cmd_history(args: argparse.Namespace) -> int:
    hist = _histories(args)
    if args.json:
        print(_json({"store": str(args.store), "bridges": [h.to_dict() for h in hist]}))
        return 0
    if not hist:
        print(f"store       {args.store}: no estimates")
    for h in hist:
        f, t = h.fused, h.test
        lo, hi = f.interval
        print(f"bridge      {h.bridge_id}: {len(h.records)} crossing(s) by {', '.join(h.vehicles)}")
        print(
            f"  fused     xi = {_pct(f.damping)} (90 % {_pct(lo)}-{_pct(hi)}), "
            f"{f.n_used} used, {f.n_rejected} not"
        )
        trend = (
            "-" if not math.isfinite(h.slope) else f"{100 * h.slope:+.4f} ± {100 * h.slope_std:.4f} %/year"
        )
        print(f"  trend     {trend}")
        alarm = h.alarm_record
        if alarm is None:
            print(
                f"  verdict   {t.verdict} (CUSUM h = {t.h:.2f}, k = {t.k:.2f}, "
                f"{t.n_reference} reference crossings)"
            )
        else:
            way = "rose" if t.directions[0] > 0 else "fell"
            print(
                f"  verdict   CHANGED: xi {way} (alarm at the crossing of {alarm.vehicle} ending "
                f"{alarm.crossing_time:.3f} s; since then xi = {_pct(h.recent.damping)} over "
                f"{h.recent.n_used} crossing(s), reference {_pct(t.reference_damping)})"
            )
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from ..monitoring.report import write_report

    index = write_report(_histories(args), args.out, store=str(args.store))
    print(f"report      {index}")
    return 0

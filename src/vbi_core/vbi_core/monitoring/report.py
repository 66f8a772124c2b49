"""``vbi report STORE --out DIR``: a static HTML page per bridge and an index (issue 26).

Plain HTML with inline SVG figures (no script, no library, no network): the page of a bridge
shows its verdict, the trend of ξ with each crossing's 90 % interval (coloured by vehicle), the
reference mean and the alarm, the CUSUM statistics against their threshold, and the table of
its crossings. ``index.html`` lists the bridges with their verdicts and shows each one's trend.
"""

from __future__ import annotations

import datetime
import html
import math
import re
from collections.abc import Sequence
from pathlib import Path

from .history import BridgeHistory

__all__ = ["write_report"]

COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")
W, H, L, R, T, B = 760, 300, 64, 16, 16, 40  # figure size and margins [px]

CSS = """
body { font-family: sans-serif; margin: 2em auto; max-width: 62em; color: #222; }
table { border-collapse: collapse; margin: 1em 0; }
td, th { border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: right; }
th { background: #eee; }
.changed { color: #b00; font-weight: bold; }
.nochange { color: #070; }
figure { margin: 1em 0; }
figcaption { font-size: 0.9em; color: #555; }
"""


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _pct(v: float, digits: int = 3) -> str:
    return "–" if not math.isfinite(v) else f"{100 * v:.{digits}f} %"


def _page(title: str, body: list[str]) -> str:
    return "\n".join(
        [
            "<!DOCTYPE html>",
            '<html lang="en"><head><meta charset="utf-8">',
            f"<title>{_e(title)}</title>",
            '<link rel="icon" href="data:,">',
            f"<style>{CSS}</style></head><body>",
            *body,
            "</body></html>",
            "",
        ]
    )


def _scale(lo: float, hi: float, a: float, b: float):  # type: ignore[no-untyped-def]
    span = hi - lo if hi > lo else 1.0
    return lambda v: a + (v - lo) / span * (b - a)


def _axes(xlab: str, ylab: str, ylo: float, yhi: float, fy, fmt: str) -> list[str]:  # type: ignore[no-untyped-def]
    out = [
        f'<rect x="{L}" y="{T}" width="{W - L - R}" height="{H - T - B}" fill="none" stroke="#888"/>',
        f'<text x="{(L + W - R) / 2}" y="{H - 6}" text-anchor="middle" font-size="12">{_e(xlab)}</text>',
        f'<text x="14" y="{(T + H - B) / 2}" text-anchor="middle" font-size="12" '
        f'transform="rotate(-90 14 {(T + H - B) / 2})">{_e(ylab)}</text>',
    ]
    for k in range(5):
        v = ylo + (yhi - ylo) * k / 4
        y = fy(v)
        out.append(f'<line x1="{L - 4}" x2="{L}" y1="{y:.1f}" y2="{y:.1f}" stroke="#888"/>')
        out.append(
            f'<text x="{L - 6}" y="{y + 4:.1f}" text-anchor="end" font-size="11">{fmt.format(v)}</text>'
        )
    return out


def _trend_svg(h: BridgeHistory) -> str:
    use = [r for r in h.records if r.usable]
    if not use:
        return (
            '<svg xmlns="http://www.w3.org/2000/svg" class="trend" width="760" height="40">'
            '<text x="10" y="25">no usable crossing</text></svg>'
        )
    n = len(use)
    lows = [r.interval[0] if math.isfinite(r.interval[0]) else r.damping - 1.645 * r.std for r in use]
    highs = [r.interval[1] if math.isfinite(r.interval[1]) else r.damping + 1.645 * r.std for r in use]
    ylo, yhi = 100 * min(lows), 100 * max(highs)
    pad = 0.05 * (yhi - ylo or 1.0)
    ylo, yhi = ylo - pad, yhi + pad
    fx = _scale(-0.5, n - 0.5, L, W - R)
    fy = _scale(ylo, yhi, H - B, T)
    colour = {v: COLOURS[i % len(COLOURS)] for i, v in enumerate(h.vehicles)}
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" class="trend" width="{W}" height="{H}" role="img">']
    out += _axes("usable crossing (time order)", "damping ratio ξ [%]", ylo, yhi, fy, "{:.2f}")
    t = h.test
    if math.isfinite(t.reference_damping):
        y = fy(100 * t.reference_damping)
        out.append(
            f'<line x1="{L}" x2="{W - R}" y1="{y:.1f}" y2="{y:.1f}" stroke="#555" stroke-dasharray="5 4"/>'
        )
        x = fx(t.n_reference - 0.5)
        out.append(f'<line x1="{x:.1f}" x2="{x:.1f}" y1="{T}" y2="{H - B}" stroke="#aaa"/>')
    for j, a in enumerate(t.alarms):  # the first alarm across the plot; the later ones as ticks
        x = fx(a)
        y0 = T if j == 0 else T + 8
        out.append(
            f'<line class="alarm" x1="{x:.1f}" x2="{x:.1f}" y1="{T}" y2="{H - B if j == 0 else y0:.1f}" '
            f'stroke="#b00" stroke-width="{2 if j == 0 else 1}"/>'
        )
    for i, r in enumerate(use):
        x, c = fx(i), colour[r.vehicle]
        out.append(
            f'<line x1="{x:.1f}" x2="{x:.1f}" y1="{fy(100 * lows[i]):.1f}" y2="{fy(100 * highs[i]):.1f}" '
            f'stroke="{c}" stroke-opacity="0.5"/>'
        )
        out.append(f'<circle cx="{x:.1f}" cy="{fy(100 * r.damping):.1f}" r="2.5" fill="{c}"/>')
    for i, v in enumerate(h.vehicles):
        y = T + 14 + 14 * i
        out.append(f'<circle cx="{W - R - 90}" cy="{y - 4}" r="4" fill="{colour[v]}"/>')
        out.append(f'<text x="{W - R - 80}" y="{y}" font-size="11">{_e(v)}</text>')
    out.append("</svg>")
    return "\n".join(out)


def _cusum_svg(h: BridgeHistory) -> str:
    t = h.test
    vals = [(i, u, lo) for i, (u, lo) in enumerate(zip(t.upper, t.lower, strict=True)) if math.isfinite(u)]
    if not vals:
        return ""
    n = len(t.upper)
    yhi = max(t.h * 1.1, max(max(u, lo) for _, u, lo in vals))
    fx = _scale(-0.5, n - 0.5, L, W - R)
    fy = _scale(0.0, yhi, H - B, T)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" class="cusum" width="{W}" height="{H}" role="img">']
    out += _axes("usable crossing (time order)", "CUSUM statistic [-]", 0.0, yhi, fy, "{:.1f}")
    y = fy(t.h)
    out.append(
        f'<line x1="{L}" x2="{W - R}" y1="{y:.1f}" y2="{y:.1f}" stroke="#b00" stroke-dasharray="5 4"/>'
    )
    for k, colour in ((1, "#d62728"), (2, "#1f77b4")):  # S+ (rising), S- (falling)
        pts = " ".join(f"{fx(v[0]):.1f},{fy(v[k]):.1f}" for v in vals)
        out.append(f'<polyline points="{pts}" fill="none" stroke="{colour}"/>')
    out.append("</svg>")
    return "\n".join(out)


def _verdict_html(h: BridgeHistory) -> str:
    t = h.test
    if t.verdict == "changed":
        a = h.alarm_record
        way = "rose" if t.directions[0] > 0 else "fell"
        when = f" at the crossing of {_e(a.vehicle)} ending {_utc(a.crossing_time)}" if a else ""
        return (
            f'<p class="changed">CHANGED: ξ {way}{when} (reference {_pct(t.reference_damping)}, '
            f"since then {_pct(h.recent.damping)}).</p>"
        )
    cls = "nochange" if t.verdict == "no change" else ""
    return (
        f'<p class="{cls}">{_e(t.verdict.capitalize())} (CUSUM h = {t.h:.2f}, k = {t.k:.2f}; '
        f"{t.n_reference} reference crossings).</p>"
    )


def _utc(t: float) -> str:
    """A crossing's time as UTC date and time (to the millisecond)."""
    return datetime.datetime.fromtimestamp(t, datetime.UTC).strftime("%Y-%m-%d %H:%M:%S.%f")[:-3]


def _slug(bridge_id: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", bridge_id) or "bridge"


def _bridge_page(h: BridgeHistory) -> str:
    f = h.fused
    trend = "–" if not math.isfinite(h.slope) else f"{100 * h.slope:+.4f} ± {100 * h.slope_std:.4f} %/year"
    body = [
        f"<h1>Bridge {_e(h.bridge_id)}</h1>",
        '<p><a href="index.html">all bridges</a></p>',
        _verdict_html(h),
        "<table><tr><th>crossings</th><th>vehicles</th>"
        f"<th>fused ξ{' (before the alarm)' if h.alarm_record else ''}</th><th>90 % interval</th>"
        "<th>trend</th></tr>",
        f"<tr><td>{len(h.records)}</td><td>{_e(', '.join(h.vehicles))}</td><td>{_pct(f.damping)}</td>"
        f"<td>{_pct(f.interval[0])} – {_pct(f.interval[1])}</td>"
        f"<td>{trend}</td></tr>",
        "</table>",
        '<figure class="trend">',
        _trend_svg(h),
        "<figcaption>ξ of each usable crossing with its 90 % interval, by vehicle; dashed: the "
        "reference mean (grey bar: end of the reference period); red: an alarm.</figcaption></figure>",
    ]
    cus = _cusum_svg(h)
    if cus:
        body += [
            '<figure class="cusum">',
            cus,
            "<figcaption>The two CUSUM statistics (red: ξ rising, blue: falling) and their threshold h."
            "</figcaption></figure>",
        ]
    body.append(
        "<h2>Crossings</h2><table><tr><th>end (UTC)</th><th>vehicle</th><th>ξ</th><th>90 % interval</th>"
        "<th>status</th><th>source</th></tr>"
    )
    for r in h.records:
        body.append(
            f"<tr><td>{_utc(r.crossing_time)}</td><td>{_e(r.vehicle)}</td><td>{_pct(r.damping)}</td>"
            f"<td>{_pct(r.interval[0])} – {_pct(r.interval[1])}</td><td>{_e(r.status)}</td>"
            f"<td>{_e(r.source)} #{r.crossing_index}</td></tr>"
        )
    body.append("</table>")
    return _page(f"vbi monitoring: bridge {h.bridge_id}", body)


def write_report(histories: Sequence[BridgeHistory], out: str | Path, *, store: str = "") -> Path:
    """Write ``out/index.html`` and ``out/bridge_ID.html`` per bridge; returns the index's path."""
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    rows, figures = [], []
    for h in histories:
        name = f"bridge_{_slug(h.bridge_id)}.html"
        (root / name).write_text(_bridge_page(h), encoding="utf-8")
        cls = "changed" if h.verdict == "changed" else ("nochange" if h.verdict == "no change" else "")
        rows.append(
            f'<tr><td><a href="{_e(name)}">{_e(h.bridge_id)}</a></td><td>{len(h.records)}</td>'
            f'<td>{_pct(h.fused.damping)}</td><td class="{cls}">{_e(h.verdict)}</td></tr>'
        )
        figures.append(
            f'<figure class="trend" id="{_e(_slug(h.bridge_id))}">{_trend_svg(h)}'
            f'<figcaption><a href="{_e(name)}">{_e(h.bridge_id)}</a>: ξ of each crossing; '
            f"{_e(h.verdict)}</figcaption></figure>"
        )
    body = [
        "<h1>Bridge monitoring</h1>",
        f"<p>Estimate store {_e(store)}: {len(histories)} bridge(s).</p>",
        "<table><tr><th>bridge</th><th>crossings</th><th>fused ξ</th><th>verdict</th></tr>",
        *rows,
        "</table>",
        *figures,
    ]
    index = root / "index.html"
    index.write_text(_page("vbi monitoring report", body), encoding="utf-8")
    return index

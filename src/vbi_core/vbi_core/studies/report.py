"""Study summaries beside the paper's numbers (SPEC §3) and the markdown report.

:func:`summarise` reduces a study's results to the statistics the paper reports (mean and
standard deviation of the absolute error per span, shares within 10 % / 1 %, surface minima);
:func:`render_report` writes every summary found in an output folder as one markdown page.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..identification.options import DEFAULT_OBJECTIVE
from .cases import CaseResult, Result, SurfaceResult
from .definitions import PAPER_STUDIES, Study
from .paper_numbers import LEGEND, NOTES, PAPER
from .provenance import provenance_lines, read_provenance
from .uncertainty_studies import fusion_table, noise_table

__all__ = ["PAPER", "render_report", "study_table", "summarise"]


def _base(name: str) -> str:
    for suffix in ("-fine", "-newmark"):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return name


def _error_stats(results: Sequence[CaseResult]) -> dict[str, Any]:
    e = np.array([r.error_percent for r in results])
    ref = np.array([r.reference_error_percent for r in results])
    return {
        "mean": float(np.mean(e)),
        "sd": float(np.std(e)),
        "max": float(np.max(e)),
        "within10": float(100 * np.mean(e < 10)),
        "within1": float(100 * np.mean(e < 1)),
        "over30": int(np.sum(e > 30)),
        "runs": int(e.size),
        "ok": sum(1 for r in results if r.status == "ok"),
        "coverage": float(100 * np.mean([r.covered for r in results])),
        "reference_mean": float(np.mean(ref)),
        "reference_sd": float(np.std(ref)),
        "reference_max": float(np.max(ref)),
        "reference_within10": float(100 * np.mean(ref < 10)),
        "reference_within1": float(100 * np.mean(ref < 1)),
        "reference_over30": int(np.sum(ref > 30)),
    }


def summarise(
    study: Study, results: Sequence[Result], *, wall: float, computed: int, cached: int
) -> dict[str, Any]:
    """The study's statistics (JSON-ready), with its timing."""
    out: dict[str, Any] = {
        "name": study.name,
        "title": study.title,
        "figure": study.figure,
        "kind": study.kind,
        "runs": len(results),
        "computed": computed,
        "cached": cached,
        "wall_s": wall,
    }
    cases = [r for r in results if isinstance(r, CaseResult)]
    surfaces = [r for r in results if isinstance(r, SurfaceResult)]
    out["noisy"] = any(snr > 0 for snr in study.snrs)
    if cases:
        spans: dict[str, Any] = {}
        for span in study.spans:
            sel = [r for r in cases if r.case.span == span]
            spans[span] = _error_stats(sel)
        spans["all"] = _error_stats(cases)
        out["spans"] = spans
        if study.kind == "noise":
            out["noise"] = noise_table(cases)
        if study.kind == "fusion":
            out["fusion"] = fusion_table(cases)
        if study.kind == "traces":
            c0 = cases[0]
            out["estimate"] = {
                "grid": 100 * c0.damping_grid,
                "refined": 100 * c0.damping_refined,
                "reference": 100 * c0.damping_reference,
            }
    if study.kind == "model_error":
        from .model_error import summary

        out["model_error"] = summary(results)
    if study.kind == "vehicle_form":
        from .vehicle_form import summary as vehicle_form_summary

        out["vehicle_form"] = vehicle_form_summary(results)
    if study.kind == "monitoring":
        from .monitoring_study import summary as monitoring_summary

        out["monitoring"] = monitoring_summary(results)
    if surfaces:
        out["minima"] = [
            {
                "span": r.case.crossing.span,
                "speed": r.case.crossing.speed,
                "damping": 100 * r.damping,
                "stiffness_change": 100 * (r.stiffness_factor - 1.0),
                **(
                    {
                        "default_damping": 100 * r.default_damping,
                        "default_stiffness_change": 100 * (r.default_stiffness_factor - 1.0),
                    }
                    if np.isfinite(r.default_damping)
                    else {}
                ),
            }
            for r in surfaces
        ]
    return out


def _twin_comparison(s: dict[str, Any], base: dict[str, Any] | None) -> str:
    if base is None:
        return ""
    if "spans" in s and "spans" in base:
        parts = [
            f"{span} {base['spans'][span]['mean']:.2f} → {st['mean']:.2f} %"
            for span, st in s["spans"].items()
            if span != "all" and span in base["spans"]
        ]
        return " Mean absolute error, inverse crime → these data: " + ", ".join(parts) + "."
    if "minima" in s and "minima" in base:
        parts = [
            f"{a['span']} {a['damping']:.1f} % / {a['stiffness_change']:+.1f} % → "
            f"{b['damping']:.1f} % / {b['stiffness_change']:+.1f} %"
            for a, b in zip(base["minima"], s["minima"], strict=False)
        ]
        return " Minimum, inverse crime → these data: " + ", ".join(parts) + "."
    return ""


def _paper_mean(pv: Any) -> str:
    if pv is None:
        return "–"
    return f"{pv[0]:g} %" + (f" ({pv[1]:g})" if pv[1] is not None else "")


def _crossings_table(s: dict[str, Any], paper: dict[str, Any]) -> list[str]:
    noisy = bool(s.get("noisy"))
    head = (
        "| span | paper: mean abs. error (sd) | r_error (paper's objective): mean (sd) | max | within 10 % "
        f"| default ({DEFAULT_OBJECTIVE}): mean (sd) | max | within 10 % | status ok |"
        + (" coverage of its 90 % interval |" if noisy else "")
        + " runs |"
    )
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for span, st in s["spans"].items():
        cov = f" {st['coverage']:.0f} % |" if noisy else ""
        lines.append(
            f"| {span} | {_paper_mean(paper.get(span))} "
            f"| {st['reference_mean']:.2f} % ({st['reference_sd']:.2f}) | {st['reference_max']:.2f} % "
            f"| {st['reference_within10']:.0f} % "
            f"| {st['mean']:.2f} % ({st['sd']:.2f}) | {st['max']:.2f} % | {st['within10']:.0f} % "
            f"| {st['ok']} |{cov} {st['runs']} |"
        )
    return lines


def _fig11_table(s: dict[str, Any], paper: dict[str, Any]) -> list[str]:
    w10 = paper["within10"]
    lines = [
        "| span | paper: within 10 % | r_error: within 10 % | within 1 % | > 30 % "
        f"| default ({DEFAULT_OBJECTIVE}): within 10 % | within 1 % | > 30 % | runs |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for span, st in s["spans"].items():
        pv = f"{w10[span]:g} %" if span in w10 else "–"
        lines.append(
            f"| {span} | {pv} | {st['reference_within10']:.1f} % | {st['reference_within1']:.1f} % "
            f"| {st['reference_over30']} | {st['within10']:.1f} % | {st['within1']:.1f} % "
            f"| {st['over30']} | {st['runs']} |"
        )
    return [
        *lines,
        "",
        f"Paper, all spans: {paper['within1']:g} % within 1 %, {paper['over30']} runs above 30 %.",
    ]


def _noise_table(s: dict[str, Any]) -> list[str]:
    lines = [
        "| span | SNR | runs | paper | r_error (paper's objective): mean abs. error "
        f"| default ({DEFAULT_OBJECTIVE}): mean abs. error | coverage of its 90 % interval "
        "| median rel. width | ok | ok within 10 % |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in s["noise"]:
        lines.append(
            f"| {r['span']} | {r['snr']:g} | {r['runs']} | – | {r['mae_reference']:.2f} % | {r['mae']:.2f} % "
            f"| {r['coverage']:.0f} % | {r['width']:.1f} % | {r['ok']:.0f} % | {r['ok_within10']:.0f} % |"
        )
    return lines


def _fusion_table(s: dict[str, Any]) -> list[str]:
    lines = [
        "| span | N | paper | r_error: mean abs. error of the mean of N estimates "
        f"| default ({DEFAULT_OBJECTIVE}), fused: mean abs. error | median rel. width of its 90 % "
        "| coverage | outliers |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in s["fusion"]:
        if r["n"] == 0:
            lines.append(f"| {r['span']} | width ∝ N^p | | | p = {r['exponent']:.2f} | | | |")
        else:
            ref = r.get("mae_reference", float("nan"))
            lines.append(
                f"| {r['span']} | {r['n']} | – | {ref:.2f} % | {r['mae']:.2f} % | {r['width']:.2f} % "
                f"| {r['coverage']:.0f} % | {r['outliers']:.2f} |"
            )
    return lines


def _surface_table(s: dict[str, Any], paper: dict[str, Any]) -> list[str]:
    lines = [
        "| span | speed [m/s] | paper: minimum ξ / stiffness | r_error (paper's objective) "
        f"| default ({DEFAULT_OBJECTIVE}) |",
        "|---|---|---|---|---|",
    ]
    for m in s["minima"]:
        pv = paper.get(m["span"])
        ptxt = "–" if pv is None else f"{pv[0]:g} % / {pv[1]:+g} %"
        if "default_damping" in m:
            dtxt = f"{m['default_damping']:.1f} % / {m['default_stiffness_change']:+.1f} %"
        else:
            dtxt = "– (the suspension search is of r_error only)"
        lines.append(
            f"| {m['span']} | {m['speed']:g} | {ptxt} "
            f"| {m['damping']:.1f} % / {m['stiffness_change']:+.1f} % | {dtxt} |"
        )
    return lines


def study_table(s: dict[str, Any]) -> list[str]:
    """The markdown table of a study's summary (:func:`summarise`), as the report shows it."""
    paper = PAPER.get(_base(s["name"]), {})
    if s["kind"] == "traces":
        est = s["estimate"]
        ref = est.get("reference", float("nan"))
        return [
            f"| | paper | r_error (paper's objective) | default estimator ({DEFAULT_OBJECTIVE}) |",
            "|---|---|---|---|",
            f"| error-curve minimum | {paper.get('15m', 3.0):g} % | {ref:.3f} % | {est['refined']:.3f} % |",
        ]
    if s["kind"] == "crossings" and _base(s["name"]) == "fig11":
        return _fig11_table(s, paper)
    if s["kind"] == "noise":
        return _noise_table(s)
    if s["kind"] == "fusion":
        return _fusion_table(s)
    if s["kind"] == "model_error":
        from .model_error import table

        return table(s["model_error"])
    if s["kind"] == "vehicle_form":
        from .vehicle_form import table as vehicle_form_table

        return vehicle_form_table(s["vehicle_form"])
    if s["kind"] == "monitoring":
        from .monitoring_study import table as monitoring_table

        return monitoring_table(s["monitoring"])
    if s["kind"] in ("crossings", "traces"):
        return _crossings_table(s, paper)
    return _surface_table(s, paper)


def _section(s: dict[str, Any], figure_file: str | None, twin_of: dict[str, Any] | None = None) -> list[str]:
    name = s["name"]
    base = _base(name)
    lines = [f"## {name}: {s['title']}", ""]
    if s["figure"]:
        lines.append(
            f"Reproduces the paper's {s['figure']}"
            + ("" if base == name else f" ({name[len(base) + 1 :]} data)")
            + "."
        )
        lines.append("")
    lines += study_table(s)
    lines.append("")
    if base == name and name in NOTES:
        lines += [NOTES[name], ""]
    elif base != name:
        lines += [
            f"Honest variant of {base}: the identifier's model (20 elements, 8192 Hz, Wilson-θ) differs "
            "from the one that made the data." + _twin_comparison(s, twin_of),
            "",
        ]
    if figure_file:
        lines += [f"![{name}]({figure_file})", ""]
    return lines


def render_report(out_dir: str | Path, *, header: Sequence[str] = ()) -> Path:
    """Write ``out_dir/report.md`` from every ``out_dir/*/summary.json`` (paper order first),
    headed by what made it (``out_dir/provenance.json``, when there) and ``header``."""
    root = Path(out_dir)
    header = [*provenance_lines(read_provenance(root) or []), *header, *LEGEND]
    summaries: dict[str, dict[str, Any]] = {}
    for p in sorted(root.glob("*/summary.json")):
        s = json.loads(p.read_text())
        summaries[s["name"]] = s
    order = [n for n in PAPER_STUDIES if n in summaries] + sorted(
        n for n in summaries if n not in PAPER_STUDIES
    )
    lines = ["# Parametric study report", "", *header]
    lines += [
        "",
        "## Time per study",
        "",
        "| study | figure | runs | computed | from cache | wall [s] | commit |",
        "|---|---|---|---|---|---|---|",
    ]
    total = 0.0
    for n in order:
        s = summaries[n]
        total += s["wall_s"]
        lines.append(
            f"| [{n}](#{n.replace('.', '')}) | {s['figure'] or '–'} | {s['runs']} | {s['computed']} | "
            f"{s['cached']} | {s['wall_s']:.1f} | `{str(s.get('commit', '–'))[:12]}` |"
        )
    lines += [f"| **total** | | | | | **{total:.1f}** | |", ""]
    missing = [n for n in PAPER_STUDIES if n not in summaries]
    if missing:
        lines += [
            f"Not in this folder (not run here): {', '.join(missing)}; `vbi study all` runs every one.",
            "",
        ]
    for n in order:
        png = root / n / f"{n}.png"
        twin_of = summaries.get(_base(n)) if _base(n) != n else None
        lines += _section(summaries[n], f"{n}/{n}.png" if png.exists() else None, twin_of)
    path = root / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path

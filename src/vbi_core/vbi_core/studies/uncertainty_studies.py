"""The study kinds of the noise-aware estimator (issue 12): ``noise`` (error and coverage of the
90 % interval against SNR, per span) and ``fusion`` (error and interval width of the joint
estimate of N = 1, 2, 5, 10, 20 crossings at mixed speeds).

Both run ordinary :class:`~vbi_core.studies.cases.Case` crossings (identified by the default
objective and, for comparison, by the paper's ``r_error``); ``fusion`` then draws seeded random
sets of N distinct speeds from them and fuses their stored likelihood curves
(:func:`~vbi_core.identification.fusion.fuse_curves`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..identification.fusion import fuse_curves
from .cases import CaseResult, Result
from .kinds import StudyKind, register_study_kind

if TYPE_CHECKING:
    from .definitions import Study

__all__ = ["FUSION_SIZES", "fusion_table", "noise_table"]

#: Numbers of crossings fused by the ``fusion`` study.
FUSION_SIZES: tuple[int, ...] = (1, 2, 5, 10, 20)


def _cases(results: Sequence[Result]) -> list[CaseResult]:
    return [r for r in results if isinstance(r, CaseResult)]


def noise_table(results: Sequence[Result]) -> list[dict[str, Any]]:
    """Per span and SNR: runs, mean absolute error [%] of the estimator and of ``r_error``,
    coverage of the 90 % interval [%], median relative width [%], ``ok`` share [%], and the
    share of ``ok`` runs within 10 % of the truth [%]."""
    rows = []
    cases = _cases(results)
    for span in sorted({r.case.span for r in cases}, key=lambda s: float(s.rstrip("m"))):
        for snr in sorted({r.case.snr for r in cases}):
            sel = [r for r in cases if r.case.span == span and r.case.snr == snr]
            ok = [r for r in sel if r.status == "ok"]
            rows.append(
                {
                    "span": span,
                    "snr": snr,
                    "runs": len(sel),
                    "mae": float(np.mean([r.error_percent for r in sel])),
                    "mae_reference": float(np.mean([r.reference_error_percent for r in sel])),
                    "coverage": float(100 * np.mean([r.covered for r in sel])),
                    "width": float(
                        100 * np.median([(r.interval[1] - r.interval[0]) / r.damping_refined for r in sel])
                    ),
                    "ok": float(100 * len(ok) / len(sel)),
                    "ok_within10": float(100 * np.mean([r.error_percent <= 10 for r in ok]))
                    if ok
                    else float("nan"),
                }
            )
    return rows


def fusion_table(results: Sequence[Result], *, draws: int = 200, seed: int = 2024) -> list[dict[str, Any]]:
    """Per span and N: mean absolute error [%] of the fused estimate, median relative width of
    its 90 % interval [%], coverage [%], mean outliers left out and the mean absolute error [%] of
    the mean of the same crossings' ``r_error`` estimates (``mae_reference``), over ``draws``
    seeded random sets of N distinct speeds (one run per speed, drawn among its seeds); plus the
    fitted exponent of width ∝ N^p (row with ``n = 0``)."""
    rows: list[dict[str, Any]] = []
    cases = [r for r in _cases(results) if r.likelihood_curve() is not None]
    rng = np.random.default_rng(seed)
    for span in sorted({r.case.span for r in cases}, key=lambda s: float(s.rstrip("m"))):
        by_speed: dict[float, list[CaseResult]] = {}
        for r in cases:
            if r.case.span == span:
                by_speed.setdefault(r.case.speed, []).append(r)
        speeds = sorted(by_speed)
        sizes = [n for n in FUSION_SIZES if n <= len(speeds)]
        widths = []
        for n in sizes:
            err, width, cov, outl, ref = [], [], [], [], []
            for _ in range(draws if n < len(speeds) or len(speeds) > 1 else 1):
                pick = rng.choice(len(speeds), size=n, replace=False)
                runs = [by_speed[speeds[i]][int(rng.integers(len(by_speed[speeds[i]])))] for i in pick]
                curves = [c for c in (r.likelihood_curve() for r in runs) if c is not None]
                f = fuse_curves(curves)
                truth = runs[0].case.damping
                lo, hi = f.interval
                err.append(100 * abs(f.damping / truth - 1))
                ref.append(100 * abs(np.mean([r.damping_reference for r in runs]) / truth - 1))
                width.append((hi - lo) / f.damping)
                cov.append(lo <= truth <= hi)
                outl.append(len(f.outliers))
            widths.append(float(np.median(width)))
            rows.append(
                {
                    "span": span,
                    "n": n,
                    "mae": float(np.mean(err)),
                    "mae_reference": float(np.mean(ref)),
                    "width": 100 * widths[-1],
                    "coverage": float(100 * np.mean(cov)),
                    "outliers": float(np.mean(outl)),
                }
            )
        if len(sizes) > 1:
            slope = float(np.polyfit(np.log(sizes), np.log(widths), 1)[0])
            rows.append({"span": span, "n": 0, "exponent": slope})
    return rows


def _plot_noise(study: Study, results: Sequence[Result], path: Path, title: str) -> None:
    from .figures import _pyplot, _save

    plt = _pyplot()
    rows = noise_table(results)
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.8))
    for span in sorted({r["span"] for r in rows}, key=lambda s: float(s.rstrip("m"))):
        sel = [r for r in rows if r["span"] == span]
        snr = [r["snr"] for r in sel]
        line = axes[0].plot(snr, [r["mae"] for r in sel], "o-", label=f"{span} likelihood")[0]
        axes[0].plot(
            snr, [r["mae_reference"] for r in sel], "x--", color=line.get_color(), label=f"{span} r_error"
        )
        axes[1].plot(snr, [r["coverage"] for r in sel], "o-", color=line.get_color(), label=span)
    axes[1].axhspan(85, 95, color="0.85", label="goal 85-95 %")
    axes[1].axhline(90, color="k", lw=0.8)
    axes[0].set_ylabel("mean absolute error [%]")
    axes[1].set_ylabel("coverage of the 90 % interval [%]")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("SNR")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_yscale("log")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    _save(fig, path)


def _plot_fusion(study: Study, results: Sequence[Result], path: Path, title: str) -> None:
    from .figures import _pyplot, _save

    plt = _pyplot()
    rows = [r for r in fusion_table(results) if r["n"] > 0]
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.8))
    for span in sorted({r["span"] for r in rows}, key=lambda s: float(s.rstrip("m"))):
        sel = [r for r in rows if r["span"] == span]
        n = [r["n"] for r in sel]
        line = axes[0].plot(n, [r["mae"] for r in sel], "o-", label=f"{span} fused likelihood")[0]
        axes[0].plot(
            n,
            [r["mae_reference"] for r in sel],
            "x--",
            color=line.get_color(),
            label=f"{span} mean of r_error",
        )
        axes[1].plot(n, [r["width"] for r in sel], "o-", color=line.get_color(), label=span)
    if rows:
        sizes = np.array(FUSION_SIZES, dtype=float)
        axes[1].plot(sizes, rows[0]["width"] / np.sqrt(sizes), "k:", label="∝ 1/√N")
    axes[0].set_ylabel("mean absolute error [%]")
    axes[1].set_ylabel("median relative width of the 90 % interval [%]")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("crossings fused N")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    _save(fig, path)


def _crossing_jobs(study: Study) -> list[Any]:
    return list(study.cases())


register_study_kind(StudyKind("noise", _crossing_jobs, _plot_noise))
register_study_kind(StudyKind("fusion", _crossing_jobs, _plot_fusion))

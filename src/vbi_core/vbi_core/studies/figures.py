"""PNG figures of the studies, laid out like the paper's (matplotlib, Agg backend).

- :func:`plot_crossings`: identified damping and its error against speed per span (Figs. 10,
  12-14), or error histograms per span when several damping ratios are studied (Fig. 11);
- :func:`plot_surfaces`: error surfaces over (stiffness change, damping) (Figs. 15-19);
- :func:`plot_traces`: one crossing step by step (Figs. 4-9).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .cases import Case, CaseResult, SurfaceResult

__all__ = ["ERROR_BINS", "plot_crossings", "plot_surfaces", "plot_traces"]

#: Histogram bins of the absolute error [%] (Fig. 11).
ERROR_BINS: tuple[float, ...] = (0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 50.0, 100.0)


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_crossings(results: Sequence[CaseResult], path: str | Path, *, title: str) -> Path:
    """Identified damping and absolute error [%] against speed, one marker series per span
    (one damping ratio), or histograms of the absolute error per span (several)."""
    plt = _pyplot()
    spans = sorted({r.case.span for r in results}, key=lambda s: float(s.rstrip("m")))
    dampings = sorted({r.case.damping for r in results})
    if len(dampings) > 1:
        fig, axes = plt.subplots(1, len(spans), figsize=(4.2 * len(spans), 3.6), squeeze=False)
        centers = np.arange(len(ERROR_BINS) - 1)
        labels = [f"{a:g}-{b:g}" for a, b in itertools.pairwise(ERROR_BINS)]
        labels[-1] = f">{ERROR_BINS[-2]:g}"
        for ax, span in zip(axes[0], spans, strict=True):
            sel = [r for r in results if r.case.span == span]
            shares = []
            both = (
                ("r_error", [r.reference_error_percent for r in sel]),
                ("default", [r.error_percent for r in sel]),
            )
            for k, (label, errors) in enumerate(both):
                e = np.array(errors)
                e = np.where(np.isfinite(e), e, 1e9)
                counts, _ = np.histogram(np.clip(e, 0.0, ERROR_BINS[-1] - 1e-9), bins=ERROR_BINS)
                ax.bar(centers + 0.4 * (k - 0.5), 100.0 * counts / max(e.size, 1), 0.4, label=label)
                shares.append(100 * np.mean(e < 10))
            ax.set_xticks(centers, labels, rotation=45, fontsize=8)
            ax.set_xlabel("absolute error of ξ [%]")
            ax.set_ylabel("runs [%]")
            ax.legend(fontsize=7)
            ax.set_title(
                f"{span}, {len(sel)} runs within 10 %: r_error {shares[0]:.0f} %, default {shares[1]:.0f} %",
                fontsize=8,
            )
    else:
        fig, axes = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True)
        xi_true = 100.0 * dampings[0]
        for span in spans:
            rs = sorted((r for r in results if r.case.span == span), key=lambda r: r.case.speed)
            v = [r.case.speed for r in rs]
            line = axes[0].plot(
                v, [100.0 * r.damping_refined for r in rs], "o-", ms=4, label=f"{span} default"
            )
            c = line[0].get_color()
            axes[0].plot(
                v, [100.0 * r.damping_reference for r in rs], "x--", ms=4, color=c, label=f"{span} r_error"
            )
            axes[1].plot(v, [r.error_percent for r in rs], "o-", ms=4, color=c, label=f"{span} default")
            axes[1].plot(
                v, [r.reference_error_percent for r in rs], "x--", ms=4, color=c, label=f"{span} r_error"
            )
            if any(r.case.snr > 0 for r in rs):
                lo = [100.0 * r.interval[0] for r in rs]
                hi = [100.0 * r.interval[1] for r in rs]
                axes[0].fill_between(v, lo, hi, color=c, alpha=0.15, lw=0)
        axes[0].axhline(xi_true, color="k", lw=0.8, ls="--", label="true")
        axes[0].set_ylabel("identified ξ [%]")
        axes[1].set_ylabel("absolute error [%]")
        axes[1].set_xlabel("vehicle speed [m/s]")
        axes[0].legend(fontsize=7, ncol=4)
        if any(r.case.snr > 0 for r in results):
            axes[0].set_title("shaded: the default estimator's 90 % interval", fontsize=8)
        for ax in axes:
            ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_surfaces(results: Sequence[SurfaceResult], path: str | Path, *, title: str) -> Path:
    """Contours of ``log10(r_error / min)`` over (stiffness change [%], damping [%]), one panel
    per crossing; x marks the least ``r_error``, + the default objective's minimum, o the truth."""
    plt = _pyplot()
    n = len(results)
    fig, axes = plt.subplots(1, n, figsize=(4.4 * n, 3.8), squeeze=False)
    for ax, r in zip(axes[0], results, strict=True):
        k = 100.0 * (np.array(r.case.stiffness_grid) - 1.0)
        d = 100.0 * np.array(r.case.damping_grid)
        err = np.array(r.error)
        z = np.log10(err / max(err.min(), 1e-300))
        if k.size > 1 and d.size > 1:
            cs = ax.contourf(k, d, z, levels=20, cmap="viridis")
            fig.colorbar(cs, ax=ax, label="log10(error / min)")
        ax.plot(
            100.0 * (r.stiffness_factor - 1.0), 100.0 * r.damping, "rx", ms=10, mew=2, label="r_error min"
        )
        if np.isfinite(r.default_damping):
            ax.plot(
                100.0 * (r.default_stiffness_factor - 1.0),
                100.0 * r.default_damping,
                "m+",
                ms=12,
                mew=2,
                label="default min",
            )
        ax.plot(0.0, 100.0 * r.case.crossing.damping, "wo", mfc="none", ms=10, mew=1.5, label="truth")
        what = "EJ" if r.case.search == "bridge" else "K1"
        ax.set_xlabel(f"{what} change [%]")
        ax.set_ylabel("damping ξ [%]")
        c = r.case.crossing
        ax.set_title(
            f"{c.span}, {c.speed:g} m/s: min at {100 * r.damping:.1f} % / "
            f"{100 * (r.stiffness_factor - 1):+.1f} %",
            fontsize=9,
        )
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_traces(case: Case, path: str | Path, *, title: str) -> Path:
    """One crossing step by step: road and estimated profiles (Figs. 4, 8), axle accelerations
    (Fig. 5), contact forces (Fig. 6), bridge midspan displacement (Fig. 7), error curve (Fig. 9)."""
    from ..identification import IdentificationOptions, estimated_profiles, identify_damping
    from ..identification.record import AxleRecord
    from ..simulation.interaction import simulate_crossing

    plt = _pyplot()
    sc = case.scenario()
    cr = simulate_crossing(sc)
    record, state0 = AxleRecord.from_crossing(cr)
    opts = IdentificationOptions()
    est = identify_damping(record, sc.vehicle, sc.bridge, initial_state=state0, options=opts)
    ref = identify_damping(
        record,
        sc.vehicle,
        sc.bridge,
        initial_state=state0,
        options=IdentificationOptions(objective="r_error"),
    )
    profiles = {
        xi: estimated_profiles(record, sc.vehicle, sc.bridge, xi, initial_state=state0, options=opts)
        for xi in (0.01, case.damping, 0.05)
    }
    fig, axes = plt.subplots(3, 2, figsize=(11.0, 9.0))
    span = sc.bridge.span
    on = (cr.position >= -5.0) & (cr.position <= span + sc.vehicle.wheelbase + 5.0)
    t = cr.time
    ax = axes[0, 0]
    ax.plot(cr.position[on], 1e3 * cr.profile[on, 0], "k", lw=1.2, label="true road")
    pe = profiles[case.damping]
    for i, name in enumerate(("front", "rear")):
        ax.plot(
            pe.position[:, i], 1e3 * pe.profile[:, i], lw=0.9, label=f"{name}, ξ = {100 * case.damping:g} %"
        )
    ax.set_xlim(-5.0, span + 5.0)
    ax.set_xlabel("road position [m] (bridge from 0)")
    ax.set_ylabel("profile [mm]")
    ax.set_title("road profile and its estimates under each wheel (Figs. 4, 8)", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    ax = axes[0, 1]
    ax.plot(t[on], cr.measured_acceleration[on, 0], lw=0.6, label="front axle")
    ax.plot(t[on], cr.measured_acceleration[on, 1], lw=0.6, label="rear axle")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("acceleration [m/s²]")
    ax.set_title("measured axle accelerations (Fig. 5)", fontsize=9)
    ax.legend(fontsize=7)
    ax = axes[1, 0]
    ax.plot(t[on], 1e-3 * cr.contact_force[on, 0], lw=0.8, label="front")
    ax.plot(t[on], 1e-3 * cr.contact_force[on, 1], lw=0.8, label="rear")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("contact force [kN]")
    ax.set_title("wheel-road contact forces (Fig. 6)", fontsize=9)
    ax.legend(fontsize=7)
    ax = axes[1, 1]
    ax.plot(t[on], 1e3 * cr.midspan_displacement[on], lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("midspan displacement [mm] (up +)")
    ax.set_title("bridge midspan displacement (Fig. 7)", fontsize=9)
    ax = axes[2, 0]
    for e, name, c in ((ref, "r_error", "tab:blue"), (est, f"default ({opts.objective})", "tab:red")):
        ax.semilogy(100.0 * np.array(e.grid), e.error / np.min(e.error), "o-", ms=3, color=c, label=name)
        ax.axvline(100.0 * e.damping_refined, color=c, lw=0.8, label=f"→ {100 * e.damping_refined:.3f} %")
    ax.axvline(100.0 * case.damping, color="k", ls="--", lw=0.8, label="true")
    ax.set_xlabel("damping ratio ξ [%]")
    ax.set_ylabel("objective / its minimum")
    ax.set_title("error curve (Fig. 9)", fontsize=9)
    ax.legend(fontsize=7)
    ax = axes[2, 1]
    for xi, pe in profiles.items():
        xf = pe.position[:, 0]
        over = (xf >= 0.0) & (xf <= span)
        rear_here = np.interp(xf[over], pe.position[:, 1], pe.profile[:, 1])
        ax.plot(xf[over], 1e3 * (pe.profile[over, 0] - rear_here), lw=0.9, label=f"ξ = {100 * xi:g} %")
    ax.set_xlabel("road position [m]")
    ax.set_ylabel("front − rear estimate [mm]")
    ax.set_title("difference of the two profile estimates over the bridge (eq. 9)", fontsize=9)
    ax.legend(fontsize=7)
    title = (
        f"{title}\nidentified: r_error {100 * ref.damping_refined:.3f} %, default "
        f"{100 * est.damping_refined:.3f} % (true {100 * case.damping:g} %), {est.status}"
    )
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def _save(fig: Any, path: str | Path) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110)
    _pyplot().close(fig)
    return p

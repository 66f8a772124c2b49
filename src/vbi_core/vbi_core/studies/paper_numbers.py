"""The paper's numbers (SPEC §3) the study report sets ours beside, the report's legend and its
notes on why ours differ."""

from __future__ import annotations

from typing import Any

from ..identification.options import DEFAULT_OBJECTIVE

__all__ = ["LEGEND", "NOTES", "PAPER"]

#: The paper's results (SPEC §3): mean absolute error [%] and its sd per span; Fig. 11 shares;
#: surface minima as (damping [%], stiffness change [%]).
PAPER: dict[str, Any] = {
    "fig4-9": {"15m": 3.0},
    "fig10": {"15m": (8.0, 6.5), "25m": (1.7, 3.2), "35m": (2.0, 1.4)},
    "fig11": {
        "within10": {"15m": 68.0, "25m": 96.0, "35m": 100.0, "all": 88.0},
        "within1": 40.0,
        "over30": 5,
    },
    "fig12": {"15m": (13.0, 13.0), "25m": (0.7, 1.3), "35m": (2.1, 1.4)},
    "fig13": {"15m": (35.0, 31.0), "25m": (3.8, 3.7), "35m": (2.3, 2.8)},
    "fig14": {"15m": (8.0, None), "25m": (1.7, None), "35m": (2.0, None)},
    "fig15-17": {"15m": (2.7, 0.5), "25m": (3.0, 0.0), "35m": (3.0, 0.0)},
    "fig18": {"15m": (3.2, 0.1)},
    "fig19": {"15m": (3.0, 0.0)},
}

#: The report's legend (after what made it).
LEGEND: tuple[str, ...] = (
    "Absolute error = |ξ identified (refined) / ξ true − 1| in %. Paper numbers: SPEC §3. Every "
    "crossing is identified twice: by the paper's objective `r_error` (its grid 0.5-6 %, refined) and "
    f"by the default estimator (`{DEFAULT_OBJECTIVE}`, the whitened likelihood, with its 90 % "
    "interval); coverage = share of runs whose interval holds the true ξ. Every table is made by "
    "the command above that made its study, from the `results.csv` beside it (a commit ending in "
    "`+`: with uncommitted changes to src/ or benchmarks/); `tests/test_committed_results.py` "
    "recomputes a seeded subset of every committed study and compares it with the committed rows.",
)

#: Why our numbers differ from the paper's, per study (the inverse-crime twin explains the rest).
NOTES: dict[str, str] = {
    "fig4-9": (
        "The error curve has a single sharp minimum at the true damping, as in the paper's Fig. 9; "
        "with the wrong damping (1 %) the two wheels' profile estimates visibly part over the bridge."
    ),
    "fig10": (
        "Inverse crime: the data come from exactly the identifier's model (same mesh, same Wilson-θ "
        "step, the interaction converged to 0.01 %), so the identification is almost exact. The paper "
        "reports 8 % on the 15 m bridge under the same nominal conditions; its simulator's details "
        "(coupling tolerance, contact interpolation) are not given, so the gap cannot be attributed "
        "more precisely. Our discretisation is converged (Δt/2 with twice the elements changes the "
        "axle accelerations by 0.001 % of their peak, benchmarks/verify_simulator.py), so the -fine "
        "and -newmark twins, whose data come from another discretisation or integrator, stay almost "
        "as accurate: the paper's 8 % is not explained by discretisation alone."
    ),
    "fig11": (
        "Inverse crime, as Fig. 10: every run lands within 10 %, more than the paper's 88 %. "
        "See fig10-fine for data that do not come from the identifier's own discretisation."
    ),
    "fig12": (
        "A rougher road (class C) excites the vehicle more but the inversion removes the road exactly "
        "in the inverse crime; the -fine twin is the honest figure."
    ),
    "fig13": (
        "Noise at SNR 20 then a 100 Hz low-pass: the low-pass removes the noise above 100 Hz but "
        "also distorts the signal the inversion integrates twice, so the short (15 m) bridge, "
        "whose crossing is shortest and whose damping leaves the least trace, suffers most, as in "
        "the paper. With the paper's objective our errors are larger than the paper's (the paper "
        "does not say how its noise was scaled: we add white noise with RMS = RMS(signal)/SNR per "
        "axle, SPEC §1); the default estimator, which weights the front/rear mismatch by the "
        "noise's spectrum after the double integration, is more accurate on every span, and its "
        "interval says how far each crossing can be trusted (`ok` only when narrow). The -fine twin "
        "draws its noise on the finer time grid, i.e. another realisation with the same seed, so "
        "the difference between the two is mostly the scatter of the noise, not the discretisation."
    ),
    "fig14": (
        "The assumed initial state (2 mm bounce, rest zero) is removed by the linear correction of "
        "the rear wheel's displacement (paper 4.6.3): the results equal Fig. 10's, as in the paper."
    ),
    "fig15-17": (
        "Damping and bridge stiffness trade off along a valley of the error surface; with the inverse "
        "crime the minimum sits on the truth for every span. The paper finds 2.7 % / +0.5 % on 15 m."
    ),
    "fig18": (
        "A front suspension stiffness error shifts the wheel-displacement estimate of step 3; "
        "the minimum stays close to the truth."
    ),
    "model-error": (
        "The data come from a perturbed vehicle, bridge or odometry; the identifier has the configured "
        "models (docs/calibration.md). Means cap each run's error at 100 %."
    ),
    "noise": (
        "Honest data (2× elements, Δt/2). `r_error` has no interval; the default's coverage is the "
        "share of runs whose 90 % interval holds the truth (goal 85-95 %), `ok within 10 %` the share "
        "of its `ok` runs within 10 % of the truth."
    ),
    "fusion": (
        "Seeded draws (200 per cell) of N distinct speeds among the runs: the default fuses their "
        "likelihood curves (outliers left out) into one estimate and interval; `r_error`, which has no "
        "likelihood, is shown as the plain mean of the same runs' estimates."
    ),
    "fig19": (
        "The frequency-matched vehicle plus the pothole excites the 15 m bridge's first mode, "
        "giving a clear minimum at the true values, as in the paper."
    ),
}

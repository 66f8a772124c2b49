"""The model-error study of issue 11 (``vbi study model-error`` and its ``-fine`` twin): data
from a perturbed vehicle, bridge or odometry, identified with the configured (nominal) models:
by the paper's method (``r_error``, :func:`~vbi_core.identification.identify_damping`; the
``reference`` column), by the default objective without calibration (``before``) and by the
default chain, after the approach-road calibration
(:func:`~vbi_core.identification.identify_calibrated`, ``after``).

A perturbation is a name and a signed size, e.g. ``k1+3`` (K1 × 1.03), ``c2-30``, ``mass+3``,
``inertia-3``, ``ej+3`` (the bridge's EJ), ``distance+1`` (true distance = 1.01 × odometry),
``accel-2`` (braking at 2 m/s² over the drive; runs where the vehicle would stop are left out,
accelerating from a low speed shortens the approach road), ``entrance+1`` (the configured entrance 1 m
before the real one), ``timing+20`` (the odometry lagging the accelerometers by 20 ms) or
``none``. Body mass and CG of the identifier's vehicle come from the (true) weighed axle loads,
the other vehicle parameters are the configured ones.
"""

from __future__ import annotations

import dataclasses
import math
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config.scenario import RoadSpec, Scenario
from ..errors import ConfigError, DataError
from ..identification import AxleRecord, IdentificationOptions, identify_calibrated, identify_damping
from ..models.bridge import Bridge
from ..models.vehicle import HalfCar
from ..simulation.interaction import simulate_crossing
from .kinds import StudyKind, register_study_kind

if TYPE_CHECKING:
    from .cases import Job, Result
    from .definitions import Study

__all__ = ["MODEL_ERRORS", "ModelErrorCase", "ModelErrorResult", "perturbation"]

#: The perturbations of issue 11 item 7, plus the position errors of item 4.
MODEL_ERRORS: tuple[str, ...] = (
    "none",
    *(f"{p}{s}{a}" for p in ("k1", "k2") for a in (3, 5) for s in "+-"),
    *(f"{p}{s}{a}" for p in ("c1", "c2") for a in (20, 30) for s in "+-"),
    "mass+3",
    "mass-3",
    "inertia+3",
    "inertia-3",
    "ej+3",
    "ej-3",
    *(f"distance{s}{a}" for a in (1, 2) for s in "+-"),
    "accel+2",
    "accel-2",
    "entrance+1",
    "entrance-1",
    "timing+20",
    "timing-20",
)
_KINDS = ("none", "k1", "k2", "c1", "c2", "mass", "inertia", "ej", "distance", "accel", "entrance", "timing")
APPROACH = 50.0  # simulated road before the bridge [m]; the record keeps 45 m of it


def perturbation(spec: str) -> tuple[str, float]:
    """``"k1+3"`` → ``("k1", 3.0)``; ``"none"`` → ``("none", 0.0)``."""
    if spec == "none":
        return "none", 0.0
    m = re.fullmatch(r"([a-z0-9]+?)([+-]\d+(?:\.\d+)?)", spec)
    if m is None or m.group(1) not in _KINDS:
        raise ConfigError(f"perturbation must be 'none' or one of {', '.join(_KINDS[1:])} with a signed size "
                          f"(e.g. k1+3, timing-20; got {spec!r})")  # fmt: skip
    return m.group(1), float(m.group(2))


@dataclass(frozen=True)
class ModelErrorCase:
    """One crossing of the model-error study (its fields are the cache key)."""

    span: str = "15m"
    speed: float = 20.0
    perturbation: str = "none"
    damping: float = 0.03
    road_class: str = "A"
    seed: int = 1
    snr: float = 0.0
    refinement: int = 2

    def __post_init__(self) -> None:
        perturbation(self.perturbation)

    def run(self) -> ModelErrorResult:
        return run_model_error(self)

    @staticmethod
    def load_result(data: dict[str, Any]) -> ModelErrorResult:
        return ModelErrorResult(**{**data, "case": ModelErrorCase(**data["case"])})


@dataclass(frozen=True)
class ModelErrorResult:
    """A :class:`ModelErrorCase` with its estimates before and after calibration."""

    case: ModelErrorCase
    before: float
    before_status: str
    after: float
    after_status: str
    reason: str
    factors: tuple[float, ...]  # k1, k2, c1, c2, inertia, distance
    entrance_offset: float
    misfit_ratio: float
    calibration_status: str
    seconds: float
    reference: float = math.nan  # the paper's method: r_error, configured vehicle, no calibration
    reference_status: str = ""

    def _err(self, xi: float) -> float:
        return abs(xi / self.case.damping - 1.0) * 100.0 if math.isfinite(xi) else math.inf

    @property
    def error_before(self) -> float:
        return self._err(self.before)

    @property
    def error_percent(self) -> float:
        """|ξ error| after calibration [%]."""
        return self._err(self.after)

    @property
    def error_reference(self) -> float:
        """|ξ error| of the paper's method (``r_error``, no calibration) [%]."""
        return self._err(self.reference)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def row(self) -> dict[str, object]:
        out: dict[str, object] = dict(asdict(self.case))
        out.update({k: v for k, v in asdict(self).items() if k not in ("case", "factors")})
        out.update(dict(zip(("k1", "k2", "c1", "c2", "inertia", "distance"), self.factors, strict=True)))
        out["error_reference_percent"] = self.error_reference
        out["error_before_percent"] = self.error_before
        out["error_after_percent"] = self.error_percent
        return out


def _truth(case: ModelErrorCase) -> tuple[Scenario, HalfCar, Bridge]:
    """The true drive, the identifier's vehicle (weighed axle loads, configured rest) and bridge."""
    kind, size = perturbation(case.perturbation)
    f = 1.0 + size / 100.0
    car = HalfCar()
    bridge = Bridge.preset(case.span, damping_ratio=case.damping)
    field = {"k1": "k1", "k2": "k2", "c1": "c1", "c2": "c2", "mass": "body_mass", "inertia": "pitch_inertia"}
    true_car = (
        dataclasses.replace(car, **{field[kind]: f * getattr(car, field[kind])}) if kind in field else car
    )
    true_bridge = dataclasses.replace(bridge, stiffness_factor=f) if kind == "ej" else bridge
    sc = Scenario(
        bridge=true_bridge,
        vehicle=true_car,
        road=RoadSpec(road_class=case.road_class, seed=case.seed),
        speed=case.speed,
        acceleration=size if kind == "accel" else 0.0,
        approach=_approach(case),
        run_out=5.0,
        snr=case.snr,
        noise_seed=case.seed * 1000 + round(case.speed * 10),
    )
    p1, p2 = true_car.static_axle_loads(sc.gravity)
    fields = {k: getattr(car, k) for k in ("pitch_inertia", "k1", "k2", "c1", "c2")}
    weighed = HalfCar.from_axle_loads(p1, p2, wheelbase=car.wheelbase, gravity=sc.gravity, **fields)
    return sc, weighed, bridge


def _approach(case: ModelErrorCase) -> float:
    """Road simulated before the bridge: 50 m, less when accelerating from a low speed (the
    speed must stay above half the bridge speed: ``v² − 2 a x ≥ v²/4``)."""
    kind, size = perturbation(case.perturbation)
    if kind == "accel" and size > 0:
        return min(APPROACH, 0.95 * 0.75 * case.speed**2 / (2.0 * size))
    return APPROACH


def feasible(case: ModelErrorCase, span: float) -> bool:
    """Whether the drive can be simulated: braking must not stop the vehicle (to half the bridge
    speed) before the rear axle has left the bridge and the run-out."""
    kind, size = perturbation(case.perturbation)
    if kind != "accel" or size >= 0:
        return True
    return span + HalfCar().wheelbase + 5.0 <= 0.75 * case.speed**2 / (2.0 * -size)


def _odometry(case: ModelErrorCase, record: AxleRecord) -> AxleRecord:
    """The record's positions as the distorted odometry reports them."""
    kind, size = perturbation(case.perturbation)
    x = record.position
    if kind == "distance":
        x = x / (1.0 + size / 100.0)
    elif kind == "entrance":
        x = x + size
    elif kind == "timing":  # the odometry lags by τ: x_rec(t) = x_true(t − τ)
        t = record.elapsed  # from the record's start (any epoch)
        tau = size * 1e-3
        v0, v1 = np.gradient(x)[[0, -1]] * record.sampling_rate
        x = np.interp(t - tau, t, x, left=np.nan, right=np.nan)
        x = np.where(t - tau < t[0], record.position[0] - v0 * (t[0] - (t - tau)), x)
        x = np.where(t - tau > t[-1], record.position[-1] + v1 * ((t - tau) - t[-1]), x)
    return AxleRecord(record.acceleration, x, record.sampling_rate, record.t0)


def run_model_error(case: ModelErrorCase) -> ModelErrorResult:
    sc, vehicle, bridge = _truth(case)
    sim = sc
    r = case.refinement
    if r > 1:
        fine = dataclasses.replace(sc.bridge, n_elements=r * sc.bridge.n_elements)
        sim = sc.replace(bridge=fine, sampling_rate=r * sc.sampling_rate)
    crossing = simulate_crossing(sim)
    long, _ = AxleRecord.from_crossing(crossing, approach=45.0, run_out=3.5, decimate=r)
    long = _odometry(case, long)
    short = _trimmed_to_pre_roll(long, 0.25 * case.speed)
    opts = IdentificationOptions(lowpass=100.0 if case.snr > 0 else 0.0, gravity=sc.gravity)
    xi_b, st_b = _uncalibrated(short, vehicle, bridge, opts)
    xi_r, st_r = _uncalibrated(short, vehicle, bridge, dataclasses.replace(opts, objective="r_error"))
    t0 = time.perf_counter()
    after = identify_calibrated(long, vehicle, bridge, options=opts)
    seconds = time.perf_counter() - t0
    c = after.calibration
    return ModelErrorResult(
        case=case,
        before=xi_b,
        before_status=st_b,
        after=after.damping_refined,
        after_status=after.status,
        reason=after.reason,
        factors=(c.k1_factor, c.k2_factor, c.c1_factor, c.c2_factor, c.inertia_factor, c.distance_factor),
        entrance_offset=c.entrance_offset,
        misfit_ratio=c.misfit_ratio,
        calibration_status=c.status,
        seconds=seconds,
        reference=xi_r,
        reference_status=st_r,
    )


def _uncalibrated(
    record: AxleRecord, vehicle: HalfCar, bridge: Bridge, opts: IdentificationOptions
) -> tuple[float, str]:
    """ξ and status identified with the configured vehicle (NaN, "rejected: …" if it cannot be)."""
    try:
        est = identify_damping(record, vehicle, bridge, options=opts)
    except DataError as err:  # a run the method cannot identify is a result
        return math.nan, f"rejected: {err}"
    return est.damping_refined, str(est.status)


def _trimmed_to_pre_roll(record: AxleRecord, before: float) -> AxleRecord:
    """The record from ``before`` metres before the entrance: what the paper's method analyses."""
    k = max(int(np.searchsorted(record.position, -before)) - 1, 0)
    t0 = record.t0 + k / record.sampling_rate
    return AxleRecord(record.acceleration[k:], record.position[k:], record.sampling_rate, t0)


def _jobs(study: Study) -> list[Job]:
    perts = study.perturbations or MODEL_ERRORS
    return [
        ModelErrorCase(
            span=s,
            speed=float(v),
            perturbation=p,
            damping=float(xi),
            seed=int(seed),
            snr=float(snr),
            refinement=study.refinement,
        )
        for s in study.spans
        for v in study.speeds
        for p in perts
        for xi in study.dampings
        for snr in study.snrs
        for seed in study.seeds
        if feasible(ModelErrorCase(speed=float(v), perturbation=p), Bridge.preset(s).span)
    ]


def _plot(study: Study, results: Sequence[Result], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rs = [r for r in results if isinstance(r, ModelErrorResult)]
    names = list(dict.fromkeys(r.case.perturbation for r in rs))

    def mean(n: str, err: Callable[[ModelErrorResult], float]) -> float:
        return float(np.mean([min(err(r), 100.0) for r in rs if r.case.perturbation == n]))

    fig, ax = plt.subplots(figsize=(max(6.0, 0.45 * len(names)), 4.0))
    pos = np.arange(len(names))
    bars = (
        ("paper's method (r_error, configured vehicle)", lambda r: r.error_reference),
        ("default objective, configured vehicle", lambda r: r.error_before),
        ("default chain (calibrated)", lambda r: r.error_percent),
    )
    for k, (label, err) in enumerate(bars):
        ax.bar(pos + 0.27 * (k - 1), [mean(n, err) for n in names], 0.27, label=label)
    ax.axhline(3.0, color="k", lw=0.8, ls="--")
    ax.set_xticks(pos, names, rotation=70, fontsize=8)
    ax.set_ylabel("mean |ξ error| [%] (capped at 100)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


register_study_kind(StudyKind("model_error", _jobs, _plot))


def summary(results: Sequence[Result]) -> dict[str, Any]:
    """Per perturbation and overall: errors before/after, within 3 %, bad ``ok`` runs (JSON-ready)."""
    rs = [r for r in results if isinstance(r, ModelErrorResult)]

    def stats(sel: list[ModelErrorResult]) -> dict[str, Any]:
        er = np.array([r.error_reference for r in sel])
        eb = np.array([r.error_before for r in sel])
        ea = np.array([r.error_percent for r in sel])
        return {
            "runs": len(sel),
            "reference_mean": float(np.mean(np.minimum(er, 100.0))),
            "reference_within3": float(100 * np.mean(er < 3)),
            "before_mean": float(np.mean(np.minimum(eb, 100.0))),
            "before_within3": float(100 * np.mean(eb < 3)),
            "after_mean": float(np.mean(np.minimum(ea, 100.0))),
            "after_max": float(np.max(ea)),
            "after_within3": float(100 * np.mean(ea < 3)),
            "ok_over10": int(sum(1 for r in sel if r.after_status == "ok" and r.error_percent > 10)),
            "mismatch": int(sum(1 for r in sel if r.after_status == "model_mismatch")),
            "seconds_median": float(np.median([r.seconds for r in sel])),
        }

    names = list(dict.fromkeys(r.case.perturbation for r in rs))
    out = {n: stats([r for r in rs if r.case.perturbation == n]) for n in names}
    out["all"] = stats(rs)
    calibratable = [r for r in rs if not r.case.perturbation.startswith("ej")]
    if calibratable and len(calibratable) < len(rs):
        out["all but EJ"] = stats(calibratable)
    return out


def table(s: dict[str, Any]) -> list[str]:
    """Markdown table of :func:`summary`."""
    lines = [
        "| perturbation | runs | paper's method (r_error, uncalibrated): mean abs. ξ error | within 3 % "
        "| default objective, uncalibrated: mean | within 3 % | default chain (calibrated): mean | max "
        "| within 3 % | ok and > 10 % off | model_mismatch | median time [s] |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n, st in s.items():
        ref = (
            f"{st['reference_mean']:.2f} % | {st['reference_within3']:.0f} %"
            if "reference_mean" in st
            else "– | –"
        )
        lines.append(
            f"| {n} | {st['runs']} | {ref} | {st['before_mean']:.2f} % | {st['before_within3']:.0f} % | "
            f"{st['after_mean']:.2f} % | {st['after_max']:.2f} % | {st['after_within3']:.0f} % | "
            f"{st['ok_over10']} | {st['mismatch']} | {st['seconds_median']:.2f} |"
        )
    return lines

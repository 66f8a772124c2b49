"""The vehicle-form study of issue 24 (``vbi study vehicle-form`` and its ``-fine`` twin): data
from a vehicle with and without axle masses, the sensors on the axles or on the body, each
identified by the default chain (:func:`~vbi_core.identification.identify_calibrated`) with the
2-DOF half-car (``half_car``) and with the 4-DOF half-car with axles (``half_car_axles``).

The vehicle is the issue's truck (:data:`ISSUE_TRUCK`: axles 700 / 1000 kg on tyres 3.5 / 7 MN/m,
each axle's series stiffness Table 1's 2 / 5 MN/m, the body the rest of Table 1's 18 t); its
2-DOF form is :meth:`~vbi_core.models.vehicle_axles.HalfCarAxles.equivalent_half_car` (the same
body, the axle masses on it, suspension and tyre in series). The data forms (:data:`DATA_FORMS`):

- ``2-DOF``: the equivalent half-car drives (its sensors move with the body);
- ``4-DOF axle``: the truck drives, its accelerometers on the axles;
- ``4-DOF body``: the truck drives, its accelerometers on the body above the axles.

Each is identified with the configured vehicle of each form: the equivalent half-car, or the
truck with the data's sensor placement (on ``2-DOF`` data: sensors on the body). Noise-free,
class A, ξ 3 %; ``refinement`` 2 simulates on twice the elements at half the time step.
"""

from __future__ import annotations

import dataclasses
import math
import textwrap
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config.scenario import RoadSpec, Scenario
from ..errors import ConfigError
from ..identification import AxleRecord, identify_calibrated
from ..models.bridge import Bridge
from ..models.vehicle_axles import HalfCarAxles
from ..simulation.interaction import simulate_crossing
from .kinds import StudyKind, register_study_kind

if TYPE_CHECKING:
    from .cases import Job, Result
    from .definitions import Study

__all__ = ["DATA_FORMS", "ISSUE_TRUCK", "MODEL_FORMS", "VehicleFormCase", "VehicleFormResult"]

#: The issue's test vehicle: axles 700 / 1000 kg on tyres 3.5 / 7 MN/m, each axle's series
#: stiffness Table 1's (2 / 5 MN/m), the body carrying the rest of Table 1's 18 t.
ISSUE_TRUCK = HalfCarAxles(
    body_mass=18000.0 - 1700.0,
    pitch_inertia=55500.0,
    d1=1.95,
    d2=1.05,
    axle_mass1=700.0,
    axle_mass2=1000.0,
    kt1=3.5e6,
    kt2=7e6,
    k1=1.0 / (1.0 / 2e6 - 1.0 / 3.5e6),
    k2=1.0 / (1.0 / 5e6 - 1.0 / 7e6),
    c1=10e3,
    c2=20e3,
)
#: What drives: the 2-DOF form, or the truck with its sensors on the axles or on the body.
DATA_FORMS = ("2-DOF", "4-DOF axle", "4-DOF body")
#: The identifier's vehicle model (the registered names).
MODEL_FORMS = ("half_car", "half_car_axles")
APPROACH = 70.0  # simulated road before the bridge [m]; the record keeps 50 m of it


@dataclass(frozen=True)
class VehicleFormCase:
    """One crossing of the vehicle-form study (its fields are the cache key)."""

    span: str = "15m"
    speed: float = 20.0
    data: str = "4-DOF axle"
    model: str = "half_car_axles"
    damping: float = 0.03
    refinement: int = 1

    def __post_init__(self) -> None:
        if self.data not in DATA_FORMS:
            raise ConfigError(f"vehicle-form data must be one of {', '.join(DATA_FORMS)} (got {self.data!r})")
        if self.model not in MODEL_FORMS:
            raise ConfigError(
                f"vehicle-form model must be one of {', '.join(MODEL_FORMS)} (got {self.model!r})"
            )

    def vehicles(self) -> tuple[Any, Any]:
        """(the vehicle that drives, the one the identifier is configured with)."""
        sensors = "axle" if self.data == "4-DOF axle" else "body"
        truck = dataclasses.replace(ISSUE_TRUCK, sensors=sensors)
        half_car = ISSUE_TRUCK.equivalent_half_car()
        driving = half_car if self.data == "2-DOF" else truck
        return driving, (half_car if self.model == "half_car" else truck)

    def run(self) -> VehicleFormResult:
        t0 = time.perf_counter()
        driving, configured = self.vehicles()
        bridge = dataclasses.replace(Bridge.preset(self.span), damping_ratio=self.damping)
        sc = Scenario(
            bridge=bridge,
            vehicle=driving,
            speed=self.speed,
            road=RoadSpec(road_class="A", seed=1),
            approach=APPROACH,
            run_out=5.0,
        )
        r = self.refinement
        if r > 1:
            sc = sc.replace(
                bridge=dataclasses.replace(bridge, n_elements=r * bridge.n_elements),
                sampling_rate=r * sc.sampling_rate,
            )
        rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=50.0, run_out=4.0, decimate=r)
        est = identify_calibrated(rec, configured, Bridge.preset(self.span))
        lo, hi = est.interval
        return VehicleFormResult(
            case=self,
            estimate=float(est.damping_refined),
            status=est.status,
            low=float(lo),
            high=float(hi),
            seconds=time.perf_counter() - t0,
        )

    @staticmethod
    def load_result(data: dict[str, Any]) -> VehicleFormResult:
        return VehicleFormResult(**{**data, "case": VehicleFormCase(**data["case"])})


@dataclass(frozen=True)
class VehicleFormResult:
    """A :class:`VehicleFormCase` with its estimate, status and 90 % interval."""

    case: VehicleFormCase
    estimate: float
    status: str
    low: float
    high: float
    seconds: float

    @property
    def error_percent(self) -> float:
        e = abs(self.estimate / self.case.damping - 1.0) * 100.0
        return e if math.isfinite(e) else math.inf

    @property
    def covered(self) -> bool:
        return self.low <= self.case.damping <= self.high

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def row(self) -> dict[str, object]:
        c = self.case
        return {
            "span": c.span,
            "speed": c.speed,
            "data": c.data,
            "model": c.model,
            "refinement": c.refinement,
            "true_damping_pct": 100 * c.damping,
            "estimate_pct": 100 * self.estimate,
            "error_pct": self.error_percent,
            "status": self.status,
            "interval_low_pct": 100 * self.low,
            "interval_high_pct": 100 * self.high,
            "seconds": self.seconds,
        }


def _jobs(study: Study) -> list[Job]:
    return [
        VehicleFormCase(
            span=s, speed=float(v), data=d, model=m, damping=float(xi), refinement=study.refinement
        )
        for s in study.spans
        for v in study.speeds
        for d in DATA_FORMS
        for m in MODEL_FORMS
        for xi in study.dampings
    ]


def _results(results: Sequence[Result]) -> list[VehicleFormResult]:
    return [r for r in results if isinstance(r, VehicleFormResult)]


def _plot(study: Study, results: Sequence[Result], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rs = _results(results)
    pairs = [(d, m) for d in DATA_FORMS for m in MODEL_FORMS]
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    pos = np.arange(len(pairs))
    spans = list(dict.fromkeys(r.case.span for r in rs))
    width = 0.8 / max(len(spans), 1)
    for k, span in enumerate(spans):
        means = []
        for d, m in pairs:
            e = [
                min(r.error_percent, 100.0)
                for r in rs
                if (r.case.data, r.case.model, r.case.span) == (d, m, span)
            ]
            means.append(float(np.mean(e)) if e else float("nan"))
        ax.bar(pos + width * (k - (len(spans) - 1) / 2), means, width, label=span)
    ax.axhline(3.0, color="k", lw=0.8, ls="--")
    ax.set_xticks(pos, [f"{d} data\n{m}" for d, m in pairs], fontsize=7)
    ax.set_yscale("log")
    ax.set_ylabel("mean |ξ error| [%] (capped at 100)")
    ax.set_title(textwrap.fill(title, 100), fontsize=8)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


register_study_kind(StudyKind("vehicle_form", _jobs, _plot))


def summary(results: Sequence[Result]) -> dict[str, Any]:
    """Per data form and identifier model: errors, within 3 %, wrong ``ok`` (JSON-ready)."""
    rs = _results(results)
    out: dict[str, Any] = {}
    for d in DATA_FORMS:
        for m in MODEL_FORMS:
            sel = [r for r in rs if r.case.data == d and r.case.model == m]
            if not sel:
                continue
            e = np.array([r.error_percent for r in sel])
            out[f"{d} / {m}"] = {
                "runs": len(sel),
                "mean": float(np.mean(np.minimum(e, 100.0))),
                "max": float(np.max(e)),
                "within3": float(100 * np.mean(e < 3)),
                "ok": int(sum(r.status == "ok" for r in sel)),
                "ok_over10": int(sum(1 for r in sel if r.status == "ok" and r.error_percent > 10)),
                "mismatch": int(sum(r.status == "model_mismatch" for r in sel)),
                "coverage": float(100 * np.mean([r.covered for r in sel])),
                "seconds_median": float(np.median([r.seconds for r in sel])),
            }
    return out


def table(s: dict[str, Any]) -> list[str]:
    """Markdown table of :func:`summary`."""
    lines = [
        "| data / identified with | runs | mean abs. ξ error | max | within 3 % | ok | ok and > 10 % off "
        "| model_mismatch | 90 % interval covers | median time [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n, st in s.items():
        lines.append(
            f"| {n} | {st['runs']} | {st['mean']:.2f} % | {st['max']:.2f} % | {st['within3']:.0f} % | "
            f"{st['ok']} | {st['ok_over10']} | {st['mismatch']} | {st['coverage']:.0f} % | "
            f"{st['seconds_median']:.2f} |"
        )
    return lines

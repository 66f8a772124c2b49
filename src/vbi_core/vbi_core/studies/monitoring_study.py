"""The ``monitoring`` study kind (issue 26): does the change test see a bridge's damping rise?

One bridge of its own (22 m, ξ = 2.4 %, first frequency 3.9 Hz; not a paper preset) is crossed
200 times by three vehicles of their own (different masses, suspensions and speeds) at SNR 20;
from crossing 100 on its damping is 30 % higher. Its no-change twin keeps ξ. The change test
(:mod:`~vbi_core.monitoring.change`) runs on each; measured: the detection delay (crossings
from the change to the alarm) and the false alarms per 1000 crossings.

**The shortcut, and its check.** 400 full crossings per replicate, over many seeded replicates,
would take hours; the runs of this kind are a handful of *full* crossings (simulated and
identified by the pipeline's calibrated chain) per vehicle, at the base ξ and at +30 %. From
the base runs, the per-crossing model is fitted per vehicle: its relative bias
``b_v = mean(ξ̂/ξ − 1)`` and the pairs ``(σ_i, z_i)`` of its runs, ``z_i = (ξ̂_i − ξ(1 + b_v))/σ_i``.
A synthetic crossing of vehicle v at true ξ draws one pair at random and reports ``σ = σ_i``,
``ξ̂ = ξ(1 + b_v) + σ_i z_i`` (a residual bootstrap: the runs' own spread, heavy tails and
stated errors; σ does not scale with ξ, as the full runs show). The +30 % full runs, which the
fit did not see, check it: their residuals under the model should have mean ≈ 0 and RMS ≈ the
fitted runs' (:func:`summary` reports both). The bootstrap knows only the tails of the handful
of runs it was fitted to.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config.scenario import RoadSpec, Scenario
from ..identification.calibration.chain import identify_calibrated
from ..identification.record import AxleRecord
from ..models.bridge import Bridge
from ..models.vehicle import HalfCar
from ..monitoring.change import ChangeOptions, change_test
from ..monitoring.store import StoredEstimate
from ..pipeline.config import PipelineConfig
from ..simulation.interaction import simulate_crossing
from .cases import Result
from .kinds import StudyKind, register_study_kind

if TYPE_CHECKING:
    from .definitions import Study

__all__ = ["BRIDGE", "VEHICLES", "MonitoringCrossing", "simulate_monitoring", "summary", "table"]

#: The monitored bridge (ξ is the study's).
BRIDGE = Bridge(span=22.0, youngs_modulus=3.5e10, second_moment=1.15, mass_per_length=27500.0)
#: The fleet: name → (vehicle, speed [m/s]).
VEHICLES: dict[str, tuple[HalfCar, float]] = {
    "/car1": (HalfCar(body_mass=15000.0, pitch_inertia=47000.0, d1=1.8, d2=1.1, k1=1.8e6, k2=4.5e6), 18.0),
    "/car2": (
        HalfCar(
            body_mass=21000.0, pitch_inertia=64000.0, d1=2.0, d2=1.2, k1=2.3e6, k2=5.6e6, c1=12e3, c2=23e3
        ),
        22.0,
    ),
    "/car3": (HalfCar(body_mass=17500.0, pitch_inertia=52000.0, d1=1.9, d2=1.0, k1=2.1e6, k2=4.8e6), 25.0),
}
RISE = 0.30
CROSSINGS = 200
CHANGE_AT = 100
REPLICATES = 200
#: The false-alarm rate the study's test is set to (the goal is <= 1 per 1000 crossings).
FALSE_ALARM_RATE = 5e-4


@dataclass(frozen=True)
class MonitoringCrossing:
    """One full crossing of :data:`BRIDGE` by vehicle ``vehicle``: simulated on a finer model
    (2× elements, Δt/2: the identifier's model is not the one that made the data), identified by
    the pipeline's calibrated chain with the pipeline's defaults."""

    vehicle: str
    damping: float
    seed: int
    snr: float = 20.0
    refinement: int = 2

    def scenario(self) -> Scenario:
        """The simulated drive: ``refinement`` × the identifier's elements and sampling rate."""
        veh, speed = VEHICLES[self.vehicle]
        fine = {"damping_ratio": self.damping, "n_elements": BRIDGE.n_elements * self.refinement}
        return Scenario(
            bridge=Bridge(**{**asdict(BRIDGE), **fine}),
            sampling_rate=8192.0 * self.refinement,
            vehicle=veh,
            road=RoadSpec(road_class="A", seed=self.seed),
            speed=speed,
            approach=60.0,
            snr=self.snr,
            noise_seed=1000 * self.seed + 10 * int(self.vehicle[-1]) + round(100 * self.damping),
        )

    def run(self) -> MonitoringResult:
        cfg = PipelineConfig()
        sc = self.scenario()
        rec, _ = AxleRecord.from_crossing(
            simulate_crossing(sc),
            approach=cfg.record_approach,
            run_out=cfg.calibration_options().search_room,
            decimate=self.refinement,
        )
        est = identify_calibrated(
            rec,
            sc.vehicle,
            BRIDGE,
            options=cfg.identification_options(),
            calibration=cfg.calibration_options(),
        )
        return MonitoringResult(self, est.damping_refined, est.std, est.status)

    @staticmethod
    def load_result(data: dict[str, Any]) -> MonitoringResult:
        return MonitoringResult(
            MonitoringCrossing(**data["case"]), data["damping_refined"], data["std"], data["status"]
        )


@dataclass(frozen=True)
class MonitoringResult:
    case: MonitoringCrossing
    damping_refined: float
    std: float
    status: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "case": asdict(self.case),
            "damping_refined": self.damping_refined,
            "std": self.std,
            "status": self.status,
        }

    def row(self) -> dict[str, object]:
        return {
            **asdict(self.case),
            "damping_refined": self.damping_refined,
            "std": self.std,
            "status": self.status,
        }

    @property
    def usable(self) -> bool:
        return (
            self.status in ("ok", "low_confidence") and math.isfinite(self.damping_refined) and self.std > 0
        )


@dataclass(frozen=True)
class CrossingModel:
    """The per-crossing model (module docstring): per vehicle its relative bias ``b_v`` and the
    ``(σ, z)`` pairs of its full runs, resampled."""

    pairs: dict[str, tuple[tuple[float, float], ...]]
    bias: dict[str, float]

    @property
    def std(self) -> dict[str, float]:
        """Median σ of each vehicle's crossings [-]."""
        return {v: float(np.median([p[0] for p in ps])) for v, ps in self.pairs.items()}

    @property
    def kappa(self) -> float:
        """RMS of the fitted runs' standardised residuals (1: the intervals hold)."""
        z = [p[1] for ps in self.pairs.values() for p in ps]
        return float(np.sqrt(np.mean(np.square(z))))

    def draw(self, vehicle: str, xi: float, rng: np.random.Generator) -> tuple[float, float]:
        """A synthetic crossing of ``vehicle`` at true ``xi``: (ξ̂, σ)."""
        ps = self.pairs[vehicle]
        sigma, z = ps[int(rng.integers(len(ps)))]
        return xi * (1.0 + self.bias[vehicle]) + sigma * z, sigma

    def residuals(self, runs: Sequence[MonitoringResult]) -> np.ndarray:
        """``(ξ̂ − ξ(1 + b_v)) / σ`` of full runs: distributed as the fitted runs' where it holds."""
        return np.array(
            [(r.damping_refined - r.case.damping * (1 + self.bias[r.case.vehicle])) / r.std for r in runs]
        )


def fit_model(runs: Sequence[MonitoringResult]) -> CrossingModel:
    """Fit :class:`CrossingModel` to full runs (usable ones) at one damping."""
    pairs, bias = {}, {}
    for v in VEHICLES:
        sel = [r for r in runs if r.case.vehicle == v and r.usable]
        if not sel:
            continue
        bias[v] = float(np.mean([r.damping_refined / r.case.damping - 1 for r in sel]))
        pairs[v] = tuple((r.std, (r.damping_refined - r.case.damping * (1 + bias[v])) / r.std) for r in sel)
    return CrossingModel(pairs, bias)


def simulate_monitoring(
    model: CrossingModel,
    *,
    base: float,
    rise: float,
    replicates: int = REPLICATES,
    seed: int = 26,
    options: ChangeOptions | None = None,
) -> tuple[list[int | None], int, int]:
    """Replicates of :data:`CROSSINGS` synthetic crossings (vehicles drawn at random), ξ times
    ``1 + rise`` from :data:`CHANGE_AT` on. Returns each replicate's detection delay (crossings
    from the change to the first alarm at or after it; ``None``: not detected), the false alarms
    (before the change, or anywhere when ``rise == 0``) and the crossings they were counted over."""
    opts = options or ChangeOptions(false_alarm_rate=FALSE_ALARM_RATE)
    rng = np.random.default_rng(seed)
    names = sorted(model.pairs)
    delays: list[int | None] = []
    false, watched = 0, 0
    for _ in range(replicates):
        recs = []
        for j in range(CROSSINGS):
            v = names[int(rng.integers(len(names)))]
            xi = base * (1.0 + rise) if j >= CHANGE_AT else base
            est, sigma = model.draw(v, xi, rng)
            recs.append(
                StoredEstimate(bridge_id="b", vehicle=v, crossing_time=float(j), damping=est, std=sigma)
            )
        t = change_test(recs, options=opts)
        end = CHANGE_AT if rise else CROSSINGS
        false += sum(1 for a in t.alarms if a < end)
        watched += end - opts.reference
        after = [a for a in t.alarms if a >= CHANGE_AT]
        delays.append(after[0] - CHANGE_AT + 1 if rise and after else None)
    return delays, false, watched


def _jobs(study: Study) -> list[Any]:
    return [
        MonitoringCrossing(vehicle=v, damping=xi, seed=s, snr=snr, refinement=study.refinement)
        for v in VEHICLES
        for xi in (study.dampings[0], round(study.dampings[0] * (1 + RISE), 6))
        for snr in study.snrs
        for s in study.seeds
    ]


def summary(results: Sequence[Result]) -> dict[str, Any]:
    """The model fit, its check on the +30 % full runs, and the monitoring statistics."""
    return dict(_summary(tuple(r for r in results if isinstance(r, MonitoringResult))))


@functools.lru_cache(maxsize=4)
def _summary(runs: tuple[MonitoringResult, ...]) -> dict[str, Any]:  # the figure and the table share it
    base = min(r.case.damping for r in runs)
    model = fit_model([r for r in runs if r.case.damping == base])
    check = [r for r in runs if r.case.damping != base and r.usable and r.case.vehicle in model.bias]
    z = model.residuals(check) if check else np.array([math.nan])
    delays, false_c, watched_c = simulate_monitoring(model, base=base, rise=RISE)
    _, false_n, watched_n = simulate_monitoring(model, base=base, rise=0.0, seed=27)
    found = [d for d in delays if d is not None]
    return {
        "full_runs": len(runs),
        "usable": sum(r.usable for r in runs),
        "std": model.std,
        "std_check": {
            v: float(np.median([r.std for r in check if r.case.vehicle == v]))
            for v in model.pairs
            if any(r.case.vehicle == v for r in check)
        },
        "bias": model.bias,
        "kappa": model.kappa,
        "check_runs": len(check),
        "check_mean": float(np.mean(z)),
        "check_rms": float(np.sqrt(np.mean(z**2))),
        "replicates": len(delays),
        "detected": len(found),
        "delay_median": float(np.median(found)) if found else math.nan,
        "delay_p95": float(np.percentile(found, 95)) if found else math.nan,
        "delay_max": float(max(found)) if found else math.nan,
        "false_alarms_per_1000": 1000.0 * (false_c + false_n) / max(watched_c + watched_n, 1),
        "false_alarms": false_c + false_n,
        "crossings_watched": watched_c + watched_n,
        "false_alarm_rate": FALSE_ALARM_RATE,
        "delays": [d if d is not None else -1 for d in delays],
    }


def table(s: dict[str, Any]) -> list[str]:
    """The report's lines of :func:`summary`."""
    lines = [
        "| vehicle | median σ of a crossing, base ξ | at +30 % (check) | relative bias |",
        "|---|---|---|---|",
    ]
    for v, sd in s["std"].items():
        chk = s["std_check"].get(v, math.nan)
        lines.append(f"| {v} | {100 * sd:.3f} % | {100 * chk:.3f} % | {100 * s['bias'][v]:+.2f} % |")
    lines += [
        "",
        f"Shortcut: the per-crossing model is fitted to the {s['full_runs'] - s['check_runs']} usable full "
        f"crossings at the base ξ (standardised residual RMS κ = {s['kappa']:.2f}) and checked on the "
        f"{s['check_runs']} full crossings at +30 % it did not see: their residuals under it have mean "
        f"{s['check_mean']:+.2f} and RMS {s['check_rms']:.2f} (0 and κ where it holds).",
        "",
        "| goal | measured |",
        "|---|---|",
        f"| detection within ≤ 20 crossings of a 30 % rise | median {s['delay_median']:g}, 95th percentile "
        f"{s['delay_p95']:g}, max {s['delay_max']:g}; {s['detected']}/{s['replicates']} detected |",
        f"| false alarms ≤ 1 per 1000 crossings | {s['false_alarms_per_1000']:.2f} "
        f"({s['false_alarms']} in {s['crossings_watched']}; test set to {1000 * s['false_alarm_rate']:g}) |",
    ]
    return lines


def _plot(study: Study, results: Sequence[Result], path: Path, title: str) -> None:
    from .figures import _pyplot, _save

    s = summary(results)
    plt = _pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.0, 3.6))
    d = [x for x in s["delays"] if x >= 0]
    a.hist(d, bins=range(0, max(d, default=1) + 2), color="tab:blue")
    a.axvline(20, color="k", ls="--", lw=1)
    a.set_xlabel("detection delay [crossings]")
    a.set_ylabel("replicates")
    vs = list(s["std"])
    x = np.arange(len(vs))
    b.bar(x - 0.2, [100 * s["std"][v] for v in vs], width=0.4, color="tab:gray", label="base ξ (fit)")
    b.bar(
        x + 0.2,
        [100 * s["std_check"].get(v, math.nan) for v in vs],
        width=0.4,
        color="tab:red",
        label="+30 % (check)",
    )
    b.set_xticks(x, vs)
    b.set_ylabel("median σ of one crossing [ξ in %]")
    b.legend(fontsize=7)
    fig.suptitle(
        f"{study.name}: 30 % rise detected after median {s['delay_median']:g} crossings; "
        f"false alarms {s['false_alarms_per_1000']:.2f} per 1000 crossings",
        fontsize=9,
    )
    fig.tight_layout()
    _save(fig, path)


register_study_kind(StudyKind("monitoring", _jobs, _plot))

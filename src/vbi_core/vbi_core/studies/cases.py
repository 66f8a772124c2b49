"""One run of a parametric study: simulate a crossing, then identify its damping (a :class:`Case`)
or map its error surface over damping and a stiffness (a :class:`SurfaceCase`).

Runs are plain, picklable, frozen data with a JSON form, so they can be cached by their parameters
(:mod:`vbi_core.runner`) and executed anywhere: serially, on local cores or on a Dask cluster.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np

from .._validate import one_of, positive, positive_int
from ..config.scenario import RoadSpec, Scenario
from ..errors import ConfigError
from ..identification import IdentificationOptions, error_surface, identify_damping
from ..identification.options import DEFAULT_OBJECTIVE, LIKELIHOOD_GRID, LikelihoodOptions
from ..identification.record import AxleRecord
from ..identification.uncertainty import LikelihoodCurve
from ..models.bridge import Bridge
from ..models.vehicle_model import VEHICLE_MODELS
from ..simulation.interaction import simulate_crossing
from .jobs import Job, Result, run_job

HALF_CAR = VEHICLE_MODELS["half_car"]

__all__ = [
    "Case",
    "CaseResult",
    "Job",
    "Result",
    "SurfaceCase",
    "SurfaceResult",
    "run_case",
    "run_job",
]


@dataclass(frozen=True)
class Case:
    """One simulated crossing and its identification.

    Parameters
    ----------
    span : {"15m", "25m", "35m"}
    speed : float
        [m/s].
    damping : float
        True damping ratio [-].
    road_class : str
        ISO 8608 class.
    seed : int
        Road profile seed.
    snr : float
        Measurement SNR (0 = noise-free); noisy data are low-passed at 100 Hz.
    initial_conditions : {"known", "assumed"}
    refinement : int
        Simulate with ``refinement`` × the elements and × the sampling rate of the identifier's
        model, then measure every ``refinement``-th sample (1 = the same discretisation, the
        "inverse crime"; 2 = the honest check).
    vehicle : {"paper", "frequency_matched"}
    pothole : bool
    integrator : {"wilson", "newmark"}
        The simulator's integrator (the identifier always uses Wilson-θ).
    noise_seed : int
        Seed of the measurement noise; -1: ``1000 seed + 10 speed`` (a new noise draw of the
        same road and speed is another ``noise_seed``).
    """

    span: str = "15m"
    speed: float = 20.0
    damping: float = 0.03
    road_class: str = "A"
    seed: int = 1
    snr: float = 0.0
    initial_conditions: str = "known"
    refinement: int = 1
    vehicle: str = "paper"
    pothole: bool = False
    integrator: str = "wilson"
    noise_seed: int = -1

    def __post_init__(self) -> None:
        one_of("initial_conditions", self.initial_conditions, ("known", "assumed"))
        one_of("vehicle", self.vehicle, tuple(HALF_CAR.presets))
        positive("speed", self.speed)
        positive_int("refinement", self.refinement, maximum=8)

    def run(self) -> CaseResult:
        """Simulate the crossing and identify its damping (:func:`run_case`)."""
        return run_case(self)

    @staticmethod
    def load_result(data: dict[str, Any]) -> CaseResult:
        """The result from its :meth:`CaseResult.to_dict` form (the runner's cache)."""
        return CaseResult.from_dict(data)

    def scenario(self) -> Scenario:
        """The identifier's model of the drive (bridge mesh, sampling rate)."""
        return Scenario(
            bridge=Bridge.preset(self.span, damping_ratio=self.damping),
            vehicle=HALF_CAR.presets[self.vehicle](),
            road=RoadSpec(road_class=self.road_class, seed=self.seed, pothole=self.pothole),
            speed=self.speed,
            snr=self.snr,
            noise_seed=self.noise_seed if self.noise_seed >= 0 else self.seed * 1000 + round(self.speed * 10),
        )


@dataclass(frozen=True)
class CaseResult:
    """A :class:`Case` with its estimate (fields of both, flat, for tables)."""

    case: Case
    damping_grid: float
    damping_refined: float
    status: str
    reason: str
    depth: float
    dynamic_fraction: float
    iterations: int
    std: float = math.nan
    interval: tuple[float, float] = (math.nan, math.nan)
    noise: tuple[float, float] = (math.nan, math.nan)
    damping_reference: float = math.nan
    curve: tuple[float, ...] = ()
    curve_stats: tuple[float, ...] = (math.nan, math.nan, 0, 0)

    @property
    def error_percent(self) -> float:
        """Absolute error of the refined estimate, % of the true damping."""
        return abs(self.damping_refined / self.case.damping - 1.0) * 100.0

    @property
    def reference_error_percent(self) -> float:
        """Absolute error of the paper's ``r_error`` estimate of the same crossing [%]."""
        return abs(self.damping_reference / self.case.damping - 1.0) * 100.0

    @property
    def covered(self) -> bool:
        """The 90 % interval contains the true damping (False without an interval)."""
        lo, hi = self.interval
        return bool(lo <= self.case.damping <= hi)

    def likelihood_curve(self) -> LikelihoodCurve | None:
        """The stored likelihood curve (on :data:`CURVE_GRID`), for fusion; None without one."""
        if not self.curve:
            return None
        # (dispersion, κ, bins, κ's dof, model-form flattening, its sd); older results: 3-4
        disp, kappa, n_band, dof, floor, model_sd = (*self.curve_stats, 0.0, 1.0, 0.0)[:6]
        if len(self.curve_stats) == 4:
            floor, model_sd = 1.0, 0.0
        return LikelihoodCurve(
            xi=np.array(CURVE_GRID),
            nll=np.array(self.curve),
            dispersion=disp,
            kappa=kappa,
            n_band=int(n_band),
            kappa_dof=float(dof) if dof > 0 else math.inf,  # 0: known (JSON has no inf)
            floor=float(floor),
            model_sd=float(model_sd),
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON form (the cache's)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CaseResult:
        """Inverse of :meth:`to_dict`."""
        out = {**data, "case": Case(**data["case"])}
        for key in ("interval", "noise", "curve", "curve_stats"):
            if key in out:
                out[key] = tuple(out[key])
        return cls(**out)

    def row(self) -> dict[str, object]:
        """One tidy row: every parameter and result."""
        out: dict[str, object] = dict(asdict(self.case))
        out.update(
            damping_grid=self.damping_grid,
            damping_refined=self.damping_refined,
            error_percent=self.error_percent,
            status=self.status,
            reason=self.reason,
            depth=self.depth,
            dynamic_fraction=self.dynamic_fraction,
            iterations=self.iterations,
            std=self.std,
            interval_low=self.interval[0],
            interval_high=self.interval[1],
            covered=self.covered,
            noise_front=self.noise[0],
            noise_rear=self.noise[1],
            damping_reference=self.damping_reference,
            reference_error_percent=self.reference_error_percent,
        )
        return out


def _measure(case: Case) -> tuple[Scenario, AxleRecord, Any]:
    """Simulate the case's crossing; the identifier's model, the record and the true state."""
    model = case.scenario()
    sim = model.replace(integrator=case.integrator)
    if case.refinement > 1:
        r = case.refinement
        sim = sim.replace(
            bridge=dataclasses.replace(model.bridge, n_elements=r * model.bridge.n_elements),
            sampling_rate=r * model.sampling_rate,
        )
    crossing = simulate_crossing(sim)
    record, state0 = AxleRecord.from_crossing(crossing, decimate=case.refinement)
    return model, record, (state0, crossing.iterations)


def _options(case: Case, objective: str = DEFAULT_OBJECTIVE) -> IdentificationOptions:
    return IdentificationOptions(lowpass=100.0 if case.snr > 0 else 0.0, objective=objective)


#: Damping ratios at which a run's likelihood curve is stored (every 8th of the fine grid).
CURVE_GRID: tuple[float, ...] = tuple(
    float(v) for v in np.geomspace(LIKELIHOOD_GRID[0], LIKELIHOOD_GRID[-1], LikelihoodOptions().n_fine)[::8]
)


def run_case(case: Case) -> CaseResult:
    """Simulate the case's crossing and identify its damping, with the default objective and,
    for comparison, the paper's ``r_error`` (``damping_reference``)."""
    model, record, (state0, iterations) = _measure(case)
    ic = state0 if case.initial_conditions == "known" else None
    est = identify_damping(record, model.vehicle, model.bridge, initial_state=ic, options=_options(case))
    if DEFAULT_OBJECTIVE == "r_error":
        reference = est.damping_refined
    else:
        ref = identify_damping(
            record, model.vehicle, model.bridge, initial_state=ic, options=_options(case, "r_error")
        )
        reference = ref.damping_refined
    curve: tuple[float, ...] = ()
    stats: tuple[float, ...] = (math.nan, math.nan, 0, 0)
    lk = est.likelihood
    if lk is not None:
        on = np.interp(np.log(CURVE_GRID), np.log(lk.xi), lk.nll)
        curve = tuple(float(f"{v:.7g}") for v in on)
        dof = lk.kappa_dof if math.isfinite(lk.kappa_dof) else 0.0
        stats = (lk.dispersion, lk.kappa, lk.n_band, dof, lk.floor, lk.model_sd)
    return CaseResult(
        case=case,
        damping_grid=est.damping,
        damping_refined=est.damping_refined,
        status=est.status,
        reason=est.reason,
        depth=est.depth,
        dynamic_fraction=est.dynamic_fraction,
        iterations=iterations,
        std=est.std,
        interval=est.interval,
        noise=est.noise,
        damping_reference=reference,
        curve=curve,
        curve_stats=stats,
    )


#: The surface studies' grids (paper 4.7): stiffness factors 0.9 … 1.1 and ξ = 2 … 4 %.
STIFFNESS_GRID: tuple[float, ...] = tuple(np.round(np.arange(0.90, 1.1001, 0.005), 4).tolist())
SURFACE_DAMPING_GRID: tuple[float, ...] = tuple(np.round(np.arange(0.020, 0.0401, 0.001), 4).tolist())


@dataclass(frozen=True)
class SurfaceCase:
    """The error surface of one crossing over (damping, stiffness factor) (paper 4.7).

    Parameters
    ----------
    crossing : Case
        The simulated crossing (its ``damping`` is the true one).
    search : {"bridge", "suspension"}
        Scale the bridge's ``EJ`` or the front suspension ``K1`` of the identifier's model.
    stiffness_grid : tuple of float
        Stiffness factors tried [-].
    damping_grid : tuple of float
        Damping ratios tried [-].
    """

    crossing: Case = Case()
    search: Literal["bridge", "suspension"] = "bridge"
    stiffness_grid: tuple[float, ...] = STIFFNESS_GRID
    damping_grid: tuple[float, ...] = SURFACE_DAMPING_GRID

    def __post_init__(self) -> None:
        one_of("search", self.search, ("bridge", "suspension"))
        for name in ("stiffness_grid", "damping_grid"):
            grid = getattr(self, name)
            if len(grid) < 1 or not all(np.isfinite(v) and v > 0 for v in grid):
                raise ConfigError(f"{name} must hold positive, finite values (got {grid!r})")
        if max(self.damping_grid) >= 1.0:
            raise ConfigError(f"damping_grid must lie in (0, 1) (got max {max(self.damping_grid)!r})")

    def run(self) -> SurfaceResult:
        """Simulate the crossing and map its error surface (:func:`run_surface`)."""
        return run_surface(self)

    @staticmethod
    def load_result(data: dict[str, Any]) -> SurfaceResult:
        """The result from its :meth:`SurfaceResult.to_dict` form (the runner's cache)."""
        return SurfaceResult.from_dict(data)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SurfaceCase:
        return cls(
            crossing=Case(**data["crossing"]),
            search=data["search"],
            stiffness_grid=tuple(data["stiffness_grid"]),
            damping_grid=tuple(data["damping_grid"]),
        )


@dataclass(frozen=True, eq=False)
class SurfaceResult:
    """A :class:`SurfaceCase` with its surface; ``error[i][j]`` is at ``damping_grid[i]``,
    ``stiffness_grid[j]`` [m²]."""

    case: SurfaceCase
    damping: float
    stiffness_factor: float
    error: tuple[tuple[float, ...], ...]
    default_damping: float = math.nan
    default_stiffness_factor: float = math.nan
    default_least_error: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return {**out, "case": self.case.to_dict(), "error": [list(r) for r in self.error]}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SurfaceResult:
        scalars = ("damping", "stiffness_factor", "default_damping", "default_stiffness_factor")
        return cls(
            case=SurfaceCase.from_dict(data["case"]),
            error=tuple(tuple(float(v) for v in r) for r in data["error"]),
            default_least_error=float(data.get("default_least_error", math.nan)),
            **{k: float(data.get(k, math.nan)) for k in scalars},
        )

    def row(self) -> dict[str, object]:
        """One tidy row: the crossing's parameters, the search and the surface minimum."""
        out: dict[str, object] = dict(asdict(self.case.crossing))
        out.update(
            search=self.case.search,
            stiffness_min=min(self.case.stiffness_grid),
            stiffness_max=max(self.case.stiffness_grid),
            damping_min=min(self.case.damping_grid),
            damping_max=max(self.case.damping_grid),
            damping_at_minimum=self.damping,
            stiffness_factor_at_minimum=self.stiffness_factor,
            least_error=float(np.min(self.error)),
            default_damping_at_minimum=self.default_damping,
            default_stiffness_factor_at_minimum=self.default_stiffness_factor,
            default_least_error=self.default_least_error,
        )
        return out


def run_surface(case: SurfaceCase) -> SurfaceResult:
    """Simulate the crossing and compute its error surface (:func:`~vbi_core.identify.error_surface`)
    of the paper's ``r_error`` and, for the bridge's EJ, the minimum of the default objective's."""
    model, record, (state0, _) = _measure(case.crossing)
    c = case.crossing

    ic = state0 if c.initial_conditions == "known" else None
    grids = {"stiffness_grid": case.stiffness_grid, "damping_grid": case.damping_grid}
    kw: dict[str, Any] = {"kind": case.search, **grids, "initial_state": ic, "options": _options(c)}
    surf = error_surface(record, model.vehicle, model.bridge, objective="r_error", **kw)
    default = (math.nan, math.nan, math.nan)
    if case.search == "bridge":
        other = DEFAULT_OBJECTIVE != "r_error"
        d = (
            error_surface(record, model.vehicle, model.bridge, objective=DEFAULT_OBJECTIVE, **kw)
            if other
            else surf
        )
        default = (d.damping, d.stiffness_factor, float(np.min(d.error)))
    return SurfaceResult(
        case=case,
        damping=surf.damping,
        stiffness_factor=surf.stiffness_factor,
        error=tuple(tuple(float(v) for v in r) for r in surf.error),
        default_damping=default[0],
        default_stiffness_factor=default[1],
        default_least_error=default[2],
    )

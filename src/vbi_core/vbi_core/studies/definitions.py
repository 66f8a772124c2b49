"""The paper's parametric studies (SPEC §3, paper section 4) and user-defined ones.

A :class:`Study` is a grid of runs: spans × speeds × damping ratios × road classes × SNRs × seeds
for one set of model options. ``kind="crossings"`` identifies each crossing's damping (Figs.
10-14), ``kind="surface"`` maps each crossing's error over (damping, stiffness factor) (Figs.
15-19), ``kind="traces"`` is one crossing shown step by step (Figs. 4-9). Every paper study has an
honest ``-fine`` twin whose data come from a finer discretisation (2× elements, Δt/2) than the
identifier's model; ``fig10-newmark`` also swaps the integrator.

User studies are YAML files (parsed with ``yaml.safe_load``, nothing executed)::

    study:
      name: my-study
      kind: crossings
      spans: [15m, 25m]
      speeds: {start: 10, stop: 30, step: 5}
      dampings: [0.02, 0.03]
      road_classes: [A]
      snrs: [0, 20]
      seeds: [1, 2, 3]
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .._validate import non_negative, one_of, positive, positive_int
from ..config.files import read_yaml
from ..errors import ConfigError
from ..models.bridge import BRIDGE_PRESETS
from ..models.road import ISO8608_CLASSES
from . import monitoring_study, uncertainty_studies, vehicle_form  # noqa: F401  (register their kinds)
from .cases import HALF_CAR, STIFFNESS_GRID, SURFACE_DAMPING_GRID, Case, Job, SurfaceCase
from .kinds import STUDY_KINDS
from .model_error import perturbation

__all__ = ["PAPER_STUDIES", "Study", "load_study", "select"]

PAPER_SPEEDS: tuple[float, ...] = tuple(float(v) for v in range(10, 31))
FIG11_DAMPINGS: tuple[float, ...] = tuple(round(0.01 + 0.005 * i, 4) for i in range(9))


@dataclass(frozen=True)
class Study:
    """A named grid of runs (every combination of the tuples).

    Parameters
    ----------
    name : str
        Identifier (letters, digits, ``-``, ``_``); also the output folder.
    title : str
    kind : {"crossings", "surface", "traces", "noise", "fusion"}
    figure : str
        The paper's figure(s) it reproduces ("" for a user study).
    spans : tuple of {"15m", "25m", "35m"}
    speeds : tuple of float
        [m/s], in (0, 100].
    dampings : tuple of float
        True damping ratios [-], in (0, 1).
    road_classes : tuple of str
        ISO 8608 classes A-H.
    snrs : tuple of float
        Measurement SNRs (0 = noise-free).
    seeds : tuple of int
        Road profile seeds.
    initial_conditions : {"known", "assumed"}
    refinement : int
        1 = the identifier's own discretisation (inverse crime); 2 = data from 2× elements, Δt/2.
    integrator : {"wilson", "newmark"}
        The simulator's integrator.
    vehicle : {"paper", "frequency_matched"}
    pothole : bool
    search : {"bridge", "suspension"}
        Surface studies: which stiffness is scaled.
    stiffness_grid, damping_grid : tuple of float
        Surface studies: the grid [-].
    perturbations : tuple of str
        Model-error studies (``kind="model_error"``): the perturbations run
        (:data:`~vbi_core.studies.model_error.MODEL_ERRORS` when empty).
    """

    name: str
    title: str = ""
    kind: str = "crossings"
    figure: str = ""
    spans: tuple[str, ...] = ("15m", "25m", "35m")
    speeds: tuple[float, ...] = PAPER_SPEEDS
    dampings: tuple[float, ...] = (0.03,)
    road_classes: tuple[str, ...] = ("A",)
    snrs: tuple[float, ...] = (0.0,)
    seeds: tuple[int, ...] = (1,)
    initial_conditions: Literal["known", "assumed"] = "known"
    refinement: int = 1
    integrator: Literal["wilson", "newmark"] = "wilson"
    vehicle: Literal["paper", "frequency_matched"] = "paper"
    pothole: bool = False
    search: Literal["bridge", "suspension"] = "bridge"
    stiffness_grid: tuple[float, ...] = STIFFNESS_GRID
    damping_grid: tuple[float, ...] = SURFACE_DAMPING_GRID
    perturbations: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.name or not all(ch.isalnum() or ch in "-_" for ch in self.name):
            raise ConfigError(f"study name must be letters, digits, '-' or '_' (got {self.name!r})")
        one_of("kind", self.kind, tuple(STUDY_KINDS))
        one_of("initial_conditions", self.initial_conditions, ("known", "assumed"))
        one_of("integrator", self.integrator, ("wilson", "newmark"))
        one_of("vehicle", self.vehicle, tuple(HALF_CAR.presets))
        one_of("search", self.search, ("bridge", "suspension"))
        positive_int("refinement", self.refinement, maximum=8)
        for field in ("spans", "speeds", "dampings", "road_classes", "snrs", "seeds"):
            if len(getattr(self, field)) == 0:
                raise ConfigError(f"{field} must not be empty")
        for s in self.spans:
            one_of("spans", s, tuple(BRIDGE_PRESETS))
        for c in self.road_classes:
            one_of("road_classes", c, tuple(ISO8608_CLASSES))
        for v in self.speeds:
            positive("speeds", v)
            if v > 100.0:
                raise ConfigError(f"speeds must be in (0, 100] m/s (got {v!r})")
        for d in self.dampings:
            if not 0.0 < d < 1.0:
                raise ConfigError(f"dampings must be in (0, 1) (got {d!r})")
        for snr in self.snrs:
            non_negative("snrs", snr)
        for seed in self.seeds:
            if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
                raise ConfigError(f"seeds must be non-negative integers (got {seed!r})")
        for spec in self.perturbations:
            perturbation(spec)
        if self.kind == "surface":
            SurfaceCase(
                search=self.search, stiffness_grid=self.stiffness_grid, damping_grid=self.damping_grid
            )

    def cases(self) -> list[Case]:
        """Every crossing of the grid (spans, then speeds, dampings, classes, SNRs, seeds)."""
        return [
            Case(
                span=span,
                speed=float(speed),
                damping=float(xi),
                road_class=rc,
                seed=int(seed),
                snr=float(snr),
                initial_conditions=self.initial_conditions,
                refinement=self.refinement,
                vehicle=self.vehicle,
                pothole=self.pothole,
                integrator=self.integrator,
            )
            for span, speed, xi, rc, snr, seed in itertools.product(
                self.spans, self.speeds, self.dampings, self.road_classes, self.snrs, self.seeds
            )
        ]

    def jobs(self) -> list[Job]:
        """The runs of the study's grid, as its kind makes them (:mod:`~vbi_core.studies.kinds`)."""
        return STUDY_KINDS[self.kind].jobs(self)

    def reduced(self) -> Study:
        """The same study on a small grid (first span, fastest speed, two damping ratios,
        a 3 × 3 surface around the truth): for tests."""
        xi = self.dampings
        return dataclasses.replace(
            self,
            spans=self.spans[:1],
            speeds=(max(self.speeds),),
            dampings=(xi[0],) if len(xi) == 1 else (xi[0], xi[-1]),
            seeds=self.seeds[:1],
            stiffness_grid=(0.95, 1.0, 1.05),
            damping_grid=(0.02, 0.03, 0.04),
            perturbations=("none", "k1+5", "entrance+1")
            if self.kind == "model_error"
            else self.perturbations,
            # their full runs: the cheap ones (the -fine twin of a vehicle-form study: the same runs)
            refinement=1 if self.kind in ("monitoring", "vehicle_form") else self.refinement,
        )


def _paper_studies() -> dict[str, Study]:
    base = [
        Study(
            "fig4-9",
            "One crossing step by step: 15 m, 10 m/s, ξ = 3 %, class A",
            kind="traces",
            figure="Figs. 4-9",
            spans=("15m",),
            speeds=(10.0,),
        ),
        Study("fig10", "Class A, ξ = 3 %, 21 speeds", figure="Fig. 10"),
        Study(
            "fig11", "ξ = 1 … 5 % (step 0.5 %), 21 speeds, class A", figure="Fig. 11", dampings=FIG11_DAMPINGS
        ),
        Study("fig12", "Class C, ξ = 3 %, 21 speeds", figure="Fig. 12", road_classes=("C",)),
        Study("fig13", "Class A, SNR 20, 100 Hz low-pass", figure="Fig. 13", snrs=(20.0,)),
        Study(
            "fig14",
            "Assumed initial conditions (2 mm bounce, rest zero)",
            figure="Fig. 14",
            initial_conditions="assumed",
        ),
        Study(
            "fig15-17",
            "Damping × bridge stiffness EJ, each span, 20 m/s",
            kind="surface",
            figure="Figs. 15-17",
            speeds=(20.0,),
        ),
        Study(
            "fig18",
            "Damping × front suspension stiffness K1, 15 m, 20 m/s",
            kind="surface",
            figure="Fig. 18",
            spans=("15m",),
            speeds=(20.0,),
            search="suspension",
        ),
        Study(
            "fig19",
            "Frequency-matched vehicle + pothole: damping × EJ, 15 m, 20 m/s",
            kind="surface",
            figure="Fig. 19",
            spans=("15m",),
            speeds=(20.0,),
            vehicle="frequency_matched",
            pothole=True,
        ),
    ]
    base.append(
        Study(
            "model-error",
            "Model errors (K, C, masses, EJ, odometry, entrance, timing, braking), before and after "
            "the approach-road calibration; 3 spans × 10/20/30 m/s",
            kind="model_error",
            speeds=(10.0, 20.0, 30.0),
        )
    )
    out: dict[str, Study] = {}
    for s in base:
        out[s.name] = s
        if s.kind != "traces" and s.name != "fig11":
            fine = dataclasses.replace(
                s, name=f"{s.name}-fine", title=f"{s.title}; data from 2× elements, Δt/2", refinement=2
            )
            out[fine.name] = fine
        if s.name == "fig10":
            nm = dataclasses.replace(
                s,
                name="fig10-newmark",
                title=f"{s.title}; data from Newmark (average acceleration), 2× elements, Δt/2",
                refinement=2,
                integrator="newmark",
            )
            out[nm.name] = nm
    # issue 12: the noise-aware estimator's studies (honest data already: 2x elements, dt/2)
    out["noise"] = Study(
        "noise",
        "SNR 5 … 100, class A, ξ = 3 %, 5 speeds, 2 roads: error and coverage of the 90 % interval",
        kind="noise",
        speeds=(10.0, 15.0, 20.0, 25.0, 30.0),
        snrs=(5.0, 10.0, 20.0, 50.0, 100.0),
        seeds=(1, 2),
        refinement=2,
    )
    out["fusion"] = Study(
        "fusion",
        "N = 1, 2, 5, 10, 20 crossings at mixed speeds fused, class A, SNR 20, 2 roads",
        kind="fusion",
        snrs=(20.0,),
        seeds=(1, 2),
        refinement=2,
    )
    # issue 24: the vehicle model's form (axle masses, sensor placement) against the identifier's
    for name, refinement, note in (
        ("vehicle-form", 1, ""),
        ("vehicle-form-fine", 2, "; data from 2× elements, Δt/2"),
    ):
        out[name] = Study(
            name,
            "Vehicle form: a truck with axle masses (sensors on the axles or on the body) and its 2-DOF "
            f"form, each identified with the 2-DOF and the 4-DOF model, noise-free{note}",
            kind="vehicle_form",
            speeds=(10.0, 15.0, 20.0, 25.0, 30.0),
            refinement=refinement,
        )
    # issue 26: change detection over 200 crossings by three vehicles (its own bridge and fleet)
    out["monitoring"] = Study(
        "monitoring",
        "200 crossings of a 22 m bridge by three vehicles at SNR 20, ξ 2.4 % rising 30 % from crossing "
        "100, and the no-change twin: detection delay and false alarms",
        kind="monitoring",
        refinement=2,
        dampings=(0.024,),
        snrs=(20.0,),
        seeds=tuple(range(1, 11)),
    )
    return out


#: The paper's studies by name, in the order ``vbi study all`` runs them.
PAPER_STUDIES: dict[str, Study] = _paper_studies()


_LIST_FIELDS = (
    "spans",
    "speeds",
    "dampings",
    "road_classes",
    "snrs",
    "seeds",
    "stiffness_grid",
    "damping_grid",
    "perturbations",
)


def _range_or_list(key: str, value: Any) -> tuple[Any, ...]:
    if isinstance(value, dict):
        missing = {"start", "stop", "step"} - set(value)
        if missing or set(value) - {"start", "stop", "step"}:
            raise ConfigError(f"{key}: a range is {{start, stop, step}} (got keys {sorted(value)})")
        try:
            start, stop, step = (float(value[k]) for k in ("start", "stop", "step"))
        except (TypeError, ValueError) as err:
            raise ConfigError(f"{key}: start, stop and step must be numbers (got {value!r})") from err
        if step <= 0 or stop < start:
            raise ConfigError(f"{key}: need step > 0 and stop ≥ start (got {value!r})")
        n = int(np.floor((stop - start) / step + 1e-9)) + 1
        return tuple(float(np.round(start + i * step, 10)) for i in range(n))
    if isinstance(value, str | int | float):
        return (value,)
    if isinstance(value, list):
        return tuple(value)
    raise ConfigError(f"{key} must be a list, a scalar or {{start, stop, step}} (got {type(value).__name__})")


def load_study(path: str | Path) -> Study:
    """Read a user study from a YAML file (top-level key ``study``; see the module docstring)."""
    p = Path(path)
    doc = read_yaml(p, "study file")
    if not isinstance(doc, dict) or not isinstance(doc.get("study"), dict):
        raise ConfigError(f"study file {p} must have a mapping under the top-level key 'study'")
    raw: dict[str, Any] = dict(doc["study"])
    allowed = [f.name for f in dataclasses.fields(Study)]
    unknown = sorted(set(raw) - set(allowed))
    if unknown:
        raise ConfigError(f"unknown key(s) in {p}: {', '.join(unknown)}; allowed: {', '.join(allowed)}")
    if "name" not in raw:
        raise ConfigError(f"study file {p} needs a 'name'")
    kwargs: dict[str, Any] = {}
    for key, value in raw.items():
        if key in _LIST_FIELDS:
            vals = _range_or_list(key, value)
            if key in ("speeds", "dampings", "snrs", "stiffness_grid", "damping_grid"):
                vals = tuple(_number(key, v) for v in vals)
            elif key == "seeds":
                vals = tuple(int(v) if isinstance(v, float) and v.is_integer() else v for v in vals)
            elif key == "spans":
                vals = tuple(str(v) if isinstance(v, str) else f"{v:g}m" for v in vals)
            kwargs[key] = vals
        else:
            kwargs[key] = value
    if kwargs.get("name") in PAPER_STUDIES:
        raise ConfigError(f"study name {kwargs['name']!r} is taken by a paper study; choose another")
    try:
        return Study(**kwargs)
    except TypeError as err:
        raise ConfigError(f"study file {p}: {err}") from err


def _number(key: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ConfigError(f"{key} must hold numbers (got {v!r})")
    return float(v)


def select(names: Sequence[str]) -> list[Study]:
    """Studies for ``vbi study`` arguments: paper names, ``all`` or YAML paths."""
    out: list[Study] = []
    for n in names:
        if n == "all":
            out.extend(PAPER_STUDIES.values())
        elif n in PAPER_STUDIES:
            out.append(PAPER_STUDIES[n])
        elif n.endswith((".yaml", ".yml")):
            out.append(load_study(n))
        else:
            raise ConfigError(
                f"unknown study {n!r}; choose 'all', one of {', '.join(PAPER_STUDIES)}, or a .yaml file"
            )
    return out

"""The configuration every node, the CLI and the tests share: scenario plus pipeline options."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config.catalog import BridgeCatalog, load_catalog
from ..config.files import default_config_path, flatten_parameters, load_parameters
from ..config.scenario import Scenario
from ..errors import ConfigError
from ..identification.calibration.chain import (
    CALIBRATION_SIGNIFICANCE,
    MISMATCH_THRESHOLD,
    CalibrationOptions,
)
from ..identification.calibration.odometry import ODOMETRY_KNOT_SPACING
from ..identification.options import DEFAULT_OBJECTIVE, IdentificationOptions, LikelihoodOptions
from ..io.assembler import CrossingAssembler
from ..io.gnss import GnssLocator
from ..io.messages import TOPICS, topic_name
from ..io.route import Assembler, RouteAssembler
from ..models.bridge import Bridge
from ..parameters import check

__all__ = ["PIPELINE_KEYS", "PipelineConfig", "file_parameters"]

#: What the analysed record keeps before the entrance beyond the vehicle's settling time [s]
#: (:attr:`PipelineConfig.analysed_pre_roll`).
SETTLING_LEAD = 0.1
#: Keys of the shared parameter file that configure the nodes, not the :class:`Scenario`.
PIPELINE_KEYS = (
    "namespace",
    "pre_roll",
    "lowpass",
    "objective",
    "ok_width",
    "mismatch_threshold",
    "load_uncertainty",
    "crossings",
    "real_time_factor",
    "storage",
    "seed_step",
    "record_approach",
    "calibrate",
    "calibration_fixed",
    "calibration_approach",
    "calibration_significance",
    "odometry_knot_spacing",
    "bridge_catalog",
    "gnss_radius",
)


def file_parameters(path: str | Path) -> dict[str, Any]:
    """A parameter file's flattened parameters (:func:`~vbi_core.config.files.load_parameters`),
    a relative ``bridge_catalog`` taken relative to the file's directory (the CLI and the nodes
    alike)."""
    params = load_parameters(path)
    cat = params.get("bridge_catalog")
    if isinstance(cat, str) and cat and not Path(cat).is_absolute():
        params["bridge_catalog"] = str(Path(path).parent / cat)
    return params


@dataclass(frozen=True)
class PipelineConfig:
    """Everything the nodes share: the scenario (models and simulated drive) and pipeline options.

    Parameters
    ----------
    scenario : Scenario
    namespace : str
        Topic namespace (``/vbi``).
    pre_roll : float
        Seconds of data analysed before the front axle enters [s].
    lowpass : float
        Low-pass of the accelerations before identification [Hz]; 0 disables it.
    objective : str
        Step-6 objective (:data:`~vbi_core.identification.objectives.OBJECTIVES`).
    ok_width : float
        Largest relative width of the 90 % interval of an ``ok`` estimate [-].
    mismatch_threshold : float
        ``misfit_ratio`` above which the calibrated estimate is ``model_mismatch`` [-].
    load_uncertainty : float
        Relative standard uncertainty of each configured axle load [-], carried into the
        intervals (:mod:`~vbi_core.identification.load_share`); 0: the loads are exact.
    crossings : int
        Crossings the simulator drives.
    real_time_factor : float
        Simulator pace: 1 = real time, 2 = twice as fast, 0 = as fast as possible.
    storage : {"mcap", "sqlite3"}
        Bag storage plugin.
    seed_step : int
        Road and noise seeds advance by this much per crossing.
    record_approach : float
        Road kept before the entrance for the approach-road calibration [m] (default 45: the
        calibration's 40 m plus the 3 m position margin and the suspension's settling; with less,
        the calibration falls back to the configured vehicle).
    calibrate : bool
        Calibrate the vehicle on the approach road and locate the bridge (issue 11).
    calibration_fixed : str
        Comma-separated names held at their configured values (``k1, k2, c1, c2, inertia,
        distance_factor, position``).
    calibration_approach : float
        Longest approach road the calibration compares [m].
    calibration_significance : float
        Level of the test that the approach road rejects the configured vehicle, below which the
        calibrated one is used (:class:`~vbi_core.identification.CalibrationOptions`).
    odometry_knot_spacing : float
        Knot spacing of the penalised cubic B-spline ``x(t)`` fitted to the odometry [s]
        (issue 14: centimetre noise otherwise biases the estimate), by the assembler to the
        odometry messages and by the identification to a record's positions; 0: off.
    bridge_catalog : str
        A bridge catalog file (:mod:`~vbi_core.config.catalog`, issue 26): every catalogued
        bridge a drive crosses is cut (at its ``entrance``) and identified with its own model;
        empty: the scenario's one bridge at ``approach``.
    gnss_radius : float
        > 0: the catalogued bridges with ``latitude``/``longitude`` are found by position from
        ``gps/fix`` (:mod:`~vbi_core.io.gnss`), passing within this distance of the entrance [m]
        across the track, so that a drive may start anywhere; 0: by ``entrance`` only.
    """

    scenario: Scenario = field(default_factory=Scenario)
    namespace: str = "/vbi"
    pre_roll: float = 0.25
    lowpass: float = 100.0
    objective: str = DEFAULT_OBJECTIVE
    ok_width: float = 0.25
    mismatch_threshold: float = MISMATCH_THRESHOLD
    load_uncertainty: float = 0.0
    crossings: int = 1
    real_time_factor: float = 1.0
    storage: str = "mcap"
    seed_step: int = 1
    record_approach: float = 45.0
    calibrate: bool = True
    calibration_fixed: str = ""
    calibration_approach: float = 40.0
    calibration_significance: float = CALIBRATION_SIGNIFICANCE
    odometry_knot_spacing: float = ODOMETRY_KNOT_SPACING
    bridge_catalog: str = ""
    gnss_radius: float = 0.0

    def __post_init__(self) -> None:
        check("namespace", self.namespace)
        if not self.namespace.startswith("/"):
            raise ConfigError(f"namespace must start with '/' (got {self.namespace!r})")
        for name in PIPELINE_KEYS[1:]:
            check(name, getattr(self, name))
        self.calibration_options()  # the fixed names are checked
        cat = self.catalog()  # a catalog that cannot be read fails here, at start-up
        unplaced = [b.id for b in cat or () if math.isnan(b.entrance) and self.gnss_radius <= 0.0]
        if unplaced:
            raise ConfigError(
                f"bridge catalog: {', '.join(unplaced)} ha{'s' if len(unplaced) == 1 else 've'} no entrance; "
                "give one, or set gnss_radius > 0 to find it by position from gps/fix"
            )

    @property
    def bridge_start(self) -> float:
        """Road distance of the entrance support in the odometry frame [m]."""
        return self.scenario.approach

    @property
    def default_bridge_id(self) -> str:
        """The name of the configured bridge without a catalog, e.g. ``bridge_15m``."""
        return f"bridge_{self.scenario.bridge.span:g}m"

    def catalog(self) -> BridgeCatalog | None:
        """The bridge catalog (``None`` without one)."""
        return load_catalog(self.bridge_catalog) if self.bridge_catalog else None

    def bridge_for(self, bridge_id: str) -> Bridge:
        """The model of bridge ``bridge_id`` (the catalog's); the scenario's when there is no
        catalog or the id is empty."""
        cat = self.catalog()
        if cat is None or not bridge_id:
            return self.scenario.bridge
        return cat[bridge_id].bridge

    def bridge_name(self, bridge_id: str) -> str:
        """The id reported for a crossing: its catalog id, else :attr:`default_bridge_id`."""
        return bridge_id or self.default_bridge_id

    def topic(self, name: str) -> str:
        """Full topic name, e.g. ``/vbi/axle_front/imu``."""
        return topic_name(self.namespace, name)

    def topics(self) -> dict[str, str]:
        """Full topic name → type of every pipeline topic."""
        return {self.topic(k): v for k, v in TOPICS.items()}

    def scenario_for(self, crossing: int) -> Scenario:
        """The drive of crossing number ``crossing`` (seeds advanced by ``seed_step``)."""
        sc = self.scenario
        step = crossing * self.seed_step
        road = dataclasses.replace(sc.road, seed=sc.road.seed + step)
        return sc.replace(road=road, noise_seed=sc.noise_seed + step)

    def identification_options(self) -> IdentificationOptions:
        return IdentificationOptions(
            lowpass=self.lowpass,
            gravity=self.scenario.gravity,
            objective=self.objective,
            ok_width=self.ok_width,
            likelihood=LikelihoodOptions(load_uncertainty=self.load_uncertainty),
        )

    def calibration_options(self) -> CalibrationOptions:
        """The approach-road calibration's options (:func:`~vbi_core.identification.identify_calibrated`)."""
        fixed = tuple(n.strip() for n in self.calibration_fixed.split(",") if n.strip())
        return CalibrationOptions(
            calibrate=self.calibrate,
            fixed=fixed,
            approach_length=self.calibration_approach,
            min_approach_length=min(30.0, self.calibration_approach),
            odometry_knot_spacing=self.odometry_knot_spacing,
            mismatch_threshold=self.mismatch_threshold,
            significance=self.calibration_significance,
        )

    def assembler(self) -> CrossingAssembler:
        """The configured bridge's :class:`CrossingAssembler` (at ``approach``; no catalog)."""
        return self._assembler(self.bridge_start, self.scenario.bridge.span)

    def route_assembler(self) -> Assembler:
        """What cuts the crossings of a drive: :meth:`assembler`, or with a catalog a
        :class:`~vbi_core.io.route.RouteAssembler` of every catalogued bridge."""
        cat = self.catalog()
        if cat is None:
            return self.assembler()
        by_gnss = [b for b in cat if self.gnss_radius > 0.0 and math.isfinite(b.latitude + b.longitude)]
        locator = GnssLocator(by_gnss, radius=self.gnss_radius) if by_gnss else None
        return RouteAssembler(
            {b.id: self._assembler(math.inf if b in by_gnss else b.entrance, b.bridge.span) for b in cat},
            locator=locator,
        )

    def _assembler(self, bridge_start: float, span: float) -> CrossingAssembler:
        sc = self.scenario
        return CrossingAssembler(
            bridge_start=bridge_start,
            span=span,
            wheelbase=sc.vehicle.wheelbase,
            sampling_rate=sc.sampling_rate,
            gravity=sc.gravity,
            pre_roll=self.analysed_pre_roll,
            approach=self.record_approach if self.calibrate else 0.0,
            post=self._post(),
            odometry_knot_spacing=self.odometry_knot_spacing,
        )

    @property
    def analysed_pre_roll(self) -> float:
        """Seconds analysed before the front axle enters [s]: ``pre_roll``, or the vehicle's
        settling time (10 time constants C/K of its suspension, which the wheel ODE needs before
        the bridge) and :data:`SETTLING_LEAD` when that is longer (a body-sensor truck of C/K =
        0.025 s: 0.35 s; before, its uncalibrated crossings were rejected, "the record must start
        at least 5 m before the bridge … it starts at -5 m")."""
        return max(self.pre_roll, self.scenario.vehicle.settling_time + SETTLING_LEAD)

    def _post(self) -> float:
        """Road kept after the rear axle leaves the bridge [m]: the bridge-position search's room
        (:attr:`CalibrationOptions.search_room`, 3.5 m by default), whatever the simulator's
        ``run_out`` (the simulated drive goes on 4 m by default, so its crossing closes on it;
        a drive that ends sooner closes when its data stop or the next drive starts, ``min_post``
        past the bridge, with a narrower search)."""
        if not self.calibrate:
            return 0.5
        return max(0.5, self.calibration_options().search_room)

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> PipelineConfig:
        """From flat (dotted) parameters: pipeline keys plus any :class:`Scenario` key."""
        flat = dict(params)
        own = {k: flat.pop(k) for k in PIPELINE_KEYS if k in flat}
        try:
            return cls(scenario=Scenario.from_dict(flat), **own)
        except TypeError as err:
            raise ConfigError(str(err)) from err

    @classmethod
    def from_file(cls, path: str | Path | None, overrides: Mapping[str, Any] | None = None) -> PipelineConfig:
        """From a ROS 2 parameter file (``None``: the built-in default), then ``overrides``.

        A relative ``bridge_catalog`` in the file is taken relative to the file's directory. The
        built-in default's ``vehicle.*`` keys (its preset) are for its own vehicle model: a file
        or override that chooses another ``vehicle.model`` starts from that model's default
        preset instead."""
        params = load_parameters(default_config_path())
        user: dict[str, Any] = file_parameters(path) if path is not None else {}
        user.update(flatten_parameters(overrides or {}))
        if user.get("vehicle.model", params.get("vehicle.model", "half_car")) != params.get(
            "vehicle.model", "half_car"
        ):
            params = {k: v for k, v in params.items() if not k.startswith("vehicle.")}
        params.update(user)
        return cls.from_params(params)

"""Every configuration parameter once: name, type, unit, allowed range and description.

This table is the one truth read by the validation of every configuration object
(:class:`~vbi_core.config.Scenario`, :class:`~vbi_core.models.Bridge`,
:class:`~vbi_core.models.HalfCar`, :class:`~vbi_core.config.RoadSpec`,
:class:`~vbi_core.pipeline.PipelineConfig`), by the ROS parameter descriptors of the nodes, by
the CLI's help and by the docs (``vbi params`` prints it as a markdown table). Defaults live in
the dataclasses; choices that come from a registry (bridge and vehicle presets, vehicle
models, integrators) are checked by the objects that own the registry.

Examples
--------
>>> from vbi_core.parameters import PARAMETERS, check
>>> PARAMETERS["speed"].unit
'm/s'
>>> check("bridge.damping_ratio", 0.03)
0.03
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ._validate import one_of, positive_int
from .errors import ConfigError

__all__ = ["PARAMETERS", "Parameter", "check", "markdown_table"]

Kind = Literal["float", "int", "str", "bool"]


@dataclass(frozen=True)
class Parameter:
    """One parameter.

    Attributes
    ----------
    name : str
        Dotted key as in the parameter files (``bridge.damping_ratio``).
    description : str
    unit : str
        SI unit ('' for none).
    kind : {"float", "int", "str", "bool"}
    minimum, maximum : float or None
        Allowed range (``None``: unbounded); inclusive unless ``exclusive_minimum`` /
        ``exclusive_maximum``.
    choices : tuple of str, optional
        Allowed values of a string parameter (when fixed here).
    runtime : bool
        May change while a node runs (the others are read at start-up only).
    """

    name: str
    description: str
    unit: str = ""
    kind: Kind = "float"
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    exclusive_maximum: bool = False
    choices: tuple[str, ...] | None = None
    runtime: bool = False

    @property
    def range_text(self) -> str:
        """The allowed values as text: ``(0, 1)``, ``> 0``, ``[0.05, 5]``, ``'mcap', 'sqlite3'``."""
        if self.choices is not None:
            return ", ".join(map(repr, self.choices))
        lo, hi = self.minimum, self.maximum
        if lo is None and hi is None:
            return ""
        if hi is None:
            return f"{'>' if self.exclusive_minimum else '>='} {lo:g}"
        if lo is None:
            return f"{'<' if self.exclusive_maximum else '<='} {hi:g}"
        left = "(" if self.exclusive_minimum else "["
        right = ")" if self.exclusive_maximum else "]"
        return f"{left}{lo:g}, {hi:g}{right}"

    def check(self, value: object) -> object:
        """``value`` converted to the parameter's type, or :class:`ConfigError` naming it.

        Numbers given as strings (YAML ``"0.03"``) are rejected, not converted: a parameter
        file says what it means.
        """
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise ConfigError(f"{self.name} must be true or false (got {value!r})")
            return value
        if self.kind == "str":
            if not isinstance(value, str):
                raise ConfigError(f"{self.name} must be a string (got {value!r})")
            if self.choices is not None:
                one_of(self.name, value, self.choices)
            return value
        if self.kind == "int":
            lo = -(2**63) if self.minimum is None else int(self.minimum)
            hi = None if self.maximum is None else int(self.maximum)
            return positive_int(self.name, value, minimum=lo, maximum=hi)  # type: ignore[arg-type]
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ConfigError(f"{self.name} must be a number (got {value!r})")
        v = float(value)
        if not math.isfinite(v):
            raise ConfigError(f"{self.name} must be finite (got {value!r})")
        lo_bad = self.minimum is not None and (
            v <= self.minimum if self.exclusive_minimum else v < self.minimum
        )
        hi_bad = self.maximum is not None and (
            v >= self.maximum if self.exclusive_maximum else v > self.maximum
        )
        if lo_bad or hi_bad:
            rng = self.range_text
            where = f"be {rng}" if rng[0] in "<>" else f"be in {rng}"
            unit = f" {self.unit}" if self.unit else ""
            raise ConfigError(f"{self.name} must {where}{unit} (got {value!r})")
        return v


def _p(name: str, description: str, unit: str = "", **kw: object) -> Parameter:
    return Parameter(name, description, unit, **kw)  # type: ignore[arg-type]


_TABLE: tuple[Parameter, ...] = (
    # the drive (Scenario)
    _p(
        "speed", "vehicle speed (at the bridge entrance when accelerating)", "m/s", minimum=0.1, maximum=100.0
    ),
    _p(
        "acceleration",
        "constant longitudinal acceleration over the drive (< 0: braking)",
        "m/s^2",
        minimum=-10.0,
        maximum=10.0,
    ),
    _p(
        "approach",
        "front-axle distance before the bridge at the start; the bridge entrance is at odom x = approach",
        "m",
        minimum=3.0,
        maximum=10000.0,
    ),
    _p("run_out", "distance driven after the rear axle leaves the bridge", "m", minimum=0.0, maximum=1000.0),
    _p("sampling_rate", "accelerometer sampling rate", "Hz", minimum=100.0, maximum=100000.0),
    _p("snr", "signal-to-noise ratio of the accelerations (0 = noise-free)", "", minimum=0.0, maximum=1e6),
    _p("noise_seed", "seed of the measurement noise", kind="int", minimum=0, maximum=2**31 - 1),
    _p(
        "gravity", "gravity for the static axle loads and the Imu z offset", "m/s^2", minimum=9.7, maximum=9.9
    ),
    _p("tolerance", "coupling convergence: relative change of w_b", minimum=1e-9, maximum=0.1),
    _p("max_iterations", "coupling iteration limit", kind="int", minimum=1, maximum=10000),
    _p("theta", "Wilson-theta parameter", minimum=1.37, maximum=3.0),
    _p(
        "tyre_footprint",
        "simulated tyre contact length: the road under a wheel averaged over it (0 = point contact)",
        "m",
        minimum=0.0,
        maximum=1.0,
    ),
    _p("integrator", "simulator integrator (a registered one: wilson, newmark)", kind="str"),
    # the bridge
    _p("bridge.preset", "bridge of the paper: 15m, 25m or 35m", kind="str"),
    _p("bridge.span", "span", "m", minimum=1.0, maximum=500.0),
    _p("bridge.youngs_modulus", "modulus of elasticity E", "N/m^2", minimum=1e6, maximum=1e13),
    _p("bridge.second_moment", "second moment of area J", "m^4", minimum=1e-6, maximum=1e4),
    _p("bridge.mass_per_length", "mass per unit length", "kg/m", minimum=1.0, maximum=1e7),
    _p(
        "bridge.damping_ratio",
        "Rayleigh damping ratio in modes 1 and 2 (simulated truth)",
        minimum=0.0,
        maximum=1.0,
        exclusive_minimum=True,
        exclusive_maximum=True,
    ),
    _p("bridge.stiffness_factor", "multiplies EJ", minimum=0.01, maximum=1e4),
    _p("bridge.n_elements", "Hermite beam elements", kind="int", minimum=2, maximum=2000),
    # the vehicle (half-car)
    _p(
        "vehicle.model",
        "vehicle model, a registered one: half_car (2-DOF, paper) or half_car_axles (4-DOF, "
        "axle masses on tyres)",
        kind="str",
    ),
    _p(
        "vehicle.preset",
        "vehicle preset of the model: paper or frequency_matched (half_car); two_axle_truck (half_car_axles)",
        kind="str",
    ),
    _p("vehicle.body_mass", "sprung mass m_s", "kg", minimum=10.0, maximum=1e6),
    _p("vehicle.pitch_inertia", "pitch moment of inertia I_s", "kg m^2", minimum=1.0, maximum=1e8),
    _p("vehicle.d1", "centre of gravity to the front axle", "m", minimum=0.05, maximum=20.0),
    _p("vehicle.d2", "centre of gravity to the rear axle", "m", minimum=0.05, maximum=20.0),
    _p(
        "vehicle.k1",
        "front axle stiffness: tyre and suspension in series (half_car), the suspension alone "
        "(half_car_axles)",
        "N/m",
        minimum=1e3,
        maximum=1e9,
    ),
    _p("vehicle.k2", "rear axle stiffness (as vehicle.k1)", "N/m", minimum=1e3, maximum=1e9),
    _p("vehicle.c1", "front suspension damping", "N s/m", minimum=1.0, maximum=1e8),
    _p("vehicle.c2", "rear suspension damping", "N s/m", minimum=1.0, maximum=1e8),
    _p("vehicle.axle_mass1", "front unsprung mass (half_car_axles)", "kg", minimum=1.0, maximum=1e5),
    _p("vehicle.axle_mass2", "rear unsprung mass (half_car_axles)", "kg", minimum=1.0, maximum=1e5),
    _p("vehicle.kt1", "front tyre stiffness (half_car_axles)", "N/m", minimum=1e4, maximum=1e10),
    _p("vehicle.kt2", "rear tyre stiffness (half_car_axles)", "N/m", minimum=1e4, maximum=1e10),
    _p("vehicle.ct1", "front tyre damping (half_car_axles)", "N s/m", minimum=0.0, maximum=1e7),
    _p("vehicle.ct2", "rear tyre damping (half_car_axles)", "N s/m", minimum=0.0, maximum=1e7),
    _p(
        "vehicle.sensors",
        "where the two accelerometers are (half_car_axles): on the unsprung masses or on the "
        "body above the axles",
        kind="str",
        choices=("axle", "body"),
    ),
    _p(
        "vehicle.front_axle_load",
        "weighed static load on the front axle; with the rear one it sets body_mass, "
        "d1 and d2 (0 = not given)",
        "N",
        minimum=0.0,
        maximum=1e7,
    ),
    _p(
        "vehicle.rear_axle_load",
        "weighed static load on the rear axle (0 = not given)",
        "N",
        minimum=0.0,
        maximum=1e7,
    ),
    _p(
        "vehicle.wheelbase",
        "axle spacing d1 + d2 with the axle loads (0 = the preset's)",
        "m",
        minimum=0.0,
        maximum=40.0,
    ),
    # the road
    _p("road.kind", "road profile", kind="str", choices=("iso8608", "smooth", "file")),
    _p("road.road_class", "ISO 8608 road class, A-H", kind="str"),
    _p("road.seed", "road profile seed", kind="int", minimum=0, maximum=2**31 - 1),
    _p(
        "road.n_min",
        "lowest spatial frequency of the ISO 8608 band",
        "cycle/m",
        minimum=0.0,
        exclusive_minimum=True,
        maximum=100.0,
    ),
    _p(
        "road.n_max",
        "highest spatial frequency of the ISO 8608 band",
        "cycle/m",
        minimum=0.0,
        exclusive_minimum=True,
        maximum=100.0,
    ),
    _p("road.file", "measured profile: distance [m], elevation [m]", kind="str"),
    _p("road.pothole", "the paper's pothole before the bridge", kind="bool"),
    _p(
        "road.pothole_end",
        "road distance at which the pothole ends (0 = bridge entrance)",
        "m",
        minimum=-10000.0,
        maximum=10000.0,
    ),
    _p("road.footprint", "tyre footprint moving average (0 = off)", "m", minimum=0.0, maximum=2.0),
    _p("road.dx", "profile grid spacing", "m", minimum=1e-4, maximum=1.0),
    # the pipeline (PipelineConfig)
    _p("config_file", "ROS 2 parameter file with the scenario (empty: built-in default)", kind="str"),
    _p("namespace", "topic namespace", kind="str"),
    _p("pre_roll", "seconds analysed before the front axle enters", "s", minimum=0.05, maximum=5.0),
    _p(
        "record_approach",
        "road kept before the bridge entrance for the approach-road calibration (0 = pre_roll only)",
        "m",
        minimum=0.0,
        maximum=1000.0,
    ),
    _p(
        "calibrate",
        "calibrate the vehicle on the approach road and locate the bridge",
        kind="bool",
    ),
    _p(
        "calibration_fixed",
        "comma-separated parameters held at their configured values: k1, k2, c1, c2, inertia, "
        "distance_factor, position, bridge_stiffness",
        kind="str",
    ),
    _p(
        "calibration_approach",
        "longest approach road the calibration compares (less than min 30 m available: nominal vehicle)",
        "m",
        minimum=10.0,
        maximum=1000.0,
    ),
    _p(
        "calibration_significance",
        "the calibrated vehicle is used only when the approach road rejects the configured one at "
        "this level (Wald test of the fitted factors, Hotelling T²); 0 = always the calibrated one",
        minimum=0.0,
        maximum=0.5,
    ),
    _p(
        "odometry_knot_spacing",
        "knot spacing of the penalised cubic B-spline x(t) fitted to the odometry before use (its "
        "smoothing chosen by GCV; exact for constant speed and acceleration; 0 = off: linear interpolation)",
        "s",
        minimum=0.0,
        maximum=10.0,
    ),
    _p(
        "lowpass",
        "low-pass of the accelerations before identification (0 = off)",
        "Hz",
        minimum=0.0,
        maximum=4000.0,
        runtime=True,
    ),
    _p(
        "objective",
        "step-6 objective of the identification (a registered one: whittle, r_error)",
        kind="str",
    ),
    _p(
        "ok_width",
        "an estimate is ok only when its 90 % interval is closed and (high - low)/estimate <= this",
        minimum=0.0,
        maximum=10.0,
        exclusive_minimum=True,
        runtime=True,
    ),
    _p(
        "mismatch_threshold",
        "misfit_ratio (bridge mismatch over the approach-road floor) above which the estimate is "
        "model_mismatch",
        minimum=0.0,
        maximum=1000.0,
        exclusive_minimum=True,
        runtime=True,
    ),
    _p(
        "load_uncertainty",
        "relative standard uncertainty of each configured axle load (e.g. 0.02 weighed to ±2 %), "
        "carried into the 90 % intervals; 0 = the loads are exact",
        minimum=0.0,
        maximum=0.5,
    ),
    _p("crossings", "crossings the simulator drives", kind="int", minimum=1, maximum=100000),
    _p(
        "real_time_factor",
        "simulator pace: 1 real time, 0 as fast as possible",
        minimum=0.0,
        maximum=1000.0,
        runtime=True,
    ),
    _p("storage", "bag storage plugin", kind="str", choices=("mcap", "sqlite3")),
    _p("seed_step", "road/noise seed increment per crossing", kind="int", minimum=0, maximum=1000000),
    _p(
        "bridge_catalog",
        "bridge catalog file (YAML or CSV: id, entrance [m], the bridge.* keys; docs/monitoring.md): "
        "every catalogued bridge a drive crosses is cut and identified (empty: the one configured bridge)",
        kind="str",
    ),
    _p(
        "gnss_radius",
        "> 0: catalogued bridges with latitude/longitude are found by position from gps/fix "
        "(sensor_msgs/NavSatFix), passing within this distance of the entrance; 0: by entrance only",
        "m",
        minimum=0.0,
        maximum=1000.0,
    ),
)

#: The table, by name.
PARAMETERS: dict[str, Parameter] = {p.name: p for p in _TABLE}


def check(name: str, value: object) -> object:
    """Validate ``value`` of parameter ``name`` against :data:`PARAMETERS` (see :meth:`Parameter.check`)."""
    return PARAMETERS[name].check(value)


def markdown_table() -> str:
    """The table as markdown (for the docs and ``vbi params``)."""
    rows = ["| parameter | type | unit | allowed | description |", "|---|---|---|---|---|"]
    for p in _TABLE:
        rows.append(f"| `{p.name}` | {p.kind} | {p.unit} | {p.range_text} | {p.description} |")
    return "\n".join(rows) + "\n"

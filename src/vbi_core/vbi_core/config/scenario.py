"""A simulated drive over a bridge: every parameter, validated, and its config-file form.

Configuration files are in the ROS 2 parameter-file format, shared with the nodes::

    /**:
      ros__parameters:
        bridge:
          preset: "15m"          # or span/youngs_modulus/second_moment/mass_per_length
          damping_ratio: 0.03
        vehicle:
          model: "half_car"      # a registered vehicle model (vbi_core.models.vehicle_model)
          preset: "paper"        # or "frequency_matched", plus any HalfCar field
        road:
          kind: "iso8608"        # "smooth", "file"
          road_class: "A"
          seed: 1
        speed: 20.0

Nested mappings and dotted keys (``bridge.damping_ratio``) are equivalent.
"""

from __future__ import annotations

import dataclasses
import os
import resource
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._validate import (
    one_of,
)
from ..dynamics import INTEGRATORS, WILSON_THETA
from ..errors import ConfigError
from ..models.bridge import BRIDGE_PRESETS, Bridge
from ..models.vehicle import STANDARD_GRAVITY, HalfCar
from ..models.vehicle_model import VEHICLE_MODELS, VehicleModel
from ..parameters import check
from .files import flatten_parameters, load_parameters
from .road_spec import ROAD_KINDS, RoadSpec

__all__ = ["ROAD_KINDS", "RoadSpec", "Scenario"]


@dataclass(frozen=True)
class Scenario:
    """One drive of the half-car over the bridge.

    The front axle starts ``approach`` metres before the bridge entrance (road distance 0) at
    static equilibrium and constant ``speed``; the record ends ``run_out`` metres after the rear
    axle leaves the bridge.

    Parameters
    ----------
    bridge : Bridge
    vehicle : HalfCar
    road : RoadSpec
    speed : float
        Vehicle speed [m/s]; with ``acceleration`` the speed at the bridge entrance (road
        distance 0).
    acceleration : float
        Constant longitudinal acceleration over the whole drive [m/s²] (negative: braking), so
        that ``v(x)² = speed² + 2 acceleration x``; 0 is the paper's constant speed.
    approach : float
        Front-axle distance before the bridge at the start [m] (≥ the wheelbase).
    run_out : float
        Distance driven after the rear axle leaves the bridge [m]; default 4 m, more than the
        3.5 m the identifier keeps after the bridge for the bridge-position search of ±3 m
        (:attr:`~vbi_core.identification.CalibrationOptions.search_room`), so that a simulated
        crossing closes with that room.
    sampling_rate : float
        Integration and sampling rate [Hz].
    snr : float
        Signal-to-noise ratio of the measured accelerations; 0 for noise-free.
    noise_seed : int
        Seed of the measurement noise.
    gravity : float
        ``g`` [m/s²] for the static axle loads.
    tolerance : float
        Coupling convergence criterion: relative change of ``w_b,i`` between iterations.
    max_iterations : int
        Iteration limit of the coupling.
    theta : float
        Wilson-θ parameter.
    integrator : {"wilson", "newmark"}
        Time integrator of vehicle and beam: Wilson-θ (the paper's) or Newmark's average
        acceleration (data for the honest checks of an identifier that uses Wilson-θ).
    tyre_footprint : float
        Length of the tyres' contact patch [m]: the simulated road under each wheel is the
        profile averaged over it (as VBI-2D does; 0: a point contact). The identification needs
        no such option: both wheels see the same averaged road, which the front/rear comparison
        cancels (``docs/vehicle_axles.md``, measured).
    """

    bridge: Bridge = field(default_factory=Bridge)
    vehicle: VehicleModel = field(default_factory=HalfCar)
    road: RoadSpec = field(default_factory=RoadSpec)
    speed: float = 20.0
    acceleration: float = 0.0
    approach: float = 100.0
    run_out: float = 4.0
    sampling_rate: float = 8192.0
    snr: float = 0.0
    noise_seed: int = 0
    gravity: float = STANDARD_GRAVITY
    tolerance: float = 1e-4
    max_iterations: int = 50
    theta: float = WILSON_THETA
    integrator: str = "wilson"
    tyre_footprint: float = 0.0

    def __post_init__(self) -> None:
        one_of("integrator", check("integrator", self.integrator), tuple(INTEGRATORS))  # type: ignore[arg-type]
        check("speed", self.speed)
        check("acceleration", self.acceleration)
        check("approach", self.approach)
        wb = self.vehicle.wheelbase
        if not self.approach >= wb:
            raise ConfigError(
                f"approach must be >= the wheelbase {wb:g} m so both axles start on the road "
                f"(got {self.approach!r})"
            )
        for name in ("run_out", "sampling_rate", "snr", "noise_seed", "gravity", "tolerance"):
            check(name, getattr(self, name))
        check("max_iterations", self.max_iterations)
        check("theta", self.theta)
        check("tyre_footprint", self.tyre_footprint)

    def check_drive(self) -> None:
        """Raise :class:`ConfigError` when the drive cannot be simulated: the acceleration would
        change the speed by more than half over the drive, or ``sampling_rate`` is below
        :attr:`minimum_sampling_rate`. Only a simulation asks (:meth:`check_simulation_size`):
        identifying a recorded drive reads the speed from its odometry, and a drive accelerating
        from 5 to 12 m/s over its approach road, or a 1 kHz accelerometer, is valid data
        (a hostile tester's bags, session 36)."""
        if self.acceleration != 0.0:
            ends = (self.speed_at(-self.approach), self.speed_at(self.end_distance))
            lowest = 0.0 if any(np.isnan(ends)) else min(ends)  # NaN: the vehicle stops (min skips it)
            if not lowest >= 0.5 * self.speed:
                raise ConfigError(
                    f"acceleration {self.acceleration:g} m/s^2 changes the speed too much over the drive: "
                    f"{self.speed:g} m/s at the bridge, {lowest:.3g} m/s at one end (at least half the "
                    "bridge speed is allowed; shorten approach/run_out or lower the acceleration)"
                )
            check("speed", self.max_speed)
        f_min = self.minimum_sampling_rate
        if self.sampling_rate < f_min:
            raise ConfigError(
                f"sampling_rate must be >= {f_min:g} Hz, 10x the highest frequency in the "
                f"simulation (road {self.speed * self.road.n_max:g} Hz, bridge mode 2 "
                f"{self.bridge.analytical_frequency(2):g} Hz) (got {self.sampling_rate!r})"
            )

    @property
    def minimum_sampling_rate(self) -> float:
        """10 × the highest frequency content: road ``v_max n_max`` and bridge mode 2 [Hz]."""
        return 10.0 * max(self.max_speed * self.road.n_max, self.bridge.analytical_frequency(2))

    @property
    def end_distance(self) -> float:
        """Road distance of the front axle at the end of the drive [m]."""
        return self.bridge.span + self.vehicle.wheelbase + self.run_out

    def speed_at(self, x: float) -> float:
        """Speed at road distance ``x`` [m/s] (``v² = speed² + 2 a x``; NaN where it stops)."""
        v2 = self.speed**2 + 2.0 * self.acceleration * x
        return float(np.sqrt(v2)) if v2 > 0.0 else float("nan")

    @property
    def max_speed(self) -> float:
        """Highest speed of the drive [m/s]."""
        return max(self.speed_at(-self.approach), self.speed_at(self.end_distance))

    @property
    def simulation_bytes(self) -> float:
        """Memory a simulation of this drive needs, estimated [bytes]: about 45 bytes per beam
        degree of freedom and sample plus 0.5 kB per sample (measured peak, tracemalloc)."""
        n_dof = 2 * (self.bridge.n_elements + 1)
        return self.duration * self.sampling_rate * (512.0 + 64.0 * n_dof)

    def check_simulation_size(self, limit: float | None = None) -> None:
        """Refuse, before allocating, a drive that cannot be simulated (:meth:`check_drive`) or
        whose simulation would not fit in memory.

        ``limit`` [bytes] defaults to half the physical memory (4 GB if unknown), or 80 % of the
        process's address-space limit (``ulimit -v``) when that is lower.

        Raises
        ------
        ConfigError
            With the estimate and what to change.
        """
        self.check_drive()
        if limit is None:
            try:
                limit = 0.5 * os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
            except (OSError, ValueError, AttributeError):  # pragma: no cover - not Linux
                limit = 4e9
            soft = resource.getrlimit(resource.RLIMIT_AS)[0]
            if soft != resource.RLIM_INFINITY:
                limit = min(limit, 0.8 * soft)
        need = self.simulation_bytes
        if need > limit:
            n = self.duration * self.sampling_rate
            raise ConfigError(
                f"the simulation needs about {need / 1e9:.3g} GB ({n:.3g} samples: {self.duration:.4g} s "
                f"at {self.sampling_rate:g} Hz, {2 * (self.bridge.n_elements + 1)} beam DOF), more than "
                f"the {limit / 1e9:.3g} GB allowed: shorten approach or run_out, raise speed or lower "
                "sampling_rate"
            )

    @property
    def duration(self) -> float:
        """Simulated time [s]."""
        if self.acceleration == 0.0:
            return (self.approach + self.end_distance) / self.speed
        return (self.speed_at(self.end_distance) - self.speed_at(-self.approach)) / self.acceleration

    def replace(self, **changes: Any) -> Scenario:
        """A copy with top-level fields changed."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Nested plain-data form (round-trips through :meth:`from_dict`)."""
        out = dataclasses.asdict(self)
        out["vehicle"] = {"model": vehicle_model_name(self.vehicle), **out["vehicle"]}
        return out

    @classmethod
    def from_dict(cls, params: Mapping[str, Any]) -> Scenario:
        """Build from nested or dotted parameters; unknown keys are rejected by name.

        ``bridge.preset`` (``"15m"``, ``"25m"``, ``"35m"``) and ``vehicle.preset`` (``"paper"``,
        ``"frequency_matched"``) set the defaults that the other keys of the group override.
        """
        flat = flatten_parameters(params)
        groups: dict[str, dict[str, Any]] = {"bridge": {}, "vehicle": {}, "road": {}, "": {}}
        for key, val in flat.items():
            head, _, tail = key.partition(".")
            if tail and head in groups:
                groups[head][tail] = val
            elif not tail:
                groups[""][key] = val
            else:
                raise ConfigError(f"unknown parameter {key!r}")
        bridge = _build(Bridge, "bridge", groups["bridge"], presets=BRIDGE_PRESETS, default="15m")
        vehicle = _build_vehicle(groups["vehicle"], gravity=groups[""].get("gravity", STANDARD_GRAVITY))
        road = _build(RoadSpec, "road", groups["road"])
        top = groups[""]
        allowed = {f.name for f in dataclasses.fields(cls)} - {"bridge", "vehicle", "road"}
        unknown = sorted(set(top) - allowed)
        if unknown:
            raise ConfigError(
                f"unknown parameter(s) {', '.join(map(repr, unknown))}; allowed: "
                f"bridge.*, vehicle.*, road.*, {', '.join(sorted(allowed))}"
            )
        try:
            return cls(bridge=bridge, vehicle=vehicle, road=road, **top)
        except TypeError as err:
            raise ConfigError(str(err)) from err

    @classmethod
    def from_file(cls, path: str | Path, *, overrides: Mapping[str, Any] | None = None) -> Scenario:
        """Load a ROS 2 parameter file (see module docstring), then apply ``overrides``."""
        params = load_parameters(path)
        if overrides:
            params.update(flatten_parameters(overrides))
        return cls.from_dict(params)


def vehicle_model_name(vehicle: VehicleModel) -> str:
    """The registered name of a vehicle's model class (``half_car`` for :class:`HalfCar`)."""
    for name, entry in VEHICLE_MODELS.items():
        if type(vehicle) is entry.cls:
            return name
    raise ConfigError(f"vehicle model {type(vehicle).__name__} is not registered (register_vehicle_model)")


def _build_vehicle(values: dict[str, Any], *, gravity: float) -> VehicleModel:
    """``vehicle.model`` (registry name) and ``vehicle.preset`` give the base, the rest override;
    weighed axle loads (``vehicle.front_axle_load``, ``vehicle.rear_axle_load``, optional
    ``vehicle.wheelbase``) set the half-car's body mass and centre of gravity."""
    values = dict(values)
    loads = [check(f"vehicle.{k}", values.pop(k, 0.0)) for k in ("front_axle_load", "rear_axle_load")]
    wheelbase = check("vehicle.wheelbase", values.pop("wheelbase", 0.0))
    model = values.pop("model", "half_car")
    if model not in VEHICLE_MODELS:
        raise ConfigError(
            f"vehicle.model must be one of {', '.join(map(repr, VEHICLE_MODELS))} (got {model!r})"
        )
    entry = VEHICLE_MODELS[model]
    takes_loads = getattr(entry.cls, "from_axle_loads", None) is not None
    vehicle = _build(
        entry.cls,
        "vehicle",
        values,
        presets=entry.presets,
        default=entry.default_preset,
        handled=frozenset(
            {"model"} | ({"front_axle_load", "rear_axle_load", "wheelbase"} if takes_loads else set())
        ),
        what=f" for vehicle.model {model!r} (models: {', '.join(map(repr, VEHICLE_MODELS))})",
    )
    if not any(loads) and not wheelbase:
        return vehicle
    from_loads = getattr(entry.cls, "from_axle_loads", None)
    if from_loads is None or not all(loads):
        raise ConfigError(
            "vehicle.front_axle_load and vehicle.rear_axle_load go together (both > 0 N), with a "
            f"model that takes them (got {loads[0]:g} N and {loads[1]:g} N, model {model!r})"
        )
    given = sorted({"body_mass", "d1", "d2"} & set(values))
    if given:
        raise ConfigError(
            f"vehicle.{', vehicle.'.join(given)} and the axle loads both set the body mass and centre of "
            "gravity: give one or the other"
        )
    others = {f.name: getattr(vehicle, f.name) for f in dataclasses.fields(vehicle)}
    for k in ("body_mass", "d1", "d2"):
        others.pop(k)
    try:
        built: VehicleModel = from_loads(
            float(loads[0]),  # type: ignore[arg-type]
            float(loads[1]),  # type: ignore[arg-type]
            wheelbase=float(wheelbase) or vehicle.wheelbase,  # type: ignore[arg-type]
            gravity=float(gravity),
            **others,
        )
    except ConfigError as err:
        raise ConfigError(f"vehicle axle loads: {err}") from err
    return built


def _build(
    kind: type[Any],
    group: str,
    values: dict[str, Any],
    *,
    presets: Mapping[str, Any] | None = None,
    default: str | None = None,
    handled: frozenset[str] = frozenset(),
    what: str = "",
) -> Any:
    """``kind`` from a preset and ``values``; ``handled``: the group's keys the caller took out
    (named among the allowed ones), ``what``: said after the unknown keys (e.g. the model)."""
    values = dict(values)
    allowed = {f.name for f in dataclasses.fields(kind)}
    base: Any
    if presets is not None:
        name = values.pop("preset", default)
        if name not in presets:
            raise ConfigError(f"{group}.preset must be one of {', '.join(map(repr, presets))} (got {name!r})")
        base = Bridge.preset(str(name)) if kind is Bridge else presets[str(name)]()
    else:
        base = kind()
    unknown = sorted(set(values) - allowed)
    if unknown:
        raise ConfigError(
            f"unknown parameter(s) {', '.join(group + '.' + u for u in unknown)}{what}; allowed: "
            f"{', '.join(sorted(allowed | handled | ({'preset'} if presets else set())))}"
        )
    try:
        return dataclasses.replace(base, **values)
    except TypeError as err:
        raise ConfigError(f"{group}: {err}") from err

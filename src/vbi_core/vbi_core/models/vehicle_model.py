"""The vehicle seam: what the simulator and the identification need of a vehicle model, and the
registry of models (as ``scipy.integrate.solve_ivp(method=...)`` or rosbags' storage plugins).

A model is a frozen dataclass with ``n_dof`` generalised coordinates ``q`` and two wheels (front
= axle 1, rear = axle 2) whose accelerometers are the measurement. The simulator integrates
``M q̈ + C q̇ + K q = road_load(w, ẇ)`` with ``w`` the total displacement (road + bridge) under
each wheel; the identification inverts the measured axle accelerations into the contact forces
and ``w`` (steps 1-3 of the paper), :meth:`VehicleModel.wheel_motion`. A new model is one new
module that defines the class and calls :func:`register_vehicle_model` (configuration:
``vehicle.model: NAME``, ``vehicle.preset: PRESET``).

Examples
--------
>>> from vbi_core.models.vehicle_model import VEHICLE_MODELS
>>> sorted(VEHICLE_MODELS["half_car"].presets)
['frequency_matched', 'paper']
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError

__all__ = [
    "VEHICLE_MODELS",
    "VehicleModel",
    "VehicleModelEntry",
    "WheelMotion",
    "calibration_fields",
    "register_vehicle_model",
    "with_factors",
]

Float = np.float64


@dataclass(frozen=True, eq=False)
class WheelMotion:
    """Steps 1-3 of the identification for one record.

    Attributes
    ----------
    tyre_force : ndarray, shape (n, 2)
        Dynamic wheel forces ``F_t,i`` [N] (positive compressing the suspension).
    contact_force : ndarray, shape (n, 2)
        Contact forces ``R_i = P_i − F_t,i`` [N], pressing down on the road.
    body_channels : tuple of ndarray, each shape (n,)
        The ``2 n_dof`` generalised displacements and velocities ``(q, q̇)`` of the model, one
        array per coordinate (stacked only when :attr:`body_state` is asked for: the
        identification does not need them, and for the bootstrap's stacked noise records the
        stack cost a tenth of the 4-DOF chain).
    wheel_displacement : ndarray, shape (n, 2)
        Total displacement under each wheel ``w_v,i`` [m], positive up (before the linear
        correction).

    Every array may carry leading axes (..., n): independent records.
    """

    tyre_force: NDArray[Float]
    contact_force: NDArray[Float]
    body_channels: tuple[NDArray[Float], ...]
    wheel_displacement: NDArray[Float]

    def __post_init__(self) -> None:
        if not isinstance(self.body_channels, tuple):
            raise TypeError(
                "body_channels must be a tuple of the (q, q̇) channels, one array each "
                f"(got {type(self.body_channels).__name__})"
            )

    @functools.cached_property
    def body_state(self) -> NDArray[Float]:
        """``(q, q̇)`` stacked, (..., n, 2 n_dof)."""
        return np.stack(self.body_channels, axis=-1)


class VehicleModel(Protocol):
    """A two-axle vehicle model (see the module docstring)."""

    @property
    def n_dof(self) -> int:
        """Number of generalised coordinates ``q``."""
        ...

    @property
    def wheelbase(self) -> float:
        """Front-to-rear axle distance [m]."""
        ...

    @property
    def mass_matrix(self) -> NDArray[Float]:
        """``M`` (n_dof, n_dof)."""
        ...

    @property
    def damping_matrix(self) -> NDArray[Float]:
        """``C`` (n_dof, n_dof)."""
        ...

    @property
    def stiffness_matrix(self) -> NDArray[Float]:
        """``K`` (n_dof, n_dof)."""
        ...

    @property
    def assumed_state(self) -> tuple[float, ...]:
        """``(q, q̇)`` assumed at a record's first sample when it is not known (paper 4.6.3)."""
        ...

    @property
    def settling_time(self) -> float:
        """Time [s] the identification's wheel-displacement ODE needs to forget its start."""
        ...

    def static_axle_loads(self, g: float) -> tuple[float, float]:
        """Static wheel loads ``P1, P2`` [N] for gravity ``g`` [m/s²]."""
        ...

    def road_load(self, w_contact: NDArray[Float], w_contact_rate: NDArray[Float]) -> NDArray[Float]:
        """Generalised force (n, n_dof) from the motion ``w, ẇ`` (n, 2) under the wheels."""
        ...

    def tyre_forces(
        self,
        q: NDArray[Float],
        q_rate: NDArray[Float],
        w_contact: NDArray[Float],
        w_contact_rate: NDArray[Float],
    ) -> NDArray[Float]:
        """Dynamic wheel forces ``F_t,i`` (n, 2) [N] for the state and the motion under the wheels."""
        ...

    def axle_accelerations(self, q_acc: NDArray[Float]) -> NDArray[Float]:
        """What the two axle accelerometers read (n, 2) [m/s²], gravity removed."""
        ...

    def wheel_motion(
        self, acceleration: NDArray[Float], dt: float, initial_state: NDArray[Float], gravity: float
    ) -> WheelMotion:
        """Steps 1-3: measured axle accelerations (n, 2) → :class:`WheelMotion`."""
        ...

    def with_stiffness_factor(self, factor_k1: float = 1.0, factor_k2: float = 1.0) -> Any:
        """A copy with the axles' suspension stiffness scaled (paper 4.7.2)."""
        ...

    # Optional, for the approach-road calibration (:mod:`vbi_core.identification.calibration.fit`):
    #
    # ``calibration_fields: ClassVar[Mapping[str, str]]`` — the calibration's names of the
    # parameters it may fit (``k1``, ``c1``, ``inertia``, ``kt1`` …) → the dataclass fields they
    # scale; ``default_calibration: ClassVar[tuple[str, ...]]`` — those fitted by default.
    # ``transient_basis(n, dt)`` — what the unknown initial state adds to ``wheel_motion``'s
    # wheel displacements and tyre forces beyond an affine drift, ((k, n, 2), (k, n, 2)).
    #
    # Optional, for the simulation (:class:`vbi_core.simulation.interaction.VehicleSolver`):
    # ``simulation_substeps(dt)`` — integrator steps per sampling interval ``dt`` [s] for a model
    # whose sensors read stiff modes directly (``HalfCarAxles``: the axle hop); without it, one.


def calibration_fields(vehicle: Any) -> Mapping[str, str]:
    """The calibration names → fields a model declares (``calibration_fields``; none: {})."""
    return dict(getattr(vehicle, "calibration_fields", {}))


def with_factors(vehicle: Any, factors: Mapping[str, float]) -> Any:
    """A copy of ``vehicle`` with the parameters named in ``factors`` (calibration names, as the
    model's ``calibration_fields``) multiplied by them; names the model does not declare (e.g.
    ``distance_factor``, not a vehicle parameter) are left out."""
    fields = calibration_fields(vehicle)
    changes = {f: getattr(vehicle, f) * float(factors[n]) for n, f in fields.items() if n in factors}
    return dataclasses.replace(vehicle, **changes) if changes else vehicle


@dataclass(frozen=True)
class VehicleModelEntry:
    """A registered model: its class (a frozen dataclass) and its named presets."""

    cls: type[Any]
    presets: Mapping[str, Callable[[], Any]]
    default_preset: str


#: Registered vehicle models by name.
VEHICLE_MODELS: dict[str, VehicleModelEntry] = {}


def register_vehicle_model(
    name: str, cls: type[Any], *, presets: Mapping[str, Callable[[], Any]], default_preset: str
) -> None:
    """Register the model class ``cls`` under ``name`` with its ``presets`` (name → factory)."""
    if not name or name in VEHICLE_MODELS:
        raise ConfigError(f"vehicle model name {name!r} is empty or already registered")
    if default_preset not in presets:
        raise ConfigError(f"default preset {default_preset!r} is not one of the presets of {name!r}")
    VEHICLE_MODELS[name] = VehicleModelEntry(cls, dict(presets), default_preset)

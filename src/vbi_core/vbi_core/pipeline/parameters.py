"""Every parameter of the shared configuration with its built-in default, for the nodes.

Pure data (no rclpy): the nodes turn each :class:`ParameterSpec` into a ROS 2
``ParameterDescriptor``. Descriptions, units and ranges come from the one table
:data:`vbi_core.parameters.PARAMETERS`; the defaults from the built-in configuration.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..config.files import flatten_parameters
from ..models.vehicle_model import VEHICLE_MODELS
from ..parameters import PARAMETERS
from ..pipeline.config import PIPELINE_KEYS, PipelineConfig

__all__ = ["ParameterSpec", "parameter_specs"]


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: name, default, description, unit, range (``None`` = unbounded) and whether
    it may change at run time."""

    name: str
    default: bool | int | float | str
    description: str
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    runtime: bool = False


def parameter_specs() -> list[ParameterSpec]:
    """Every parameter of the shared configuration, with the built-in defaults."""
    cfg = PipelineConfig.from_file(None)
    flat: dict[str, object] = {"config_file": ""}
    flat.update(flatten_parameters(cfg.scenario.to_dict()))
    flat.update({"vehicle.front_axle_load": 0.0, "vehicle.rear_axle_load": 0.0, "vehicle.wheelbase": 0.0})
    flat["bridge.preset"] = "15m"
    flat["vehicle.preset"] = VEHICLE_MODELS[str(flat["vehicle.model"])].default_preset
    # the parameters of the other registered vehicle models, with their default preset's values
    for entry in VEHICLE_MODELS.values():
        preset = entry.presets[entry.default_preset]()
        for f in dataclasses.fields(preset):
            if f"vehicle.{f.name}" in PARAMETERS:
                flat.setdefault(f"vehicle.{f.name}", getattr(preset, f.name))
    for key in PIPELINE_KEYS:
        flat[key] = getattr(cfg, key)
    out = []
    for name, default in flat.items():
        if not isinstance(default, (bool, int, float, str)):
            continue
        p = PARAMETERS[name]
        out.append(ParameterSpec(name, default, p.description, p.unit, p.minimum, p.maximum, p.runtime))
    return out

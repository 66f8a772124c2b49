"""Descriptions, units and ranges of every pipeline parameter, for the nodes' descriptors.

Pure data (no rclpy): the nodes turn each :class:`ParameterSpec` into a ROS 2
``ParameterDescriptor``; the values are validated again by :class:`PipelineConfig`.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..config.files import flatten_parameters
from ..pipeline.config import PIPELINE_KEYS, PipelineConfig

__all__ = ["ParameterSpec", "parameter_specs"]

_INFO: dict[str, tuple[str, str, float | None, float | None]] = {
    "config_file": ("ROS 2 parameter file with the scenario (empty: built-in default)", "", None, None),
    "namespace": ("topic namespace", "", None, None),
    "pre_roll": ("seconds analysed before the front axle enters", "s", 0.05, 5.0),
    "lowpass": ("low-pass of the accelerations before identification (0 = off)", "Hz", 0.0, 4000.0),
    "crossings": ("crossings the simulator drives", "", 1, 100000),
    "real_time_factor": ("simulator pace: 1 real time, 0 as fast as possible", "", 0.0, 1000.0),
    "storage": ("bag storage plugin: mcap or sqlite3", "", None, None),
    "seed_step": ("road/noise seed increment per crossing", "", 0, 1000000),
    "speed": ("vehicle speed", "m/s", 0.1, 100.0),
    "approach": (
        "front-axle distance before the bridge at the start; the bridge entrance is at odom x = approach",
        "m",
        3.0,
        10000.0,
    ),
    "run_out": ("distance driven after the rear axle leaves the bridge", "m", 0.0, 1000.0),
    "sampling_rate": ("accelerometer sampling rate", "Hz", 100.0, 100000.0),
    "snr": ("signal-to-noise ratio of the accelerations (0 = noise-free)", "", 0.0, 1e6),
    "noise_seed": ("seed of the measurement noise", "", 0, 2**31 - 1),
    "gravity": ("gravity for the static axle loads and the Imu z offset", "m/s^2", 9.7, 9.9),
    "tolerance": ("coupling convergence: relative change of w_b", "", 1e-9, 0.1),
    "max_iterations": ("coupling iteration limit", "", 1, 10000),
    "theta": ("Wilson-theta parameter", "", 1.37, 3.0),
    "integrator": ("simulator integrator: wilson or newmark", "", None, None),
    "bridge.preset": ("bridge of the paper: 15m, 25m or 35m", "", None, None),
    "bridge.span": ("span", "m", 1.0, 500.0),
    "bridge.youngs_modulus": ("modulus of elasticity E", "N/m^2", 1e6, 1e13),
    "bridge.second_moment": ("second moment of area J", "m^4", 1e-6, 1e4),
    "bridge.mass_per_length": ("mass per unit length", "kg/m", 1.0, 1e7),
    "bridge.damping_ratio": ("Rayleigh damping ratio in modes 1 and 2 (simulated truth)", "", 1e-6, 0.999),
    "bridge.stiffness_factor": ("multiplies EJ", "", 0.01, 100.0),
    "bridge.n_elements": ("Hermite beam elements", "", 2, 2000),
    "vehicle.preset": ("vehicle: paper or frequency_matched", "", None, None),
    "road.kind": ("road profile: iso8608, smooth or file", "", None, None),
    "road.road_class": ("ISO 8608 class A-H", "", None, None),
    "road.seed": ("road profile seed", "", 0, 2**31 - 1),
    "road.file": ("measured profile: distance [m], elevation [m]", "", None, None),
    "road.pothole": ("the paper's pothole before the bridge", "", None, None),
    "road.footprint": ("tyre footprint moving average (0 = off)", "m", 0.0, 2.0),
}


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: name, default, description, unit and range (``None`` = unbounded)."""

    name: str
    default: bool | int | float | str
    description: str
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None


def parameter_specs() -> list[ParameterSpec]:
    """Every parameter of the shared configuration, with the built-in defaults."""
    cfg = PipelineConfig.from_file(None)
    flat: dict[str, object] = {"config_file": ""}
    flat.update(flatten_parameters(cfg.scenario.to_dict()))
    flat["bridge.preset"] = "15m"
    flat["vehicle.preset"] = "paper"
    for key in PIPELINE_KEYS:
        flat[key] = getattr(cfg, key)
    out = []
    for name, default in flat.items():
        if not isinstance(default, (bool, int, float, str)):
            continue
        desc, unit, lo, hi = _INFO.get(name, (f"see vbi_core.Scenario ({name})", "", None, None))
        out.append(ParameterSpec(name, default, desc, unit, lo, hi))
    return out

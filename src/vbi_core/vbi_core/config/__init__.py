"""Scenarios and configuration files: what is simulated, and the shared ROS 2 parameter files."""

from __future__ import annotations

from .files import default_config_path, flatten_parameters, load_parameters, read_yaml
from .scenario import ROAD_KINDS, RoadSpec, Scenario

__all__ = [
    "ROAD_KINDS",
    "RoadSpec",
    "Scenario",
    "default_config_path",
    "flatten_parameters",
    "load_parameters",
    "read_yaml",
]

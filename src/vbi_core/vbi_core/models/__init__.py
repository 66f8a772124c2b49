"""The physical models: the half-car (paper 2.1) and the half-car with axle masses, the bridge
and its FE beam (2.2), road profiles (ISO 8608, pothole, measured) and the accelerometers'
measurement model."""

from __future__ import annotations

from .bridge import BRIDGE_PRESETS, Bridge
from .fe_beam import FEBeam
from .measurement import add_noise, lowpass
from .road import RoadProfile, iso8608_profile, iso8608_psd, load_profile, pothole
from .vehicle import STANDARD_GRAVITY, HalfCar
from .vehicle_axles import HalfCarAxles

__all__ = [
    "BRIDGE_PRESETS",
    "STANDARD_GRAVITY",
    "Bridge",
    "FEBeam",
    "HalfCar",
    "HalfCarAxles",
    "RoadProfile",
    "add_noise",
    "iso8608_profile",
    "iso8608_psd",
    "load_profile",
    "lowpass",
    "pothole",
]

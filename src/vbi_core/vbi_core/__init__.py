"""vbi_core: drive-by bridge damping identification, the physics and numerics (no ROS).

Simulate with :func:`simulate_crossing`, identify with :func:`identify_damping`.

Models of the paper "Identification of damping in a bridge using a moving instrumented vehicle"
(see ``shared/seed-paper.md``): the half-car, the FE beam, road profiles, Wilson-θ and the
iterative vehicle-bridge interaction.

The modules take scipy's submodules on first use (``import scipy``, then ``scipy.signal.lfilter``:
scipy imports a submodule when it is first accessed), so that a node imports none of them
before it listens (``scipy.signal`` and ``scipy.stats`` alone took 0.5 s of a restart).
"""

from __future__ import annotations

from .config.files import load_parameters
from .config.scenario import RoadSpec, Scenario
from .dynamics.wilson import WILSON_THETA, WilsonTheta
from .errors import ConfigError, ConvergenceError, DataError, VbiError
from .identification import (
    ASSUMED_STATE,
    PAPER_GRID,
    CombinedEstimate,
    DampingEstimate,
    ErrorSurface,
    Fusion,
    IdentificationOptions,
    combine_estimates,
    error_surface,
    fuse_estimates,
    identify_damping,
)
from .identification.record import AxleRecord
from .models.bridge import BRIDGE_PRESETS, Bridge
from .models.fe_beam import FEBeam
from .models.measurement import add_noise, lowpass
from .models.road import RoadProfile, iso8608_profile, iso8608_psd, load_profile, pothole
from .models.vehicle import HalfCar
from .models.vehicle_axles import HalfCarAxles
from .simulation.crossing import Crossing, load_crossing
from .simulation.interaction import simulate_crossing

__all__ = [
    "ASSUMED_STATE",
    "BRIDGE_PRESETS",
    "PAPER_GRID",
    "WILSON_THETA",
    "AxleRecord",
    "Bridge",
    "CombinedEstimate",
    "ConfigError",
    "ConvergenceError",
    "Crossing",
    "DampingEstimate",
    "DataError",
    "ErrorSurface",
    "FEBeam",
    "Fusion",
    "HalfCar",
    "HalfCarAxles",
    "IdentificationOptions",
    "RoadProfile",
    "RoadSpec",
    "Scenario",
    "VbiError",
    "WilsonTheta",
    "add_noise",
    "combine_estimates",
    "error_surface",
    "fuse_estimates",
    "identify_damping",
    "iso8608_profile",
    "iso8608_psd",
    "load_crossing",
    "load_parameters",
    "load_profile",
    "lowpass",
    "pothole",
    "simulate_crossing",
]

__version__ = "0.1.0"

"""Time integration of linear structural dynamics: Wilson-θ (the paper's), Newmark, the shared
linear-recurrence fast path, and closed-form references for verification."""

from __future__ import annotations

from .newmark import Newmark
from .recurrence import (
    INTEGRATORS,
    LinearRecurrence,
    LinearStepIntegrator,
    make_integrator,
    register_integrator,
)
from .wilson import WILSON_THETA, WilsonTheta

__all__ = [
    "INTEGRATORS",
    "WILSON_THETA",
    "LinearRecurrence",
    "LinearStepIntegrator",
    "Newmark",
    "WilsonTheta",
    "make_integrator",
    "register_integrator",
]

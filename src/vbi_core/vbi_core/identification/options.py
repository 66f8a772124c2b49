"""Options of the identification: the damping grid, refinement, low-pass, beam model, objective."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import in_open_interval, non_negative, one_of, positive, positive_int
from ..dynamics.wilson import WILSON_THETA
from ..errors import ConfigError
from ..models.vehicle import STANDARD_GRAVITY, HalfCar
from .objectives import OBJECTIVES

__all__ = ["ASSUMED_STATE", "PAPER_GRID", "IdentificationOptions"]

Float = np.float64


#: The paper's grid: 0.5 % to 6 % in steps of 0.1 % (56 values).
PAPER_GRID: tuple[float, ...] = tuple(np.round(np.arange(5, 61) * 1e-3, 6))
#: Assumed initial state of paper 4.6.3 for the half-car: bounce 2 mm, the rest zero
#: (y_s, θ_s, ẏ_s, θ̇_s); each vehicle model has its own ``assumed_state``.
ASSUMED_STATE: tuple[float, ...] = HalfCar().assumed_state


@dataclass(frozen=True)
class IdentificationOptions:
    """Options of :func:`identify_damping`.

    Parameters
    ----------
    grid : sequence of float
        Damping ratios tried [-], strictly increasing, each in (0, 1).
    refine : bool
        Refine the grid minimum by bounded scalar minimisation (to ``refine_tol``).
    refine_tol : float
        Absolute tolerance of the refined damping ratio [-] (1e-4 = 0.01 %).
    lowpass : float
        Zero-phase low-pass of the accelerations before step 1 [Hz]; 0 disables it.
    gravity : float
        ``g`` [m/s²] for the static axle loads.
    theta : float
        Wilson-θ of the beam model.
    n_modes : int
        Beam modes integrated dynamically; the higher ones enter by their static response
        (mode-acceleration method); 0 keeps every mode dynamic. The default 6 changed the
        refined estimate by at most 2.4e-6 (absolute) against all 40 modes dynamic, on noisy
        crossings of the three bridges at 10 and 30 m/s.
    min_depth : float
        Below this relative depth ``1 − min/max`` of the error curve the estimate is
        ``low_confidence``.
    objective : str
        Name of the step-6 objective in :data:`~vbi_core.identification.objectives.OBJECTIVES`
        (``"r_error"``: the paper's eq. 10).
    """

    grid: tuple[float, ...] = PAPER_GRID
    refine: bool = True
    refine_tol: float = 1e-4
    lowpass: float = 0.0
    gravity: float = STANDARD_GRAVITY
    theta: float = WILSON_THETA
    n_modes: int = 6
    min_depth: float = 0.01
    objective: str = "r_error"

    def __post_init__(self) -> None:
        try:
            grid = tuple(float(g) for g in self.grid)
        except (TypeError, ValueError) as err:
            raise ConfigError(f"grid must be a sequence of numbers (got {self.grid!r})") from err
        if len(grid) < 3:
            raise ConfigError(f"grid needs at least 3 damping ratios (got {len(grid)})")
        for g in grid:
            in_open_interval("grid value", g, 0.0, 1.0)
        if np.any(np.diff(grid) <= 0):
            raise ConfigError("grid must be strictly increasing")
        object.__setattr__(self, "grid", grid)
        positive("refine_tol", self.refine_tol)
        non_negative("lowpass", self.lowpass)
        positive("gravity", self.gravity)
        positive_int("n_modes", self.n_modes, minimum=0, maximum=10000)
        in_open_interval("min_depth", self.min_depth, 0.0, 1.0)
        one_of("objective", self.objective, tuple(OBJECTIVES))

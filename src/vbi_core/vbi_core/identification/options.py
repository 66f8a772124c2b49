"""Options of the identification: the damping grid, refinement, low-pass, beam model, objective."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validate import in_open_interval, non_negative, one_of, positive, positive_int
from ..dynamics.wilson import WILSON_THETA
from ..errors import ConfigError
from ..models.vehicle import STANDARD_GRAVITY, HalfCar
from ..parameters import check
from .objective_registry import OBJECTIVES

__all__ = [
    "ASSUMED_STATE",
    "DEFAULT_OBJECTIVE",
    "LIKELIHOOD_GRID",
    "PAPER_GRID",
    "IdentificationOptions",
    "LikelihoodOptions",
]

Float = np.float64


#: The paper's grid: 0.5 % to 6 % in steps of 0.1 % (56 values).
PAPER_GRID: tuple[float, ...] = tuple(np.round(np.arange(5, 61) * 1e-3, 6))
#: Assumed initial state of paper 4.6.3 for the half-car: bounce 2 mm, the rest zero
#: (y_s, θ_s, ẏ_s, θ̇_s); each vehicle model has its own ``assumed_state``.
ASSUMED_STATE: tuple[float, ...] = HalfCar().assumed_state
#: The objective of :class:`IdentificationOptions` unless one is named.
DEFAULT_OBJECTIVE = "whittle"
#: The likelihood's grid: 0.2 % … 10 %, 40 log-spaced values (wider than the paper's, so that
#: the intervals of noisy crossings close inside it). 40 instead of 60 moved the estimates of 8
#: test crossings (15-35 m, SNR ∞/50/20/10) by ≤ 0.002 of their standard error, their intervals'
#: widths by ≤ 0.1 % (``benchmarks/bench_identify.py``: a third less time).
LIKELIHOOD_GRID: tuple[float, ...] = tuple(float(v) for v in np.round(np.geomspace(0.002, 0.10, 40), 7))


@dataclass(frozen=True, kw_only=True)
class LikelihoodOptions:
    """Options of the whitened likelihood (:mod:`~vbi_core.identification.likelihood`).

    Parameters
    ----------
    band : (float, float)
        Frequencies of ``D² d`` used [Hz] (the lower edge is raised to the first FFT bin).
    grid : sequence of float
        Damping ratios [-] at which ``d(ξ)`` is computed; in between, its spectrum is a cubic
        spline in ``ln ξ``.
    taper : float
        Tukey fraction of the window on ``D² d`` (0 = rectangular; the taper is essential: it
        stops the strong 30-100 Hz content leaking into the low bins).
    noise_band : (float, float)
        Noise-only band of the raw accelerations [Hz] (:func:`~.noise.estimate_noise_sigma`).
    n_bootstrap : int
        Pure-noise records pushed through steps 1-5 for the noise spectrum and the sandwich
        factor (0 = the closed form only, no sandwich factor).
    seed : int
        Seed of the bootstrap noise (the results are reproducible).
    n_fine : int
        Points of the log-spaced grid on which ℓ is minimised and the interval found.
    noise_sigma : (float, float), optional
        The front and rear accelerometers' noise σ [m/s²], when measured before the record was
        low-passed (:func:`~.calibration.chain.identify_calibrated` filters once, first) or known from
        the sensors; default (None) measured on the record's ``noise_band``.
    load_uncertainty : float
        Relative standard uncertainty of each configured static axle load [-] (e.g. 0.02 for a
        truck weighed axle by axle to ±2 %), carried into the interval as a systematic share
        (:mod:`~.load_share`); 0 (default): the loads are taken as exact.
    """

    band: tuple[float, float] = (0.0, 30.0)
    grid: tuple[float, ...] = LIKELIHOOD_GRID
    taper: float = 0.25
    noise_band: tuple[float, float] = (1000.0, 3500.0)
    n_bootstrap: int = 16
    seed: int = 12345
    n_fine: int = 2000
    noise_sigma: tuple[float, float] | None = None
    load_uncertainty: float = 0.0

    def __post_init__(self) -> None:
        lo, hi = (float(v) for v in self.band)
        if not 0.0 <= lo < hi:
            raise ConfigError(f"band must be 0 <= low < high (got {self.band!r})")
        grid = tuple(float(g) for g in self.grid)
        if len(grid) < 4 or np.any(np.diff(grid) <= 0) or grid[0] <= 0 or grid[-1] >= 1:
            raise ConfigError("likelihood grid needs >= 4 increasing damping ratios in (0, 1)")
        object.__setattr__(self, "grid", grid)
        in_open_interval("taper", self.taper, -1e-12, 1.0)
        positive_int("n_bootstrap", self.n_bootstrap, minimum=0, maximum=1024)
        positive_int("n_fine", self.n_fine, minimum=10, maximum=100000)
        if not 0.0 <= float(self.load_uncertainty) <= 0.5:
            raise ConfigError(
                "load_uncertainty must be a relative standard uncertainty in [0, 0.5] "
                f"(got {self.load_uncertainty!r})"
            )
        if self.noise_sigma is not None:
            sig = tuple(float(v) for v in self.noise_sigma)
            if len(sig) != 2 or not all(math.isfinite(v) and v >= 0.0 for v in sig):
                raise ConfigError(f"noise_sigma must be two finite σ >= 0 [m/s²] (got {self.noise_sigma!r})")
            object.__setattr__(self, "noise_sigma", sig)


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
        Name of the step-6 objective in :data:`~vbi_core.identification.objective_registry.OBJECTIVES`
        (``"r_error"``: the paper's eq. 10; ``"whittle"``: the whitened likelihood with a
        90 % interval).
    ok_width : float
        An estimate with an interval is ``ok`` only when the interval is closed and its relative
        width ``(high − low)/ξ̂`` is at most this.
    likelihood : LikelihoodOptions
        Options of the ``"whittle"`` objective.
    """

    grid: tuple[float, ...] = PAPER_GRID
    refine: bool = True
    refine_tol: float = 1e-4
    lowpass: float = 0.0
    gravity: float = STANDARD_GRAVITY
    theta: float = WILSON_THETA
    n_modes: int = 6
    min_depth: float = 0.01
    objective: str = DEFAULT_OBJECTIVE
    ok_width: float = 0.25
    likelihood: LikelihoodOptions = field(default_factory=LikelihoodOptions)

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
        check("ok_width", self.ok_width)

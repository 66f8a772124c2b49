"""Simply supported Euler-Bernoulli bridge: its properties (paper Table 2) and closed forms.

The finite-element model of a :class:`Bridge` is :class:`~vbi_core.models.fe_beam.FEBeam`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from .._validate import positive_int
from ..errors import ConfigError
from ..parameters import check

__all__ = ["BRIDGE_PRESETS", "Bridge", "BridgePreset"]

BridgePreset = Literal["15m", "25m", "35m"]

#: Table 2 of the paper: span [m] -> (E [N/m²], J [m⁴], μ [kg/m]).
BRIDGE_PRESETS: dict[str, tuple[float, float, float, float]] = {
    "15m": (15.0, 3.5e10, 0.5273, 28125.0),
    "25m": (25.0, 3.5e10, 1.3901, 18358.0),
    "35m": (35.0, 3.5e10, 3.4162, 21752.0),
}


@dataclass(frozen=True)
class Bridge:
    """A simply supported beam bridge (paper Table 2).

    Parameters
    ----------
    span : float
        Span ``L`` [m].
    youngs_modulus : float
        ``E`` [N/m²].
    second_moment : float
        ``J`` [m⁴].
    mass_per_length : float
        ``μ`` [kg/m].
    damping_ratio : float
        Rayleigh damping ratio ξ in modes 1 and 2 [-], in (0, 1).
    stiffness_factor : float
        Multiplies ``EJ`` (1 = nominal; the stiffness-error studies of paper 4.7.1).
    n_elements : int
        Number of Hermite beam elements.
    """

    span: float = 15.0
    youngs_modulus: float = 3.5e10
    second_moment: float = 0.5273
    mass_per_length: float = 28125.0
    damping_ratio: float = 0.03
    stiffness_factor: float = 1.0
    n_elements: int = 20

    def __post_init__(self) -> None:
        for name in (
            "span",
            "youngs_modulus",
            "second_moment",
            "mass_per_length",
            "damping_ratio",
            "stiffness_factor",
            "n_elements",
        ):
            check(f"bridge.{name}", getattr(self, name))

    @classmethod
    def preset(cls, name: str, **overrides: float | int) -> Bridge:
        """One of the paper's bridges, ``"15m"``, ``"25m"`` or ``"35m"``, with overrides."""
        if name not in BRIDGE_PRESETS:
            raise ConfigError(
                f"bridge.preset must be one of {', '.join(map(repr, BRIDGE_PRESETS))} (got {name!r})"
            )
        span, e, j, mu = BRIDGE_PRESETS[name]
        kwargs: dict[str, float | int] = {
            "span": span,
            "youngs_modulus": e,
            "second_moment": j,
            "mass_per_length": mu,
        }
        kwargs.update(overrides)
        return cls(**kwargs)  # type: ignore[arg-type]

    @property
    def flexural_rigidity(self) -> float:
        """``E J`` times the stiffness factor [N m²]."""
        return self.youngs_modulus * self.second_moment * self.stiffness_factor

    def analytical_frequency(self, mode: int = 1) -> float:
        """Closed-form ``f_n = n² π / (2 L²) sqrt(EJ/μ)`` [Hz] of the continuous beam."""
        n = positive_int("mode", mode)
        return n**2 * np.pi / (2.0 * self.span**2) * np.sqrt(self.flexural_rigidity / self.mass_per_length)

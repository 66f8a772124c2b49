"""The registry of step-6 objectives and their protocol (:mod:`.objectives` has the paper's
``r_error``; :mod:`.likelihood` the default ``whittle``). Kept apart from them so that the options,
which validate an objective's name, import nothing of the steps that use it."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError

__all__ = ["OBJECTIVES", "Objective", "ObjectiveFactory", "register_objective"]

Float = np.float64


class Objective(Protocol):
    """What the estimator needs of an objective: its value for each damping ratio of a grid."""

    def errors(self, xis: NDArray[Float]) -> NDArray[Float]:
        """Objective for each damping ratio of ``xis`` (n,) → (n,); lower is better."""
        ...

    def __call__(self, xi: float) -> float:
        """Objective at one damping ratio (for the refinement)."""
        ...


#: ``factory(inversion, response) -> Objective``: the crossing's
#: :class:`~.inversion.ProfileInversion` and :class:`~.response.BridgeResponse`.
ObjectiveFactory = Callable[..., Objective]

#: Registered objectives by name.
OBJECTIVES: dict[str, ObjectiveFactory] = {}


def register_objective(name: str, factory: ObjectiveFactory) -> None:
    """Register ``factory(inversion, response) -> Objective`` under ``name``.

    Raises
    ------
    ConfigError
        ``name`` is empty or already registered.
    """
    if not name or name in OBJECTIVES:
        raise ConfigError(f"objective name {name!r} is empty or already registered ({', '.join(OBJECTIVES)})")
    OBJECTIVES[name] = factory

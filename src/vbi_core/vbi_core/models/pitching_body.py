"""The rigid body every half-car shares: bounce and pitch of the sprung mass about its centre
of gravity, the front axle ``D1`` ahead of it and the rear axle ``D2`` behind (paper Fig. 1)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

__all__ = ["PitchingBody"]

Float = np.float64


class PitchingBody:
    """The body's geometry and inertia, for a frozen dataclass with the fields ``body_mass``
    [kg], ``pitch_inertia`` [kg m²], ``d1`` and ``d2`` [m] (a mixin: the fields are the model's).

    Examples
    --------
    >>> from vbi_core.models.vehicle import HalfCar
    >>> car = HalfCar.from_axle_loads(61778.0, 114730.0, wheelbase=3.0)
    >>> (car.contact_matrix @ [0.01, 0.002]).round(6)  # the body 10 mm up, pitched 2 mrad nose up
    array([0.0139, 0.0079])
    """

    if TYPE_CHECKING:
        body_mass: float
        pitch_inertia: float
        d1: float
        d2: float

    @property
    def wheelbase(self) -> float:
        """Axle spacing ``D1 + D2`` [m]."""
        return self.d1 + self.d2

    @property
    def contact_matrix(self) -> NDArray[Float]:
        """``T`` (2, 2): the body point above axle i moves with ``(T q_b)_i`` for the body's
        bounce and pitch ``q_b = (y_s, θ_s)`` (eq. 3 sign convention)."""
        return np.array([[1.0, self.d1], [1.0, -self.d2]])

    @property
    def body_mass_matrix(self) -> NDArray[Float]:
        """``M_b = diag(m_s, I_s)`` (2, 2) [kg, kg m²]."""
        return np.diag([self.body_mass, self.pitch_inertia])

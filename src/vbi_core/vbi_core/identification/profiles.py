"""The road profiles estimated under both wheels at one damping ratio (paper eq. 9, Fig. 8)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import in_open_interval
from ..models.bridge import Bridge
from ..models.vehicle_model import VehicleModel
from .inversion import ProfileInversion
from .options import IdentificationOptions
from .record import AxleRecord
from .response import BridgeResponse

__all__ = ["ProfileEstimate", "estimated_profiles"]

Float = np.float64


@dataclass(frozen=True, eq=False)
class ProfileEstimate:
    """The road profiles estimated under both wheels for one damping ratio (paper eq. 9, Fig. 8).

    Attributes
    ----------
    damping : float
        Damping ratio the bridge response was computed with [-].
    position : ndarray, shape (n, 2)
        Road position of the front and rear wheel [m] (0 = bridge entrance).
    wheel_displacement : ndarray, shape (n, 2)
        ``w_v`` after the linear correction of the rear wheel (paper 4.6.3) [m], up positive.
    bridge_displacement : ndarray, shape (n, 2)
        ``w_b`` under each wheel (step 4) [m].
    profile : ndarray, shape (n, 2)
        ``r = w_v − w_b`` [m]: the road under each wheel.
    """

    damping: float
    position: NDArray[Float]
    wheel_displacement: NDArray[Float]
    bridge_displacement: NDArray[Float]
    profile: NDArray[Float]


def estimated_profiles(
    record: AxleRecord,
    vehicle: VehicleModel,
    bridge: Bridge,
    damping: float,
    *,
    initial_state: ArrayLike | None = None,
    options: IdentificationOptions | None = None,
) -> ProfileEstimate:
    """Steps 1-5 at one damping ratio: the two wheels' road profile estimates (paper eq. 9).

    At the bridge's true damping the two curves coincide over the bridge; the identification
    (:func:`identify_damping`) minimises their squared difference.
    """
    opts = options or IdentificationOptions()
    xi = in_open_interval("damping", damping, 0.0, 1.0)
    inv = ProfileInversion(record, vehicle, bridge.span, initial_state, opts)
    w_b = BridgeResponse(inv, bridge, opts).displacement(xi)
    w_v = inv.w_v_corrected
    return ProfileEstimate(xi, inv.x, w_v, w_b, w_v - w_b)

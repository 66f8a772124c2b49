"""The error surface over (damping, stiffness factor) of the bridge or the suspension (paper 4.7)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import finite_array
from ..errors import ConfigError
from ..models.bridge import Bridge
from ..models.vehicle_model import VehicleModel
from .inversion import ProfileInversion
from .objectives import RError, make_objective
from .options import PAPER_GRID, IdentificationOptions
from .record import AxleRecord
from .response import BridgeResponse

__all__ = ["ErrorSurface", "error_surface"]

Float = np.float64


@dataclass(frozen=True, eq=False)
class ErrorSurface:
    """``r_error`` over (damping, stiffness factor) and its minimum.

    Attributes
    ----------
    kind : {"bridge", "suspension"}
        Which stiffness was scaled: the bridge's ``EJ`` or the front suspension ``K1``.
    damping_grid : (n_d,), stiffness_grid : (n_k,), error : (n_d, n_k)
    damping, stiffness_factor : float
        Location of the least error on the grid.
    """

    kind: Literal["bridge", "suspension"]
    damping_grid: NDArray[Float]
    stiffness_grid: NDArray[Float]
    error: NDArray[Float]
    damping: float
    stiffness_factor: float


def error_surface(
    record: AxleRecord,
    vehicle: VehicleModel,
    bridge: Bridge,
    *,
    kind: Literal["bridge", "suspension"],
    stiffness_grid: ArrayLike,
    damping_grid: ArrayLike = PAPER_GRID,
    initial_state: ArrayLike | None = None,
    options: IdentificationOptions | None = None,
    objective: str = "r_error",
) -> ErrorSurface:
    """``r_error`` over (damping, stiffness factor): paper 4.7.1 (bridge EJ) and 4.7.2 (K1).

    ``kind="bridge"`` multiplies the bridge model's ``EJ`` by each factor; ``kind="suspension"``
    multiplies the front suspension stiffness ``K1`` of the vehicle model (only step 3 changes).
    The surface is of the registered ``objective`` (``kind="bridge"``; the paper's ``r_error`` by
    default, whatever ``options.objective`` says: the surface studies reproduce the paper's
    figures); the suspension search is always ``r_error``.
    """
    if kind not in ("bridge", "suspension"):
        raise ConfigError(f"kind must be 'bridge' or 'suspension' (got {kind!r})")
    ks = finite_array("stiffness_grid", stiffness_grid, ndim=1)
    if ks.size < 1 or np.any(ks <= 0):
        raise ConfigError("stiffness_grid must hold positive factors")
    opts = options or IdentificationOptions()
    opts = dataclasses.replace(opts, grid=tuple(np.asarray(damping_grid, dtype=float).tolist()))
    grid = np.array(opts.grid)
    err = np.empty((grid.size, ks.size))
    if kind == "bridge":
        inv = ProfileInversion(record, vehicle, bridge.span, initial_state, opts)
        for j, f in enumerate(ks):
            scaled = dataclasses.replace(bridge, stiffness_factor=bridge.stiffness_factor * f)
            resp = BridgeResponse(inv, scaled, opts)
            err[:, j] = make_objective(objective, inv, resp).errors(grid)
    else:
        base = ProfileInversion(record, vehicle, bridge.span, initial_state, opts)
        resp = BridgeResponse(base, bridge, opts)
        w_b = [resp.displacement(float(g)) for g in grid]
        obj0 = RError(base, resp)
        for j, f in enumerate(ks):
            inv_k = ProfileInversion(
                record, vehicle.with_stiffness_factor(factor_k1=float(f)), bridge.span, initial_state, opts
            )
            obj = obj0.with_profile(inv_k.w_v_corrected)
            err[:, j] = [obj.error_of(w) for w in w_b]
    i_min, j_min = np.unravel_index(int(np.argmin(err)), err.shape)
    return ErrorSurface(kind, grid, ks, err, float(grid[i_min]), float(ks[j_min]))

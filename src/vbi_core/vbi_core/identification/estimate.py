"""Bridge damping from the axle accelerations: the six steps of the paper (section 3).

Steps 1-3 are :class:`~vbi_core.identification.inversion.ProfileInversion`, step 4
:class:`~vbi_core.identification.response.BridgeResponse`, steps 5-6 the objective
(:mod:`~vbi_core.identification.objectives`); the estimate is the damping of least objective
on the grid, refined by a bounded scalar minimisation between the neighbours of the grid
minimum. An objective with an ``uncertainty()`` method (the default ``whittle`` likelihood,
:mod:`~vbi_core.identification.likelihood`) gives the refined estimate on its own wider grid,
its 90 % interval, standard error and the noise level; the estimate is then ``ok`` only when
that interval is closed and no wider than ``ok_width`` of the estimate.

The identification uses only what the vehicle measures (:class:`AxleRecord`) and the models of
vehicle and bridge; nothing from the simulator's internal truth.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from ..models.bridge import Bridge
from ..models.vehicle_model import VehicleModel
from .calibration.result import VehicleCalibration
from .inversion import ProfileInversion
from .likelihood import CrossingUncertainty
from .objectives import Objective, make_objective
from .options import PAPER_GRID, IdentificationOptions
from .record import AxleRecord
from .response import BridgeResponse
from .uncertainty import LikelihoodCurve

__all__ = ["DampingEstimate", "Status", "identify_damping"]

Float = np.float64
Status = Literal["ok", "low_confidence", "model_mismatch", "rejected"]


@dataclass(frozen=True, eq=False)
class DampingEstimate:
    """Result of one crossing.

    Attributes
    ----------
    damping : float
        Grid estimate [-] (NaN when rejected).
    damping_refined : float
        Refined estimate [-] (equal to ``damping`` without refinement).
    grid, error : ndarray, shape (n_grid,)
        Damping ratios tried and the objective at each: ``r_error`` [m²], or the whitened
        likelihood ℓ [-] of the default ``whittle`` objective.
    depth : float
        ``1 − min(error)/max(error)``: 0 for a flat curve.
    sharpness : float
        Relative curvature at the minimum, ``ξ² r''/r`` [-] (NaN at the grid edge).
    dynamic_fraction : float
        RMS of the bridge's dynamic (non-static) displacement under the front wheel over its RMS
        total, at the estimate: how much the crossing excited the bridge.
    status : {"ok", "low_confidence", "model_mismatch", "rejected"}
        ``model_mismatch``: after calibration the bridge section's mismatch is far above the
        approach road's: the models do not explain the data (:mod:`.calibration.chain`).
    reason : str
        Why the status is not ``ok`` (empty when ok).
    speed : float
        Mean speed of the record [m/s].
    enter_time, exit_time : float
        Front axle entering and rear axle leaving the bridge [s].
    std : float
        Standard error of the refined estimate [-] (NaN where not computed).
    interval : tuple of float
        90 % interval of the damping ratio ``(low, high)`` [-] (NaN where not computed).
    noise : tuple of float
        Accelerometer noise standard deviation estimated from the record, front and rear
        [m/s²] (NaN where not computed).
    calibration : VehicleCalibration
        What the approach-road calibration found (``status="off"`` when not run).
    likelihood : LikelihoodCurve or None
        The crossing's likelihood curve when the objective has one (``"whittle"``): what
        :mod:`~vbi_core.identification.fusion` sums over crossings (not in :meth:`to_dict`).
    """

    damping: float
    damping_refined: float
    grid: NDArray[Float]
    error: NDArray[Float]
    depth: float
    sharpness: float
    dynamic_fraction: float
    status: Status
    reason: str
    speed: float
    enter_time: float
    exit_time: float
    std: float = math.nan
    interval: tuple[float, float] = (math.nan, math.nan)
    noise: tuple[float, float] = (math.nan, math.nan)
    calibration: VehicleCalibration = field(default_factory=VehicleCalibration)
    likelihood: LikelihoodCurve | None = field(default=None, repr=False)

    @property
    def relative_width(self) -> float:
        """``(high − low)/damping_refined`` of the 90 % interval [-] (NaN without one)."""
        lo, hi = self.interval
        return (hi - lo) / self.damping_refined if self.damping_refined > 0 else math.nan

    @classmethod
    def rejected(
        cls, reason: str, *, enter_time: float = math.nan, exit_time: float = math.nan
    ) -> DampingEstimate:
        """An estimate with status ``rejected`` (NaN damping, empty curve) carrying ``reason``."""
        nan, empty = math.nan, np.empty(0)
        return cls(
            damping=nan,
            damping_refined=nan,
            grid=empty,
            error=empty,
            depth=nan,
            sharpness=nan,
            dynamic_fraction=nan,
            status="rejected",
            reason=reason,
            speed=nan,
            enter_time=enter_time,
            exit_time=exit_time,
        )

    def to_dict(self) -> dict[str, object]:
        """Plain-data form (JSON-ready)."""
        return {
            "damping": self.damping,
            "damping_refined": self.damping_refined,
            "grid": self.grid.tolist(),
            "error": self.error.tolist(),
            "depth": self.depth,
            "sharpness": self.sharpness,
            "dynamic_fraction": self.dynamic_fraction,
            "status": self.status,
            "reason": self.reason,
            "speed": self.speed,
            "enter_time": self.enter_time,
            "exit_time": self.exit_time,
            "std": self.std,
            "interval": list(self.interval),
            "noise": list(self.noise),
            "calibration": self.calibration.to_dict(),
        }


def identify_damping(
    record: AxleRecord,
    vehicle: VehicleModel,
    bridge: Bridge,
    *,
    initial_state: ArrayLike | None = None,
    options: IdentificationOptions | None = None,
) -> DampingEstimate:
    """Identify the bridge damping ratio from one crossing (paper section 3).

    Parameters
    ----------
    record : AxleRecord
        Axle accelerations and front-axle position, from before the front axle enters (at least
        10 suspension time constants) until the rear axle has left the bridge.
    vehicle : VehicleModel
        The vehicle model (assumed known, paper 2.1).
    bridge : Bridge
        The bridge model (span, E, J, μ, stiffness factor, mesh); its damping ratio is ignored.
    initial_state : array_like, shape (4,), optional
        Known ``(y_s, θ_s, ẏ_s, θ̇_s)`` at the first sample; default: assumed as in paper 4.6.3
        (:data:`ASSUMED_STATE`), which the linear correction makes immaterial.
    options : IdentificationOptions, optional

    Returns
    -------
    DampingEstimate

    Raises
    ------
    DataError
        The record does not cover the crossing, or holds NaN/inf, or its shapes disagree.
    """
    opts = options or IdentificationOptions()
    inv = ProfileInversion(record, vehicle, bridge.span, initial_state, opts)
    response = BridgeResponse(inv, bridge, opts)
    objective = make_objective(opts.objective, inv, response)
    return _estimate(objective, inv, response, opts)


def _estimate(
    objective: Objective, inv: ProfileInversion, response: BridgeResponse, opts: IdentificationOptions
) -> DampingEstimate:
    grid = np.array(opts.grid)
    err = objective.errors(grid)
    k = int(np.argmin(err))
    xi_grid = float(grid[k])
    at_edge = k in (0, grid.size - 1)
    xi_ref = xi_grid
    if opts.refine and not at_edge:
        res = scipy.optimize.minimize_scalar(
            objective,
            bounds=(float(grid[k - 1]), float(grid[k + 1])),
            method="bounded",
            options={"xatol": opts.refine_tol},
        )
        if res.fun <= err[k]:
            xi_ref = float(res.x)
    depth = float(1.0 - err.min() / err.max()) if err.max() > 0 else 0.0
    if at_edge:
        sharp = float("nan")
    else:
        h0, h1 = grid[k] - grid[k - 1], grid[k + 1] - grid[k]
        curv = 2.0 * (h0 * err[k + 1] - (h0 + h1) * err[k] + h1 * err[k - 1]) / (h0 * h1 * (h0 + h1))
        sharp = float(xi_grid**2 * curv / err[k]) if err[k] > 0 else float("inf")
    w_b = response.displacement(xi_ref)
    w_s = response.static_displacement()
    front = inv.comparison()[0]
    rms_tot = float(np.sqrt(np.mean(w_b[front, 0] ** 2)))
    dyn = float(np.sqrt(np.mean((w_b[front, 0] - w_s[front, 0]) ** 2)) / rms_tot) if rms_tot > 0 else 0.0
    status: Status = "ok"
    reasons = []
    unc = _uncertainty(objective)
    if unc is not None and opts.refine:
        # the likelihood's own wide grid and fine minimum (the paper grid only shows the curve)
        xi_ref = unc.damping
        at_edge = _at_likelihood_edge(unc, xi_ref, grid)
    if at_edge:
        reasons.append(f"minimum at the grid edge ({100 * (xi_grid if unc is None else xi_ref):.2f} %)")
    if depth < opts.min_depth:
        reasons.append(f"flat error curve (depth {depth:.3g} < {opts.min_depth:g})")
    if unc is not None:
        lo, hi = unc.interval
        if not unc.closed:
            reasons.append(f"open 90 % interval ({100 * lo:.2f}-{100 * hi:.2f} %)")
        elif unc.relative_width > opts.ok_width:
            reasons.append(
                f"wide 90 % interval ({100 * lo:.2f}-{100 * hi:.2f} %: "
                f"{unc.relative_width:.2f} of the estimate > ok_width {opts.ok_width:g})"
            )
    if reasons:
        status = "low_confidence"
    xf = inv.x[:, 0]
    rec = inv.record
    t = rec.elapsed
    est = DampingEstimate(
        damping=xi_grid,
        damping_refined=xi_ref,
        grid=grid,
        error=err,
        depth=depth,
        sharpness=sharp,
        dynamic_fraction=dyn,
        status=status,
        reason="; ".join(reasons),
        speed=inv.record.speed,
        enter_time=rec.time_at(float(np.interp(0.0, xf, t))),
        exit_time=rec.time_at(float(np.interp(inv.span + inv.vehicle.wheelbase, xf, t))),
    )
    if unc is None:
        return est
    return dataclasses.replace(est, std=unc.std, interval=unc.interval, noise=unc.noise, likelihood=unc.curve)


def _at_likelihood_edge(unc: CrossingUncertainty, xi: float, grid: NDArray[Float]) -> bool:
    """Whether the likelihood's minimum ``xi`` is at the edge of what was searched.

    The likelihood searches its own grid (0.2-10 %, :data:`~.options.LIKELIHOOD_GRID`): a minimum
    on its first or last point is at the edge. The paper's grid (0.5-6 %, and every second value of
    it in the calibrated chain) only shows the curve there: its 6 % is the paper's study range, not
    a bound on real bridges (issue 22: a true ξ of 7.3 % was found, and flagged ``low_confidence``
    at "the grid edge"). A grid with other ends, configured by the user, still bounds the estimate.
    """
    xs = unc.curve.xi
    edge = not (float(xs[0]) < xi < float(xs[-1]))
    if (float(grid[0]), float(grid[-1])) != (PAPER_GRID[0], PAPER_GRID[-1]):
        edge = edge or not (grid[0] <= xi <= grid[-1])
    return edge


def _uncertainty(objective: Objective) -> CrossingUncertainty | None:
    """The objective's interval when it has one (the ``"whittle"`` likelihood)."""
    method = getattr(objective, "uncertainty", None)
    if method is None:
        return None
    out = method()
    return out if isinstance(out, CrossingUncertainty) else None

"""Several crossings of one bridge as one joint estimate: their likelihoods summed.

The accelerometer noise of different crossings is independent, so the joint negative
log-likelihood is the sum of the crossings' (each divided by its over-dispersion
``c_j = max(1, ℓ_j,min/n_band)``, so that model error does not buy weight):

    ``L(ξ) = Σ_j (ℓ_j(ξ) − ℓ_j,min) / c_j``.

Crossings whose own data reject the joint value (``2 (ℓ_j(ξ̂) − ℓ_j,min)/(c_j κ_j)`` above the
quantile ``1 − α/N`` of its law, Bonferroni's bound for a family-wise level α = 1 % over the N
crossings; e.g. a crossing whose model does not fit) are left out one at a time, the worst first,
keeping at least half; F(1, ν) replaces χ²₁ when ``κ_j`` is estimated from ν draws. The 90 %
interval is the profile-likelihood set of ``L`` with the threshold scaled by the
information-weighted sandwich factor ``κ̄ = Σ κ_j ℓ_j''/Σ ℓ_j''`` and the Birge ratio
``max(1, Σ_j 2 Δℓ_j/(c_j κ_j) / (N − 1))`` (heterogeneity beyond the noise; Birge 1932).
Measured: ``benchmarks/validate_uncertainty.py`` (README, "Noise and uncertainty").

Offline, :func:`fuse_estimates` takes the estimates of a bag; live, a :class:`Fusion` is fed
each crossing's estimate as it comes and answers the running joint estimate.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.interpolate
from numpy.typing import NDArray

from ..errors import ConfigError
from .combine import CombinedEstimate, combine_estimates
from .estimate import DampingEstimate
from .uncertainty import LikelihoodCurve, curve_minimum, level_interval, lr_quantile, standard_error

__all__ = ["OUTLIER_LEVEL", "Fusion", "FusionOptions", "fuse_curves", "fuse_estimates", "outlier_threshold"]

Float = np.float64

#: Family-wise level of the outlier test: the chance that a fusion of crossings that all agree
#: with the noise model leaves one out.
OUTLIER_LEVEL: float = 0.01


def outlier_threshold(level: float, n: int, kappa_dof: float = math.inf) -> float:
    """The LR statistic above which one of ``n`` crossings is an outlier at family-wise ``level``:
    the quantile ``1 − level/n`` (Bonferroni) of χ²₁, or of F(1, ν) when the crossing's sandwich
    factor is estimated from ν draws (:func:`~.uncertainty.lr_quantile`)."""
    return lr_quantile(kappa_dof, level / max(n, 1))


@dataclass(frozen=True, kw_only=True)
class FusionOptions:
    """Options of the fusion.

    Parameters
    ----------
    ok_width : float
        The joint estimate is ``ok`` when its interval is closed and ``(high − low)/ξ̂`` is at
        most this.
    outlier_level : float
        Family-wise level in (0, 1) of the test that leaves crossings out
        (:func:`outlier_threshold`); 0 keeps every crossing.
    heterogeneity : bool
        Scale the interval by the Birge ratio when the crossings disagree beyond their noise.
    """

    ok_width: float = 0.25
    outlier_level: float = OUTLIER_LEVEL
    heterogeneity: bool = True

    def __post_init__(self) -> None:
        if not 0.0 <= self.outlier_level < 1.0:
            raise ConfigError(f"outlier_level must be in [0, 1) (got {self.outlier_level!r})")


@dataclass(frozen=True)
class FusedCurves:
    """What :func:`fuse_curves` finds: ``damping`` [-], ``interval`` (90 %) [-], ``closed``,
    indices ``used`` and ``outliers`` into the input, ``birge`` (heterogeneity ratio)."""

    damping: float
    interval: tuple[float, float]
    closed: bool
    used: tuple[int, ...]
    outliers: tuple[int, ...]
    birge: float


def _on_grid(curve: LikelihoodCurve, xs: NDArray[Float]) -> NDArray[Float]:
    if curve.xi.shape == xs.shape and np.allclose(curve.xi, xs):
        return curve.nll
    return np.asarray(np.interp(np.log(xs), np.log(curve.xi), curve.nll), dtype=Float)


def fuse_curves(curves: Sequence[LikelihoodCurve], *, options: FusionOptions | None = None) -> FusedCurves:
    """Joint minimum and 90 % interval of several crossings' likelihood curves (module docstring).

    Parameters
    ----------
    curves : sequence of LikelihoodCurve
        At least one; curves on other grids are interpolated onto the first's (in ``ln ξ``).
    options : FusionOptions, optional

    Returns
    -------
    FusedCurves
    """
    opts = options or FusionOptions()
    if not curves:
        raise ValueError("fuse_curves needs at least one curve")
    xs = curves[0].xi
    cur = np.array([_on_grid(c, xs) / c.scale for c in curves])
    kap = np.array([c.kappa for c in curves])
    keep = list(range(len(curves)))
    outliers: list[int] = []
    min_keep = max(1, (len(curves) + 1) // 2)
    level = opts.outlier_level
    limits = np.array(
        [outlier_threshold(level, len(curves), c.kappa_dof) if level > 0 else math.inf for c in curves]
    )
    while True:
        tot = cur[keep].sum(axis=0)
        k, xi, _ = curve_minimum(xs, tot)
        stats = 2.0 * cur[keep, k] / kap[keep]
        worst = int(np.argmax(stats / limits[keep]))
        if stats[worst] > limits[keep][worst] and len(keep) - 1 >= min_keep:
            outliers.append(keep.pop(worst))
            continue
        break
    n = len(keep)
    kk = int(np.clip(k, 1, xs.size - 2))
    du2 = float(np.log(xs[kk + 1] / xs[kk])) ** 2
    curv = np.maximum((cur[keep, kk + 1] - 2.0 * cur[keep, kk] + cur[keep, kk - 1]) / du2, 0.0)
    kappa = float(np.sum(curv * kap[keep]) / np.sum(curv)) if np.sum(curv) > 0 else float(np.mean(kap[keep]))
    birge = float(stats.sum() / (n - 1)) if n > 1 else 1.0
    scale = kappa * (max(1.0, birge) if opts.heterogeneity else 1.0)
    # κ̄ pools the used crossings' draws: the F quantile with their summed degrees of freedom
    thr = 0.5 * lr_quantile(sum(curves[j].kappa_dof for j in keep)) * scale
    if 3 <= k <= xs.size - 4 and tot[k - 2] - tot[k] > thr and tot[k + 2] - tot[k] > thr:
        # a narrow joint interval (many crossings, coarse stored curves): a spline in ln ξ
        u = np.log(xs[k - 3 : k + 4])
        spline = scipy.interpolate.CubicSpline(u, tot[k - 3 : k + 4])
        fine = np.linspace(u[0], u[-1], 1201)
        vals = spline(fine)
        xf = np.exp(fine)
        kf, xi, v_min = curve_minimum(xf, vals)
        lower, upper, _ = level_interval(xf, vals, kf, v_min, thr)
        closed = True
    else:
        lower, upper, closed = level_interval(xs, tot, k, float(tot[k]), thr)
    return FusedCurves(xi, (lower, upper), closed, tuple(keep), tuple(sorted(outliers)), birge)


def fuse_estimates(
    estimates: Sequence[DampingEstimate], *, options: FusionOptions | None = None
) -> CombinedEstimate:
    """One joint estimate of several crossings of one bridge.

    Crossings with a likelihood curve (the ``"whittle"`` objective) and status other than
    ``rejected`` are fused by :func:`fuse_curves` (``low_confidence`` ones too: a wide interval
    still carries information); without any curve this falls back to the median of the ``ok``
    estimates (:func:`~vbi_core.identification.combine.combine_estimates`).

    Returns
    -------
    CombinedEstimate
        ``method="likelihood"``: ``damping`` the joint minimum, ``interval`` its 90 % interval,
        ``std`` the half-width / 1.645, ``n_used`` the crossings fused, ``n_outliers`` those
        left out, ``n_rejected`` the rejected ones plus the outliers, ``estimates`` the
        fused crossings' own estimates, ``spread``/``mean`` over them.
    """
    opts = options or FusionOptions()
    idx = [i for i, e in enumerate(estimates) if e.likelihood is not None and e.status != "rejected"]
    if not idx:
        return combine_estimates(estimates)
    curves = [estimates[i].likelihood for i in idx]
    fused = fuse_curves([c for c in curves if c is not None], options=opts)
    used = [estimates[idx[j]] for j in fused.used]
    vals = np.array([e.damping_refined for e in used])
    med = float(np.median(vals))
    lo, hi = fused.interval
    ok = bool(fused.closed and (hi - lo) / fused.damping <= opts.ok_width)
    return CombinedEstimate(
        damping=fused.damping,
        spread=float(1.4826 * np.median(np.abs(vals - med))),
        mean=float(vals.mean()),
        std=standard_error(lo, hi),
        n_used=len(used),
        n_low_confidence=sum(e.status == "low_confidence" for e in used),
        n_rejected=sum(e.status == "rejected" for e in estimates) + len(fused.outliers),
        estimates=tuple(float(v) for v in vals),
        interval=(lo, hi),
        n_outliers=len(fused.outliers),
        method="likelihood",
        ok=ok,
    )


class Fusion:
    """The running joint estimate of a bridge, crossing by crossing (the live identifier's).

    Examples
    --------
    >>> fusion = Fusion()
    >>> fusion.current().n_used
    0

    Parameters
    ----------
    options : FusionOptions, optional
    max_crossings : int
        Only the most recent crossings are kept (0 = all).
    """

    def __init__(self, *, options: FusionOptions | None = None, max_crossings: int = 0) -> None:
        self.options = options or FusionOptions()
        self.max_crossings = int(max_crossings)
        self._estimates: list[DampingEstimate] = []
        self._current: CombinedEstimate | None = None

    def add(self, estimate: DampingEstimate) -> CombinedEstimate:
        """Add one crossing's estimate and return the updated joint estimate."""
        self._estimates.append(estimate)
        if self.max_crossings > 0:
            del self._estimates[: -self.max_crossings]
        self._current = None
        return self.current()

    def set_options(self, options: FusionOptions) -> None:
        """Fuse with ``options`` from now on (e.g. a new ``ok_width``), the same crossings."""
        if options != self.options:
            self.options, self._current = options, None

    def reset(self) -> None:
        """Forget every crossing (e.g. after the bridge or the configuration changed)."""
        self._estimates.clear()
        self._current = None

    def current(self) -> CombinedEstimate:
        """The joint estimate of the crossings so far (NaN damping before any usable one)."""
        if self._current is None:
            if not self._estimates:
                nan = math.nan
                self._current = CombinedEstimate(nan, nan, nan, nan, 0, 0, 0, method="likelihood")
            else:
                self._current = fuse_estimates(self._estimates, options=self.options)
        return self._current

    def __len__(self) -> int:
        return len(self._estimates)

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

The model-form floor (issue 22, :mod:`.uncertainty`): each crossing's curve enters flattened by
its ``floor`` ``g_j`` (``ℓ_j/(c_j g_j)``: its variance plus ``σ_m²``), so crossings whose
differences are within the model's accuracy are neither outliers of each other nor weighted
by a noise-free sharpness; the statistic ``Δℓ_j`` is read at the refined joint minimum against
the crossing's own true minimum (its curve is zero there), not at the nearest grid sample.
The model error of one vehicle and bridge is common to their crossings, so the joint interval
gets ``σ_m²`` back in full: its variance is widened by ``(1 − Σw_j²/(Σw_j)²) σ_m²`` (``w_j`` the
flattened curves' information; the sum alone would have shrunk ``σ_m²`` to ``σ_m²/N``), so
that it never narrows below ``± z₀.₉₅ σ_m`` of ξ. The configured loads' share ``σ_L``
(:mod:`.load_share`) is common to one vehicle's crossings too: it is added so, as the
information-weighted mean of the crossings' (a common load error moves the joint minimum by
``Σ w_j g_j ε / Σ w_j``). Which crossings enter: :func:`fuse_estimates`
(``ok`` and ``low_confidence``; ``model_mismatch`` and ``rejected`` are left out and counted).
Measured: ``benchmarks/validate_uncertainty.py`` (docs/uncertainty.md).

Offline, :func:`fuse_estimates` takes the estimates of a bag; live, a :class:`Fusion` is fed
each crossing's estimate as it comes and answers the running joint estimate.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy
from numpy.typing import NDArray

from ..errors import ConfigError
from .combine import CombinedEstimate, combine_estimates
from .estimate import DampingEstimate
from .uncertainty import Z_95, LikelihoodCurve, curve_minimum, level_interval, lr_quantile, standard_error

__all__ = [
    "FUSED_STATUSES",
    "OUTLIER_LEVEL",
    "Fusion",
    "FusionOptions",
    "fuse_curves",
    "fuse_estimates",
    "outlier_threshold",
]

Float = np.float64

#: The statuses of the crossings that enter the fusion (:func:`fuse_estimates`).
FUSED_STATUSES: frozenset[str] = frozenset({"ok", "low_confidence"})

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
    # a cubic spline in ln ξ: a sharp minimum between the samples survives it, not a linear one
    spline = scipy.interpolate.CubicSpline(np.log(curve.xi), curve.nll, extrapolate=False)
    out = spline(np.log(xs))
    edge = np.interp(np.log(xs), np.log(curve.xi), curve.nll)
    return np.asarray(np.maximum(np.where(np.isfinite(out), out, edge), 0.0), dtype=Float)


def _local(xs: NDArray[Float], rows: NDArray[Float], k: int) -> tuple[float, NDArray[Float]]:
    """The refined minimum of ``rows.sum(axis=0)`` near sample ``k`` (a cubic spline in ``ln ξ``
    over ±3 samples, 1201 points, parabola-refined) and each row's value there."""
    a, b = max(k - 3, 0), min(k + 4, xs.size)
    if b - a < 3:
        return float(xs[k]), rows[:, k]
    u = np.log(xs[a:b])
    spline = scipy.interpolate.CubicSpline(u, rows[:, a:b], axis=1)
    fine = np.linspace(u[0], u[-1], 1201)
    tot = spline(fine).sum(axis=0)
    _, xi, _ = curve_minimum(np.exp(fine), tot)
    return xi, np.asarray(spline(np.log(xi)), dtype=Float)


def fuse_curves(curves: Sequence[LikelihoodCurve], *, options: FusionOptions | None = None) -> FusedCurves:
    """Joint minimum and 90 % interval of several crossings' likelihood curves (module docstring).

    Parameters
    ----------
    curves : sequence of LikelihoodCurve
        At least one; curves on other grids are interpolated onto the first's (a cubic spline
        in ``ln ξ``).
    options : FusionOptions, optional

    Returns
    -------
    FusedCurves
    """
    opts = options or FusionOptions()
    if not curves:
        raise ValueError("fuse_curves needs at least one curve")
    xs = curves[0].xi
    # each crossing's log-likelihood with its model-form floor (flattened: ``floor``)
    cur = np.array([_on_grid(c, xs) / (c.scale * c.floor) for c in curves])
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
        k = int(np.argmin(tot))
        # each crossing at the refined joint minimum, against its own (true) minimum, 0
        xi, at = _local(xs, cur[keep], k)
        stats = 2.0 * np.maximum(at, 0.0) / kap[keep]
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
    lower, upper, closed = _joint_interval(xs, tot, k, thr)
    # the model-form error is common to the crossings: the flattened curves' sum counts its
    # variance σ_m² as if it shrank with their number; added back (1 − Σw²/(Σw)²) σ_m², w the
    # curves' information (exact for quadratic curves in ln ξ)
    sd_m = max(curves[j].model_sd for j in keep)
    loads = np.array([curves[j].load_sd if math.isfinite(curves[j].load_sd) else 0.0 for j in keep])
    if np.any(loads > 0.0) and np.sum(curv) > 0:  # the loads' error moves ξ̂ by Σ w g ε / Σ w
        sd_m = math.hypot(sd_m, float(np.sum(curv * loads) / np.sum(curv)))
    s = math.log(upper / lower) / (2.0 * Z_95) if upper > lower > 0 else 0.0
    if sd_m > 0.0 and s > 0.0 and n > 1 and np.sum(curv) > 0:
        common = (1.0 - float(np.sum(curv**2) / np.sum(curv) ** 2)) * sd_m**2
        if common > 0.0:
            lower, upper, closed = _joint_interval(xs, tot, k, thr * (1.0 + common / s**2))
    return FusedCurves(xi, (lower, upper), closed, tuple(keep), tuple(sorted(outliers)), birge)


def _joint_interval(xs: NDArray[Float], tot: NDArray[Float], k: int, thr: float) -> tuple[float, float, bool]:
    """The level set ``tot − min ≤ thr`` around sample ``k`` (its true minimum a spline's)."""
    if 3 <= k <= xs.size - 4 and tot[k - 2] - tot[k] > thr and tot[k + 2] - tot[k] > thr:
        # a narrow joint interval (many crossings, sharp curves): a spline in ln ξ
        u = np.log(xs[k - 3 : k + 4])
        spline = scipy.interpolate.CubicSpline(u, tot[k - 3 : k + 4])
        fine = np.linspace(u[0], u[-1], 1201)
        vals = spline(fine)
        xf = np.exp(fine)
        kf, _, v_min = curve_minimum(xf, vals)
        lower, upper, _ = level_interval(xf, vals, kf, v_min, thr)
        return lower, upper, True
    _, _, v_min = curve_minimum(xs, tot)
    return level_interval(xs, tot, k, min(v_min, float(tot[k])), thr)


def fuse_estimates(
    estimates: Sequence[DampingEstimate], *, options: FusionOptions | None = None
) -> CombinedEstimate:
    """One joint estimate of several crossings of one bridge.

    **What enters** (issue 22): the crossings with a likelihood curve (the ``"whittle"``
    objective) and status ``ok`` or ``low_confidence``. A ``low_confidence`` crossing's curve
    is an honest, only wide (or open, or flat) description of its data given the models: it
    still carries information, at its own small weight. A ``model_mismatch`` crossing's curve
    is not: the misfit check found the models do not explain its bridge section, so its curve
    describes the data under a wrong model and its width does not hold that error; the outlier
    test would leave it out only when it disagrees with the others beyond their widths (not a
    wide one, not a majority of them). It is left out and counted, as ``rejected`` ones (no
    curve) are. Without any usable curve this falls back to the median of the ``ok`` estimates
    (:func:`~vbi_core.identification.combine.combine_estimates`, which leaves both out too). The
    live :class:`Fusion` (the identifier node's ``bridge_estimate``) and the offline
    ``combined`` of ``vbi identify`` both come from here.

    Returns
    -------
    CombinedEstimate
        ``method="likelihood"``: ``damping`` the joint minimum, ``interval`` its 90 % interval,
        ``std`` the half-width / 1.645, ``n_used`` the crossings fused, ``n_outliers`` those
        left out by the outlier test, ``n_mismatch`` the ``model_mismatch`` ones, ``n_rejected``
        the rejected and ``model_mismatch`` ones and the outliers, ``estimates`` the
        fused crossings' own estimates, ``spread``/``mean`` over them.
    """
    opts = options or FusionOptions()
    idx = [i for i, e in enumerate(estimates) if e.likelihood is not None and e.status in FUSED_STATUSES]
    if not idx:
        return combine_estimates(estimates)
    curves = [estimates[i].likelihood for i in idx]
    fused = fuse_curves([c for c in curves if c is not None], options=opts)
    used = [estimates[idx[j]] for j in fused.used]
    vals = np.array([e.damping_refined for e in used])
    med = float(np.median(vals))
    lo, hi = fused.interval
    ok = bool(fused.closed and (hi - lo) / fused.damping <= opts.ok_width)
    n_mismatch = sum(e.status == "model_mismatch" for e in estimates)
    return CombinedEstimate(
        damping=fused.damping,
        spread=float(1.4826 * np.median(np.abs(vals - med))),
        mean=float(vals.mean()),
        std=standard_error(lo, hi),
        n_used=len(used),
        n_low_confidence=sum(e.status == "low_confidence" for e in used),
        n_rejected=n_mismatch + sum(e.status == "rejected" for e in estimates) + len(fused.outliers),
        estimates=tuple(float(v) for v in vals),
        interval=(lo, hi),
        n_outliers=len(fused.outliers),
        n_mismatch=n_mismatch,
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

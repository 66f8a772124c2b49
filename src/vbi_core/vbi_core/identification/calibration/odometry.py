"""A smooth front-axle trajectory ``x(t)`` estimated from noisy odometry (issue 14).

Wheel encoders and GNSS report the road distance with centimetre noise, while the vehicle's
true ``x(t)`` is smooth (bounded acceleration and jerk over a crossing of a second or two).
Interpolated linearly, ±1 cm at 100 Hz is a speed jitter of ±1.4 m/s between the samples: it
misplaces the rear wheel against the front one in the profile comparison, biases the
approach-road calibration and, because it inflates the approach-road noise floor as well,
passes the misfit check (25 m bridge, 25 m/s: 2.64 % for ξ = 3 %, ``ok``; ``docs/field-guide.md``).

The estimate is a penalised cubic B-spline (P-spline; Eilers & Marx, *Statistical Science* 11,
1996, 89-121): uniform knots every ``knot_spacing`` seconds, least squares plus ``λ`` times the
squared third differences of the coefficients (≈ ``∫ x‴(t)² dt``, the jerk), whose null space is
the quadratics in ``t``: a constant speed or a constant acceleration (braking) is reproduced
exactly for any ``λ``. ``λ`` is chosen from the data by generalised cross-validation with the
factor γ = 1.4 against undersmoothing (Craven & Wahba, *Numer. Math.* 31, 1979, 377-403;
Kim & Gu, *J. R. Stat. Soc. B* 66, 2004, 337-356): the noise level need not be known.

GCV needs samples with independent noise, so :func:`smooth_positions` takes the odometry
messages themselves (the assembler has them); :func:`smooth_record` first recovers them from an
:class:`~.record.AxleRecord` whose positions are odometry interpolated linearly onto the Imu
stamps (:func:`odometry_nodes`: the kinks of the piecewise-linear positions).
"""

from __future__ import annotations

import math

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from ..._validate import finite_array, non_negative
from ..record import AxleRecord

__all__ = [
    "GCV_GAMMA",
    "ODOMETRY_KNOT_SPACING",
    "noisy_odometry",
    "odometry_nodes",
    "smooth_positions",
    "smooth_record",
]

Float = np.float64

#: Default knot spacing of the odometry P-spline [s]: the finest speed change it can follow
#: (the smoothing itself is chosen by GCV).
ODOMETRY_KNOT_SPACING = 0.05
#: Most knot intervals (a longer record: wider ones).
MAX_INTERVALS = 400
#: Inflation of the fit's degrees of freedom in GCV (Kim & Gu 2004).
GCV_GAMMA = 1.4
#: Smoothing parameters searched, ``λ`` in units of ``∫ x‴² dt`` against the residual sum.
LAMBDAS = np.logspace(-8.0, 12.0, 81)
#: Largest estimated condition of ``BᵀB`` for the one-factorisation GCV (well-posed fits: < 10³).
MAX_CONDITION = 1e6
#: A second difference of the positions above this fraction of the median step is a kink.
KINK_FRACTION = 1e-6


def smooth_positions(
    time: ArrayLike, position: ArrayLike, at: ArrayLike, *, knot_spacing: float = ODOMETRY_KNOT_SPACING
) -> NDArray[Float] | None:
    """The P-spline ``x(t)`` through odometry samples (module doc), evaluated at ``at``.

    Parameters
    ----------
    time : array_like, shape (m,)
        Odometry sample times [s], increasing (relative times are best conditioned).
    position : array_like, shape (m,)
        Road distance at those times [m], with independent noise.
    at : array_like, shape (n,)
        Times at which the trajectory is wanted [s], within ``[time[0], time[-1]]``.
    knot_spacing : float
        Interior knots every ``knot_spacing`` seconds [s] (at most 400 intervals); 0: no
        smoothing.

    Returns
    -------
    ndarray, shape (n,) or None
        The smoothed positions [m]; ``None`` when smoothing is off, there are fewer than 8
        samples or the smoothed trajectory does not increase strictly at ``at`` (the vehicle
        all but stops): the caller keeps its linear interpolation.
    """
    h = non_negative("knot_spacing", knot_spacing)
    t = finite_array("time", time, ndim=1)
    x = finite_array("position", position, ndim=1)
    ta = finite_array("at", at, ndim=1)
    if h == 0.0 or t.size < 8 or t.size != x.size or np.any(np.diff(t) <= 0.0):
        return None
    t0, span = float(t[0]), float(t[-1] - t[0])
    # the quadratic part apart (in the penalty's null space, so the fit is the same): the sums
    # of squares of GCV then have the deviations' size, not the positions'
    quad = np.polynomial.Polynomial.fit(t - t0, x, 2)
    x = x - quad(t - t0)
    n_int = min(max(1, math.ceil(span / h - 1e-9)), MAX_INTERVALS)
    step = span / n_int
    knots = t0 + step * np.arange(-3, n_int + 4)  # uniform, also beyond the ends: D³ c = 0 ⇔ quadratic
    basis = scipy.interpolate.BSpline.design_matrix(t, knots, 3, extrapolate=True)
    btb = (basis.T @ basis).toarray()
    btx = basis.T @ x
    xtx = float(x @ x)
    d3 = np.diff(np.eye(btb.shape[0]), 3, axis=0)
    penalty = d3.T @ d3 / step**5
    coef = _gcv_coefficients(btb, btx, xtx, penalty, t.size)
    if coef is None:
        return None
    out = np.asarray(scipy.interpolate.BSpline(knots, coef, 3)(ta) + quad(ta - t0), dtype=Float)
    if ta.size > 1 and np.any(np.diff(out) <= 0.0):
        return None
    return out


def _gcv_coefficients(
    btb: NDArray[Float], btx: NDArray[Float], xtx: float, penalty: NDArray[Float], m: int
) -> NDArray[Float] | None:
    """The P-spline coefficients at the ``λ`` of :data:`LAMBDAS` minimising GCV (γ
    :data:`GCV_GAMMA`), or None when no ``λ`` leaves residual degrees of freedom.

    Every ``λ`` at once in the Demmler-Reinsch basis (Demmler & Reinsch, *Numer. Math.* 24, 1975,
    375-382; Eilers & Marx 1996, §5): with ``BᵀB = L Lᵀ`` and ``L⁻¹ P L⁻ᵀ = V S Vᵀ``,
    ``(BᵀB + λP)⁻¹ = L⁻ᵀ V (I + λS)⁻¹ Vᵀ L⁻¹``, so with ``z = Vᵀ L⁻¹ Bᵀx`` and ``h = 1/(1 + λs)``
    the fit's degrees of freedom are ``Σ h``, the residual sum ``xᵀx − Σ z² (2h − h²)`` and the
    coefficients ``L⁻ᵀ V (h z)``: one Cholesky factor and one eigen-decomposition instead of two
    solves per ``λ``. A ``BᵀB`` that is not positive definite or is ill-conditioned (fewer samples
    than knots in places; its condition estimated as ``(max Lᵢᵢ / min Lᵢᵢ)²`` above
    :data:`MAX_CONDITION`) falls back to solving each ``λ``.
    """
    try:
        chol = np.linalg.cholesky(btb)
    except np.linalg.LinAlgError:
        return _gcv_coefficients_direct(btb, btx, xtx, penalty, m)
    diag = np.diag(chol)
    if not diag.min() > MAX_CONDITION**-0.5 * diag.max():
        return _gcv_coefficients_direct(btb, btx, xtx, penalty, m)
    li = scipy.linalg.solve_triangular(chol, np.eye(btb.shape[0]), lower=True)  # L⁻¹
    s, v = np.linalg.eigh(li @ penalty @ li.T)
    s = np.maximum(s, 0.0)
    s[:3] = 0.0  # the third differences' null space, the quadratics (ascending: the 3 smallest)
    z = v.T @ (li @ btx)
    h = 1.0 / (1.0 + LAMBDAS[:, None] * s)  # (n_λ, n_coef)
    dof = h.sum(axis=1)
    rss = np.maximum(xtx - (z**2 * (2.0 * h - h**2)).sum(axis=1), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        score = np.where(m - GCV_GAMMA * dof > 0.0, m * rss / (m - GCV_GAMMA * dof) ** 2, np.inf)
    if not np.any(np.isfinite(score)):
        return None
    best = int(np.argmin(score))
    return np.asarray(li.T @ (v @ (h[best] * z)), dtype=Float)


def _gcv_coefficients_direct(
    btb: NDArray[Float], btx: NDArray[Float], xtx: float, penalty: NDArray[Float], m: int
) -> NDArray[Float] | None:
    """:func:`_gcv_coefficients` by two solves per ``λ`` (any ``BᵀB``)."""
    best: tuple[float, NDArray[Float]] | None = None
    for lam in LAMBDAS:
        a = btb + lam * penalty
        try:
            coef = np.linalg.solve(a, btx)
            dof = float(np.trace(np.linalg.solve(a, btb)))
        except np.linalg.LinAlgError:
            continue
        if m - GCV_GAMMA * dof <= 0.0:
            continue
        rss = max(xtx - 2.0 * float(coef @ btx) + float(coef @ btb @ coef), 0.0)  # |x − B c|²
        score = m * rss / (m - GCV_GAMMA * dof) ** 2
        if best is None or score < best[0]:
            best = (score, coef)
    return None if best is None else best[1]


def odometry_nodes(time: ArrayLike, position: ArrayLike) -> tuple[NDArray[Float], NDArray[Float]]:
    """The samples behind positions that are lower-rate odometry interpolated linearly.

    The positions are piecewise linear between the odometry samples: their second differences
    vanish (to rounding) except next to each sample, where the two adjacent lines meet; each
    sample is that intersection. Positions that are not piecewise linear this way (smooth, or
    odometry at the Imu rate) are returned as they are.

    Parameters
    ----------
    time, position : array_like, shape (n,)
        [s], [m].

    Returns
    -------
    time, position : ndarray, shape (k,)
        The odometry samples found, with the first and last sample [s], [m].
    """
    t = finite_array("time", time, ndim=1)
    x = finite_array("position", position, ndim=1)
    if x.size < 16:
        return t, x
    d2 = np.abs(np.diff(x, 2))
    kink = np.flatnonzero(d2 > KINK_FRACTION * float(np.median(np.abs(np.diff(x))))) + 1
    if kink.size == 0 or kink.size > x.size // 4:
        return t, x
    groups = np.split(kink, np.flatnonzero(np.diff(kink) > 1) + 1)
    if len(groups) < 8 or max(g.size for g in groups) > 2:
        return t, x
    tn, xn = [float(t[0])], [float(x[0])]
    for g in groups:
        a, b = int(g[0]), int(g[-1])
        if a < 1 or b > x.size - 2:
            continue
        s_left = (x[a] - x[a - 1]) / (t[a] - t[a - 1])
        s_right = (x[b + 1] - x[b]) / (t[b + 1] - t[b])
        ds = s_left - s_right
        tk = 0.5 * (t[a] + t[b]) if ds == 0.0 else (x[b] - x[a] + s_left * t[a] - s_right * t[b]) / ds
        tk = float(np.clip(tk, t[a], t[b]))
        if tn[-1] < tk < float(t[-1]):
            tn.append(tk)
            xn.append(float(x[a] + s_left * (tk - t[a])))
    tn.append(float(t[-1]))
    xn.append(float(x[-1]))
    return np.asarray(tn), np.asarray(xn)


def smooth_record(record: AxleRecord, *, knot_spacing: float = ODOMETRY_KNOT_SPACING) -> AxleRecord:
    """The record with its positions replaced by the smoothed trajectory: the odometry samples
    recovered (:func:`odometry_nodes`), then :func:`smooth_positions` at the record's times.

    Parameters
    ----------
    record : AxleRecord
        Positions as measured (e.g. odometry interpolated linearly onto the Imu stamps).
    knot_spacing : float
        [s]; 0 returns ``record`` unchanged.

    Returns
    -------
    AxleRecord
        Same accelerations, rate and ``t0``; ``record`` itself when smoothing is off or not
        possible.
    """
    if knot_spacing == 0.0:
        return record
    t = record.elapsed
    tn, xn = odometry_nodes(t, record.position)
    x = smooth_positions(tn, xn, t, knot_spacing=knot_spacing)
    if x is None:
        return record
    return AxleRecord(record.acceleration, x, record.sampling_rate, record.t0)


def noisy_odometry(record: AxleRecord, *, sigma: float, rate: float, seed: int) -> AxleRecord:
    """``record`` as a field odometry would give it (what the smoothing is tested against): its
    positions sampled at ``rate`` [Hz] with N(0, ``sigma`` [m]) noise (seeded), made monotone and
    interpolated linearly onto the Imu stamps; cut at the last odometry sample."""
    rng = np.random.default_rng(seed)
    step = round(record.sampling_rate / rate)
    t = record.elapsed
    t_odom = t[::step]
    x_odom = np.interp(t_odom, t, record.position) + rng.normal(0.0, sigma, t_odom.size)
    x_odom = np.maximum.accumulate(x_odom + np.arange(t_odom.size) * 1e-9)
    n = step * (t_odom.size - 1)
    x = np.interp(t[:n], t_odom, x_odom)
    return AxleRecord(record.acceleration[:n], x, record.sampling_rate, record.t0)

"""Numerical helpers of the calibration and the bridge location: the body integration from rest,
the first-order tyre ODE (eq. 3), 4-point Lagrange resampling and the drift basis that the
variable projection removes."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy
from numpy.typing import NDArray

__all__ = ["cubic_at", "cubic_value", "drift_basis", "first_order", "integrate_body"]

Float = np.float64


def integrate_body(q_acc: NDArray[Float], dt: float) -> tuple[NDArray[Float], NDArray[Float]]:
    """Body displacement and velocity from rest (linear acceleration between samples, as
    :meth:`HalfCar.wheel_motion`); the unknown initial state is a nuisance drift."""
    q_vel = np.concatenate([[np.zeros(2)], np.cumsum(0.5 * dt * (q_acc[1:] + q_acc[:-1]), axis=0)])
    incr = dt * q_vel[:-1] + dt**2 / 6.0 * (q_acc[1:] + 2.0 * q_acc[:-1])
    q = np.concatenate([[np.zeros(2)], np.cumsum(incr, axis=0)])
    return q, q_vel


def first_order(
    k: float, c: float, force: NDArray[Float], dt: float, e0: float | None = None
) -> NDArray[Float]:
    """``e`` of ``c ė + k e = force``, exact for a force linear between samples; ``e[0] = force[0]/k``
    unless ``e0`` is given."""
    a = k / c
    ex = np.exp(-a * dt)
    i0 = (1.0 - ex) / a
    i1 = (dt / a - (1.0 - ex) / a**2) / dt
    u = force / c
    w0 = force[0] / k if e0 is None else e0
    out = np.empty_like(force)
    out[0] = w0
    out[1:] = scipy.signal.lfilter([i1, i0 - i1], [1.0, -ex], u[1:], zi=[ex * w0 + (i0 - i1) * u[0]])[0]
    return out


def cubic_at(y: NDArray[Float], s: NDArray[Float]) -> tuple[NDArray[Float], NDArray[Float]]:
    """4-point Lagrange interpolation of uniformly sampled ``y`` ((n,) or (n, m)) at fractional
    indices ``s`` (in ``[1, n − 3]``), and its derivative per sample."""
    k = np.floor(s).astype(np.intp)
    u = s - k
    if y.ndim == 2:
        u = u[:, None]
    ym1, y0, y1, y2 = y[k - 1], y[k], y[k + 1], y[k + 2]
    val = (
        -u * (u - 1.0) * (u - 2.0) / 6.0 * ym1
        + (u + 1.0) * (u - 1.0) * (u - 2.0) / 2.0 * y0
        - (u + 1.0) * u * (u - 2.0) / 2.0 * y1
        + (u + 1.0) * u * (u - 1.0) / 6.0 * y2
    )
    der = (
        -(3 * u**2 - 6 * u + 2) / 6.0 * ym1
        + (3 * u**2 - 4 * u - 1) / 2.0 * y0
        - (3 * u**2 - 2 * u - 2) / 2.0 * y1
        + (3 * u**2 - 1) / 6.0 * y2
    )
    return val, der


def cubic_value(y: NDArray[Float], s: NDArray[Float], offset: int = 0) -> NDArray[Float]:
    """The value of :func:`cubic_at` alone (bit for bit the same), for ``y`` holding the samples
    from index ``offset`` on (``s`` still indexes the whole record: ``s − offset`` in
    ``[1, len(y) − 3]``)."""
    k = np.floor(s).astype(np.intp)
    u = s - k
    if y.ndim == 2:
        u = u[:, None]
    k -= offset
    if k.size > 1 and k[-1] - k[0] == k.size - 1 and bool(np.all(np.diff(k) == 1)):
        first = int(k[0])  # consecutive (a shift at a steady speed): slices, not gathers
        ym1, y0, y1, y2 = (y[first + j : first + j + k.size] for j in (-1, 0, 1, 2))
    else:
        ym1, y0, y1, y2 = y[k - 1], y[k], y[k + 1], y[k + 2]
    return np.asarray(
        -u * (u - 1.0) * (u - 2.0) / 6.0 * ym1
        + (u + 1.0) * (u - 1.0) * (u - 2.0) / 2.0 * y0
        - (u + 1.0) * u * (u - 2.0) / 2.0 * y1
        + (u + 1.0) * u * (u - 1.0) / 6.0 * y2,
        dtype=Float,
    )


#: The last few drift bases without ``extra`` columns, by their times (the calibrated chain
#: builds the same one for the located wheels' objective and for their position's share).
_BASES: dict[tuple[float, bytes], NDArray[Float]] = {}


def drift_basis(time: NDArray[Float], cutoff: float, extra: Sequence[NDArray[Float]] = ()) -> NDArray[Float]:
    """Orthonormal basis of what the drift projection removes: ``1``, ``t``, the ``extra``
    columns (e.g. the rear wheel's time) and ``cos(π j τ)``, ``j = 1 … ⌊2 T cutoff⌋`` (``τ`` in
    [0, 1] over the duration ``T``). Without ``extra``, the last few are kept (read-only)."""
    if len(extra):
        return _drift_basis(time, cutoff, extra)
    key = (float(cutoff), np.ascontiguousarray(time, dtype=Float).tobytes())
    q = _BASES.get(key)
    if q is None:
        if len(_BASES) >= 4:
            _BASES.pop(next(iter(_BASES)))
        q = _BASES[key] = _drift_basis(time, cutoff, extra)
        q.flags.writeable = False
    return q


def _drift_basis(time: NDArray[Float], cutoff: float, extra: Sequence[NDArray[Float]]) -> NDArray[Float]:
    duration = float(time[-1] - time[0])
    tau = (time - time[0]) / max(duration, 1e-12)
    cols = [np.ones_like(tau), 2.0 * tau - 1.0]
    cols += [(e - e.mean()) / max(float(np.ptp(e)), 1e-12) for e in extra]
    n_cos = int(np.floor(2.0 * duration * cutoff)) if cutoff > 0 else 0
    cols += [np.cos(np.pi * j * tau) for j in range(1, n_cos + 1)]
    a = np.stack(cols, axis=1)
    q, r = np.linalg.qr(a)
    d = np.abs(np.diag(r))
    keep = d > 1e-8 * d.max()
    if not keep.all():
        # a column dependent on the ones before it (the rear wheel's time at a steady speed is
        # the front's plus a constant): its direction in q is rounding noise, and every later
        # column was made orthogonal to that noise too. Dropping it from q alone projected out
        # a different cosine combination for positions 1e-14 m apart, and the approach fit
        # then moved by a standard error (a hostile tester's bag, session 35)
        q, _ = np.linalg.qr(a[:, keep])
    return np.ascontiguousarray(q)

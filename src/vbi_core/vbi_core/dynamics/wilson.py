"""Wilson-θ time integration of linear structural dynamics, step by step and as a fast recurrence.

For ``M a + C v + K u = f(t)`` with constant matrices, one Wilson-θ step is a fixed linear map of
the state ``x = (u, v, a)``::

    x[n+1] = A x[n] + B0 f[n] + B1 f[n+1]

:meth:`WilsonTheta.integrate` evaluates that recurrence either with a plain Python loop over the
steps (``method="loop"``, the textbook algorithm, kept as the reference) or, much faster, by a
complex Schur decomposition of ``A`` that turns it into scalar first-order recurrences evaluated by
:func:`scipy.signal.lfilter` (``method="recurrence"``, the default).

References
----------
E. L. Wilson, I. Farhoomand, K. J. Bathe, "Nonlinear dynamic analysis of complex structures",
Earthquake Eng. Struct. Dyn. 1 (1973) 241-252. K. J. Bathe, *Finite Element Procedures*, 1996,
section 9.2.3 (the integration constants a0..a8 used below).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from .._validate import finite_array, in_closed_interval, positive
from ..errors import DataError

__all__ = ["WILSON_THETA", "LinearRecurrence", "WilsonResult", "WilsonTheta"]

#: The value of θ used by the paper (section 2.3) for unconditional stability.
WILSON_THETA = 1.420815

Float = np.float64
Method = Literal["recurrence", "loop"]


@dataclass(frozen=True)
class WilsonResult:
    """Displacements, velocities and accelerations at every time step.

    Attributes
    ----------
    u, v, a : ndarray, shape (n_steps, n_dof)
        Displacement [m or rad], velocity [m/s] and acceleration [m/s²] at ``t = n dt``.
    """

    u: NDArray[Float]
    v: NDArray[Float]
    a: NDArray[Float]


@dataclass(frozen=True)
class WilsonTheta:
    """The Wilson-θ method with time step ``dt`` [s] and parameter ``theta`` (≥ 1).

    θ = 1 is the linear-acceleration method (conditionally stable); θ ≥ 1.37 is unconditionally
    stable; the paper uses θ = 1.420815.
    """

    dt: float
    theta: float = WILSON_THETA

    def __post_init__(self) -> None:
        positive("dt", self.dt)
        in_closed_interval("theta", self.theta, 1.0, 3.0)

    def _constants(self) -> tuple[float, ...]:
        th, dt = self.theta, self.dt
        tau = th * dt
        a0 = 6.0 / tau**2
        a1 = 3.0 / tau
        a2 = 2.0 * a1
        a3 = tau / 2.0
        a4 = a0 / th
        a5 = -a2 / th
        a6 = 1.0 - 3.0 / th
        a7 = dt / 2.0
        a8 = dt**2 / 6.0
        return a0, a1, a2, a3, a4, a5, a6, a7, a8

    def operator(
        self, m: ArrayLike, c: ArrayLike, k: ArrayLike
    ) -> tuple[NDArray[Float], NDArray[Float], NDArray[Float]]:
        """The step as a linear map ``x[n+1] = A x[n] + B0 f[n] + B1 f[n+1]``, ``x = (u, v, a)``.

        Parameters
        ----------
        m, c, k : array_like, shape (n, n)
            Mass, damping and stiffness matrices.

        Returns
        -------
        A : ndarray, shape (3n, 3n)
        B0, B1 : ndarray, shape (3n, n)
        """
        m_, c_, k_ = _square_matrices(m, c, k)
        n = m_.shape[0]
        a0, a1, a2, a3, a4, a5, a6, a7, a8 = self._constants()
        th, dt = self.theta, self.dt
        eye = np.eye(n)
        khat_inv = np.linalg.inv(k_ + a0 * m_ + a1 * c_)
        # u(t + θΔt) = Pu u + Pv v + Pa a + Q0 f[n] + Q1 f[n+1]   (Bathe 1996, table 9.3)
        pu = khat_inv @ (a0 * m_ + a1 * c_)
        pv = khat_inv @ (a2 * m_ + 2.0 * c_)
        pa = khat_inv @ (2.0 * m_ + a3 * c_)
        q0 = (1.0 - th) * khat_inv
        q1 = th * khat_inv
        # a[n+1] = a4 (u_τ − u) + a5 v + a6 a
        au = a4 * (pu - eye)
        av = a4 * pv + a5 * eye
        aa = a4 * pa + a6 * eye
        # v[n+1] = v + a7 (a[n+1] + a);  u[n+1] = u + dt v + a8 (a[n+1] + 2 a)
        big_a = np.block(
            [
                [eye + a8 * au, dt * eye + a8 * av, a8 * aa + 2.0 * a8 * eye],
                [a7 * au, eye + a7 * av, a7 * aa + a7 * eye],
                [au, av, aa],
            ]
        )
        b_acc0, b_acc1 = a4 * q0, a4 * q1
        b0 = np.vstack([a8 * b_acc0, a7 * b_acc0, b_acc0])
        b1 = np.vstack([a8 * b_acc1, a7 * b_acc1, b_acc1])
        return big_a, b0, b1

    def sdof_operators(
        self, omega: ArrayLike, xi: ArrayLike
    ) -> tuple[NDArray[Float], NDArray[Float], NDArray[Float]]:
        """:meth:`operator` of unit-mass oscillators ``a + 2ξω v + ω² u = f``, vectorised.

        Parameters
        ----------
        omega, xi : array_like, shape (k,)
            Circular frequencies [rad/s] and damping ratios [-].

        Returns
        -------
        A : ndarray, shape (k, 3, 3)
        B0, B1 : ndarray, shape (k, 3)
        """
        om = np.atleast_1d(np.asarray(omega, dtype=float))
        c = 2.0 * np.atleast_1d(np.asarray(xi, dtype=float)) * om
        a0, a1, a2, a3, a4, a5, a6, a7, a8 = self._constants()
        th, dt = self.theta, self.dt
        kinv = 1.0 / (om**2 + a0 + a1 * c)
        au = a4 * (kinv * (a0 + a1 * c) - 1.0)
        av = a4 * kinv * (a2 + 2.0 * c) + a5
        aa = a4 * kinv * (2.0 + a3 * c) + a6
        big_a = np.empty((om.size, 3, 3))
        big_a[:, 0] = np.stack([1.0 + a8 * au, dt + a8 * av, a8 * aa + 2.0 * a8], axis=-1)
        big_a[:, 1] = np.stack([a7 * au, 1.0 + a7 * av, a7 * aa + a7], axis=-1)
        big_a[:, 2] = np.stack([au, av, aa], axis=-1)
        rows = np.array([a8, a7, 1.0])
        b0 = (a4 * (1.0 - th) * kinv)[:, None] * rows
        b1 = (a4 * th * kinv)[:, None] * rows
        return big_a, b0, b1

    def sdof_filters(self, omega: ArrayLike, xi: ArrayLike) -> tuple[NDArray[Float], NDArray[Float]]:
        """Transfer functions load → (displacement, velocity) of unit-mass oscillators.

        From rest with ``f[0] = 0``, the Wilson-θ recurrence of :meth:`sdof_operators` is the
        3rd-order IIR filter ``H(z) = e^T (zI − A)^{-1} (B0 + z B1)``; its coefficients follow from
        the characteristic polynomial of ``A`` and the Faddeev–LeVerrier form of the adjugate,
        ``adj(zI − A) = z² I + z (A − tr A I) + (A² − tr A · A + c₁ I)``. Use with
        :func:`scipy.signal.lfilter` (the direct form is accurate to ~1e-11 here).

        Returns
        -------
        b : ndarray, shape (k, 2, 4)
            Numerators in powers of ``z^-1`` for the displacement (row 0) and velocity (row 1).
        a : ndarray, shape (k, 4)
            Common denominator ``[1, −tr A, c₁, −det A]``.
        """
        return filters_from_operators(*self.sdof_operators(omega, xi))

    def recurrence(self, m: ArrayLike, c: ArrayLike, k: ArrayLike) -> LinearRecurrence:
        """:class:`LinearRecurrence` of :meth:`operator`, on the state ``(u, v Δt, a Δt²)``."""
        big_a, b0, b1 = self.operator(m, c, k)
        n = big_a.shape[0] // 3
        scale = np.repeat([1.0, 1.0 / self.dt, 1.0 / self.dt**2], n)
        return LinearRecurrence(big_a, b0, b1, scale=scale)

    def integrate(
        self,
        m: ArrayLike,
        c: ArrayLike,
        k: ArrayLike,
        f: ArrayLike,
        u0: ArrayLike | None = None,
        v0: ArrayLike | None = None,
        *,
        a0: ArrayLike | None = None,
        method: Method = "recurrence",
    ) -> WilsonResult:
        """Integrate ``M a + C v + K u = f(t)`` from ``(u0, v0)`` over the samples of ``f``.

        Parameters
        ----------
        m, c, k : array_like, shape (n, n)
            Mass [kg], damping [N s/m] and stiffness [N/m] matrices (any consistent units).
        f : array_like, shape (n_steps, n)
            Load at ``t = i dt`` [N].
        u0, v0 : array_like, shape (n,), optional
            Initial displacement and velocity (default zero).
        a0 : array_like, shape (n,), optional
            Initial acceleration; default from the equation of motion at ``t = 0``.
        method : {"recurrence", "loop"}
            ``"recurrence"``: fast path (Schur + ``lfilter``); ``"loop"``: the textbook algorithm,
            one Python iteration per step, the reference for the fast path.

        Returns
        -------
        WilsonResult
        """
        m_, c_, k_ = _square_matrices(m, c, k)
        n = m_.shape[0]
        f_ = finite_array("f", f)
        if f_.ndim == 1 and n == 1:
            f_ = f_[:, None]
        if f_.ndim != 2 or f_.shape[1] != n or f_.shape[0] < 1:
            raise DataError(f"f must have shape (n_steps, {n}) (got {f_.shape})")
        u_init = np.zeros(n) if u0 is None else finite_array("u0", u0, ndim=1)
        v_init = np.zeros(n) if v0 is None else finite_array("v0", v0, ndim=1)
        if u_init.shape != (n,) or v_init.shape != (n,):
            raise DataError(f"u0 and v0 must have shape ({n},)")
        if a0 is None:
            a_init = np.linalg.solve(m_, f_[0] - c_ @ v_init - k_ @ u_init)
        else:
            a_init = finite_array("a0", a0, ndim=1)
        if method == "loop":
            return self._loop(m_, c_, k_, f_, u_init, v_init, a_init)
        if method != "recurrence":
            raise DataError(f"method must be 'recurrence' or 'loop' (got {method!r})")
        x0 = np.concatenate([u_init, v_init, a_init])
        x = self.recurrence(m_, c_, k_).run(f_, x0)
        return WilsonResult(u=x[:, :n], v=x[:, n : 2 * n], a=x[:, 2 * n :])

    def _loop(
        self,
        m: NDArray[Float],
        c: NDArray[Float],
        k: NDArray[Float],
        f: NDArray[Float],
        u0: NDArray[Float],
        v0: NDArray[Float],
        acc0: NDArray[Float],
    ) -> WilsonResult:
        a0, a1, a2, a3, a4, a5, a6, a7, a8 = self._constants()
        th, dt = self.theta, self.dt
        khat = k + a0 * m + a1 * c
        lu, piv = scipy.linalg.lu_factor(khat)
        n_steps = f.shape[0]
        u = np.empty_like(f)
        v = np.empty_like(f)
        acc = np.empty_like(f)
        u[0], v[0], acc[0] = u0, v0, acc0
        for i in range(n_steps - 1):
            ui, vi, ai = u[i], v[i], acc[i]
            rhat = (
                f[i]
                + th * (f[i + 1] - f[i])
                + m @ (a0 * ui + a2 * vi + 2.0 * ai)
                + c @ (a1 * ui + 2.0 * vi + a3 * ai)
            )
            u_tau = scipy.linalg.lu_solve((lu, piv), rhat)
            acc[i + 1] = a4 * (u_tau - ui) + a5 * vi + a6 * ai
            v[i + 1] = vi + a7 * (acc[i + 1] + ai)
            u[i + 1] = ui + dt * vi + a8 * (acc[i + 1] + 2.0 * ai)
        return WilsonResult(u=u, v=v, a=acc)


class LinearRecurrence:
    """Fast evaluation of ``x[n+1] = A x[n] + B0 f[n] + B1 f[n+1]`` for all ``n``.

    ``A = Z T Z^H`` (complex Schur, ``T`` upper triangular, ``Z`` unitary); in ``y = Z^H x`` the
    components are solved from the last to the first, each a scalar first-order recurrence
    ``y_k[n+1] = T_kk y_k[n] + s_k[n]`` evaluated by :func:`scipy.signal.lfilter`. The unitary
    transform keeps this well conditioned where eigenvalues nearly coincide. The decomposition is
    done once, so one instance serves many load histories.

    Parameters
    ----------
    a : ndarray, shape (m, m)
    b0, b1 : ndarray, shape (m, p)
    scale : ndarray, shape (m,), optional
        Typical magnitude of each state component; the recurrence runs on ``x / scale``. States
        of mixed units (displacement, velocity, acceleration) need it: without it the unitary
        transform mixes them and the small ones lose their relative precision.
    """

    def __init__(
        self,
        a: NDArray[Float],
        b0: NDArray[Float],
        b1: NDArray[Float],
        *,
        scale: NDArray[Float] | None = None,
    ) -> None:
        s = np.ones(a.shape[0]) if scale is None else np.asarray(scale, dtype=float)
        self._scale = s
        a_s = a * (s[None, :] / s[:, None])
        t, z = scipy.linalg.schur(np.asarray(a_s, dtype=complex), output="complex")
        self._t = t
        self._z = z
        self._zh = z.conj().T
        self._g0 = (self._zh @ (b0 / s[:, None])).T
        self._g1 = (self._zh @ (b1 / s[:, None])).T

    @property
    def size(self) -> int:
        """State dimension ``m``."""
        return int(self._t.shape[0])

    def run(self, f: NDArray[Float], x0: NDArray[Float]) -> NDArray[Float]:
        """States for loads ``f`` (n_steps, p) from ``x0`` (m,); returns (n_steps, m)."""
        n_steps = f.shape[0]
        m = self.size
        out = np.empty((n_steps, m))
        out[0] = x0
        if n_steps == 1:
            return out
        # component-major layout (m, n_steps): every row operation is contiguous
        h = self._g0.T @ f[:-1].T + self._g1.T @ f[1:].T
        y0 = self._zh @ (x0 / self._scale)
        y = np.empty((m, n_steps - 1), dtype=complex)
        t = self._t
        for kk in range(m - 1, -1, -1):
            s = h[kk]
            if kk + 1 < m:
                prev = np.concatenate([y0[kk + 1 :, None], y[kk + 1 :, :-1]], axis=1)  # y[n] for n < N-1
                s = s + t[kk, kk + 1 :] @ prev
            lam = t[kk, kk]
            y[kk] = scipy.signal.lfilter([1.0], [1.0, -lam], s, zi=[lam * y0[kk]])[0]
        out[1:] = (self._z @ y).real.T * self._scale
        return out


def filters_from_operators(
    big_a: NDArray[Float], b0: NDArray[Float], b1: NDArray[Float]
) -> tuple[NDArray[Float], NDArray[Float]]:
    """IIR filters (displacement, velocity rows) of batched 3-state recurrences from rest.

    ``H(z) = e^T (zI − A)^{-1} (B0 + z B1)`` with the characteristic polynomial of ``A`` as
    denominator and the Faddeev–LeVerrier adjugate
    ``adj(zI − A) = z² I + z (A − tr A I) + (A² − tr A · A + c₁ I)`` in the numerator.

    Parameters
    ----------
    big_a : ndarray, shape (k, 3, 3)
    b0, b1 : ndarray, shape (k, 3)

    Returns
    -------
    b : ndarray, shape (k, 2, 4)
    a : ndarray, shape (k, 4)
    """
    eye = np.eye(3)
    tr = np.trace(big_a, axis1=1, axis2=2)
    a2 = big_a @ big_a
    c1 = 0.5 * (tr**2 - np.trace(a2, axis1=1, axis2=2))
    m1 = big_a - tr[:, None, None] * eye
    m2 = a2 - tr[:, None, None] * big_a + c1[:, None, None] * eye
    num = np.empty((big_a.shape[0], 2, 4))
    for row in (0, 1):
        num[:, row, 0] = b1[:, row]
        num[:, row, 1] = b0[:, row] + np.einsum("kj,kj->k", m1[:, row], b1)
        num[:, row, 2] = np.einsum("kj,kj->k", m1[:, row], b0) + np.einsum("kj,kj->k", m2[:, row], b1)
        num[:, row, 3] = np.einsum("kj,kj->k", m2[:, row], b0)
    den = np.stack([np.ones_like(tr), -tr, c1, -np.linalg.det(big_a)], axis=-1)
    return num, den


def _square_matrices(
    m: ArrayLike, c: ArrayLike, k: ArrayLike
) -> tuple[NDArray[Float], NDArray[Float], NDArray[Float]]:
    mats = []
    for name, val in (("M", m), ("C", c), ("K", k)):
        arr = finite_array(name, np.atleast_2d(np.asarray(val, dtype=float)))
        mats.append(arr)
    n = mats[0].shape[0]
    for name, arr in zip("MCK", mats, strict=True):
        if arr.shape != (n, n):
            raise DataError(f"{name} must be square of size {n} (got {arr.shape})")
    return mats[0], mats[1], mats[2]

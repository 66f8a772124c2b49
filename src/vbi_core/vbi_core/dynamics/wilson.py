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
import scipy
from numpy.typing import ArrayLike, NDArray

from .._validate import finite_array, in_closed_interval, positive
from ..errors import DataError
from .recurrence import LinearStepIntegrator, register_integrator, square_matrices

__all__ = ["WILSON_THETA", "WilsonResult", "WilsonTheta"]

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
class WilsonTheta(LinearStepIntegrator):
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
        m_, c_, k_ = square_matrices(m, c, k)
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
        m_, c_, k_ = square_matrices(m, c, k)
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


register_integrator("wilson", lambda dt, theta=WILSON_THETA, **_: WilsonTheta(dt, theta))

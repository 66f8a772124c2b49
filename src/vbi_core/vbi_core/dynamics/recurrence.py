"""The fast path shared by the linear step-by-step integrators, and their registry.

A step of Wilson-θ, Newmark or any other linear multistep-free method applied to
``M a + C v + K u = f`` with constant matrices is a fixed linear map of the state ``x = (u, v, a)``::

    x[n+1] = A x[n] + B0 f[n] + B1 f[n+1]

An integrator only has to supply ``A, B0, B1`` (:meth:`LinearStepIntegrator.operator` and its
unit-mass oscillator form :meth:`~LinearStepIntegrator.sdof_operators`); the base class turns
them into a :class:`LinearRecurrence` (complex Schur form, scalar first-order recurrences by
:func:`scipy.signal.lfilter`) and into 3rd-order IIR filters per mode. Integrators register a
factory ``(dt, theta) -> integrator`` under a name (``"wilson"``, ``"newmark"``) with
:func:`register_integrator`; the scenario's ``integrator`` key selects one.

Examples
--------
>>> from vbi_core.dynamics.recurrence import make_integrator
>>> make_integrator("newmark", 1e-3).dt
0.001
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from .._validate import finite_array
from ..errors import ConfigError, DataError

__all__ = [
    "INTEGRATORS",
    "LinearRecurrence",
    "LinearStepIntegrator",
    "filters_from_operators",
    "make_integrator",
    "register_integrator",
    "square_matrices",
]

Float = np.float64


class LinearStepIntegrator(ABC):
    """A one-step integrator whose step is the linear map ``x[n+1] = A x[n] + B0 f[n] + B1 f[n+1]``.

    Subclasses provide ``dt`` [s], :meth:`operator` and :meth:`sdof_operators`.
    """

    dt: float

    @abstractmethod
    def operator(
        self, m: ArrayLike, c: ArrayLike, k: ArrayLike
    ) -> tuple[NDArray[Float], NDArray[Float], NDArray[Float]]:
        """``A`` (3n, 3n), ``B0``, ``B1`` (3n, n) of one step for mass, damping, stiffness (n, n)."""

    @abstractmethod
    def sdof_operators(
        self, omega: ArrayLike, xi: ArrayLike
    ) -> tuple[NDArray[Float], NDArray[Float], NDArray[Float]]:
        """:meth:`operator` of unit-mass oscillators ``a + 2ξω v + ω² u = f``: shapes (k, 3, 3),
        (k, 3), (k, 3) for circular frequencies ``omega`` [rad/s] and damping ratios ``xi``."""

    def sdof_filters(self, omega: ArrayLike, xi: ArrayLike) -> tuple[NDArray[Float], NDArray[Float]]:
        """Transfer functions load → (displacement, velocity) of unit-mass oscillators.

        From rest with ``f[0] = 0``, the recurrence of :meth:`sdof_operators` is the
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


IntegratorFactory = Callable[..., LinearStepIntegrator]

#: Registered integrators: name → factory ``(dt [s], **options) -> integrator``.
INTEGRATORS: dict[str, IntegratorFactory] = {}


def register_integrator(name: str, factory: IntegratorFactory) -> None:
    """Register ``factory(dt, **options)`` under ``name``; a factory ignores the options it does
    not know (the scenario passes ``theta``, Wilson's parameter, to every integrator)."""
    if not name or name in INTEGRATORS:
        raise ConfigError(f"integrator name {name!r} is empty or already registered")
    INTEGRATORS[name] = factory


def make_integrator(name: str, dt: float, **options: float) -> LinearStepIntegrator:
    """The integrator registered as ``name`` with time step ``dt`` [s] and its ``options``."""
    try:
        factory = INTEGRATORS[name]
    except KeyError as err:
        raise ConfigError(
            f"integrator must be one of {', '.join(map(repr, INTEGRATORS))} (got {name!r})"
        ) from err
    return factory(dt, **options)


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


def square_matrices(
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

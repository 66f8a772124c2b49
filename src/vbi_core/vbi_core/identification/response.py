"""Step 4 of the identification: the FE beam's displacement under each wheel for the measured
contact forces moving with the wheels, for any damping ratio (Wilson-θ, modal; the modes above
``n_modes`` by their static response, the mode-acceleration method)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy
from numpy.typing import NDArray

from ..dynamics.wilson import WilsonTheta
from ..models.bridge import Bridge
from ..models.fe_beam import FEBeam
from .inversion import ProfileInversion
from .options import IdentificationOptions

__all__ = ["BridgeResponse", "fe_beam", "wheel_loads"]

Float = np.float64


@lru_cache(maxsize=16)
def fe_beam(bridge: Bridge) -> FEBeam:
    """FE model and modes of a bridge model, kept for the next crossing of the same bridge."""
    return FEBeam(bridge)


class BridgeResponse:
    """Step 4 for one beam model: ``w_b,i`` under the measured forces for any damping ratio."""

    def __init__(self, inv: ProfileInversion, bridge: Bridge, options: IdentificationOptions) -> None:
        self.beam = beam = fe_beam(bridge)
        self.inv = inv
        self.wilson = WilsonTheta(inv.dt, options.theta)
        # the beam is loaded from the first sample at which a wheel is on it; before, at rest
        on = (inv.x >= 0.0) & (inv.x <= bridge.span)
        self.start = max(int(np.flatnonzero(on.any(axis=1))[0]) - 1, 0)
        x = inv.x[self.start :]
        self._on = on[self.start :]  # a wheel on the beam, (n', 2)
        #: circular frequencies of the modes [rad/s]
        self.omega = np.asarray(beam.circular_frequencies, dtype=float)
        n_all = self.omega.size
        self.n_dyn = nd = n_all if options.n_modes == 0 else min(options.n_modes, n_all)
        # the dynamic modes under the wheels, mode-major (n_dyn, n'): contiguous rows for lfilter;
        #: the higher modes by their static response p_j / ω_j² (mode-acceleration method), through
        #: the flexibility between the wheels' positions G_ik = Σ_{j>n_dyn} φ_j(x_i) φ_j(x_k) / ω_j²,
        #: (n', 2, 2) [m/N] (:meth:`FEBeam.moving_loads`)
        self.phi_dynamic, self.flex_high = beam.moving_loads(x, nd)
        self._unit_xi = beam.modal_damping_ratios / bridge.damping_ratio  # ξ_j = ξ · c_j (Rayleigh)
        self._set_forces(inv.contact_force)

    def _set_forces(self, contact_force: NDArray[Float]) -> None:
        """Modal forces of the dynamic modes and the higher modes' static displacement under the
        wheels for contact forces (..., n, 2) [N] (zero while a wheel is off the beam)."""
        forces = np.asarray(contact_force, dtype=float)[..., self.start :, :] * self._on
        self.modal_force, self.w_static_high = wheel_loads(forces, self.phi_dynamic, self.flex_high)

    def _copy(self) -> BridgeResponse:
        """A shallow copy without the objectives' state kept on this response (``RError.of``):
        it belongs to this response's forces and stiffness, which the copy's caller changes."""
        other = object.__new__(BridgeResponse)
        other.__dict__.update(self.__dict__)
        other.__dict__.pop("_r_error_state", None)
        return other

    def with_forces(self, contact_force: NDArray[Float]) -> BridgeResponse:
        """The same beam and wheel positions under other contact forces (..., n, 2) [N], e.g. a
        noise record's (the bootstrap of :mod:`~vbi_core.identification.likelihood`); the mode
        shapes under the wheels are reused, not recomputed. With leading axes (several records)
        only :meth:`modal_histories` and the static response ``w_static_high`` are defined."""
        other = self._copy()
        other._set_forces(contact_force)
        return other

    def with_stiffness(self, factor: float) -> BridgeResponse:
        """The same beam with every ``EJ`` multiplied by ``factor`` (the mass unchanged): the
        mass-normalised mode shapes and the modal damping ratios stay, each ``ω_j`` becomes
        ``√factor ω_j`` and the higher modes' static response ``1/factor`` of itself. Equal to
        ``BridgeResponse`` of the scaled bridge, without its eigen-solution and mode shapes."""
        if not factor > 0.0:
            raise ValueError(f"factor must be > 0 (got {factor!r})")
        other = self._copy()
        other.omega = self.omega * np.sqrt(factor)
        other.flex_high = self.flex_high / factor
        other.w_static_high = self.w_static_high / factor
        return other

    def window(self, inv: ProfileInversion, offset: int) -> BridgeResponse:
        """The same beam for ``inv``, the inversion of a part of this response's record that starts
        ``offset`` samples later, no later than the sample before the first wheel enters (e.g. a
        bootstrap noise record, :func:`~vbi_core.identification.likelihood.bridge_window`); the
        mode shapes under the wheels are reused. Use :meth:`with_forces` for its forces."""
        if not 0 <= offset <= self.start or offset + inv.x.shape[0] <= self.start:
            raise ValueError(f"window at {offset} does not contain the entrance (sample {self.start})")
        other = self._copy()
        other.inv = inv
        other.start = self.start - offset
        m = inv.x.shape[0] - other.start
        other.phi_dynamic = [p[:, :m] for p in self.phi_dynamic]
        other.flex_high = self.flex_high[:m]
        other._on = self._on[:m]
        other._set_forces(inv.contact_force)
        return other

    def modal_histories(self, xis: NDArray[Float], length: int | None = None) -> NDArray[Float]:
        """Displacements of the dynamic modes for each damping ratio, (..., len(xis), n_dyn, n')
        (the leading axes of the forces, :meth:`with_forces`); ``length``: the first so many of
        the n' samples only (the same values: the recurrence is causal)."""
        nd = self.n_dyn
        om = np.tile(self.omega[:nd], xis.size)
        num, den = self.wilson.sdof_filters(om, np.outer(xis, self._unit_xi[:nd]).ravel())
        force = self.modal_force if length is None else self.modal_force[..., :length]
        q = np.empty((*force.shape[:-2], xis.size, nd, force.shape[-1]))
        for g in range(xis.size):
            for j in range(nd):
                k = g * nd + j
                q[..., g, j, :] = scipy.signal.lfilter(num[k, 0], den[k], force[..., j, :], axis=-1)
        return q

    def displacement(self, xi: float) -> NDArray[Float]:
        """``w_b,i`` (n, 2) [m] for damping ratio ``xi``."""
        q = self.modal_histories(np.array([xi]))[0]
        out = np.zeros((self.inv.x.shape[0], 2))
        out[self.start :] = self.w_static_high
        for i, p in enumerate(self.phi_dynamic):
            out[self.start :, i] += np.einsum("mn,mn->n", p, q)
        return out

    def static_displacement(self) -> NDArray[Float]:
        """Quasi-static ``w_b,i`` (every mode by ``p_j / ω_j²``), (n, 2) [m]."""
        nd = self.n_dyn
        q = self.modal_force / self.omega[:nd, None] ** 2  # the dynamic modes' static part
        out = np.zeros((self.inv.x.shape[0], 2))
        out[self.start :] = self.w_static_high
        for i, p in enumerate(self.phi_dynamic):
            out[self.start :, i] += np.einsum("mn,mn->n", p, q)
        return out


def wheel_loads(
    forces: NDArray[Float], phi_dynamic: list[NDArray[Float]], flex_high: NDArray[Float]
) -> tuple[NDArray[Float], NDArray[Float]]:
    """What the wheels' forces do to the beam: the modal forces of the dynamic modes, (..., n_dyn, n)
    [N], and the higher modes' static displacement under the wheels, (..., n, 2) [m].

    Parameters
    ----------
    forces : ndarray, shape (..., n, 2)
        Contact forces pressing down [N], zero while a wheel is off the beam.
    phi_dynamic : list of 2 ndarrays, shape (n_dyn, n)
        The dynamic modes under each wheel (:meth:`FEBeam.moving_loads`).
    flex_high : ndarray, shape (n, 2, 2)
        The higher modes' flexibility between the wheels [m/N].
    """
    f0, f1 = forces[..., 0], forces[..., 1]
    p1, p2 = phi_dynamic
    modal_force = -(forces[..., None, :, 0] * p1 + forces[..., None, :, 1] * p2)
    g = flex_high  # 2 × 2 per sample, written out: einsum is 10× slower with leading axes
    static = -np.stack([g[:, i, 0] * f0 + g[:, i, 1] * f1 for i in range(2)], axis=-1)
    return modal_force, static

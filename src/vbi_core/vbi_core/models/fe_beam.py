"""Finite-element model of a simply supported Euler-Bernoulli beam and its modes (paper 2.2).

Hermite cubic elements with 4 DOF each (deflection and rotation at both nodes) and consistent
mass; the supports fix the deflection at both ends. Rayleigh damping ``C = αM + βK`` gives the
same ratio ξ in modes 1 and 2 (paper eq. 7).

Vertical displacements are positive **up**; a wheel load ``R`` (positive pressing down) enters
the load vector as ``-R N(x)^T``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from .bridge import Bridge

__all__ = ["FEBeam"]

Float = np.float64


@dataclass(frozen=True, eq=False)
class FEBeam:
    """Finite-element model of a :class:`Bridge` with its modal decomposition.

    The free DOFs are ordered node by node (deflection, rotation), without the two constrained
    end deflections.
    """

    bridge: Bridge

    @property
    def element_length(self) -> float:
        """Element length [m]."""
        return self.bridge.span / self.bridge.n_elements

    @cached_property
    def _matrices(self) -> tuple[NDArray[Float], NDArray[Float]]:
        b = self.bridge
        ne, le = b.n_elements, self.element_length
        ke = (b.flexural_rigidity / le**3) * np.array(
            [
                [12.0, 6 * le, -12.0, 6 * le],
                [6 * le, 4 * le**2, -6 * le, 2 * le**2],
                [-12.0, -6 * le, 12.0, -6 * le],
                [6 * le, 2 * le**2, -6 * le, 4 * le**2],
            ]
        )
        me = (b.mass_per_length * le / 420.0) * np.array(
            [
                [156.0, 22 * le, 54.0, -13 * le],
                [22 * le, 4 * le**2, 13 * le, -3 * le**2],
                [54.0, 13 * le, 156.0, -22 * le],
                [-13 * le, -3 * le**2, -22 * le, 4 * le**2],
            ]
        )
        n_full = 2 * (ne + 1)
        k = np.zeros((n_full, n_full))
        m = np.zeros((n_full, n_full))
        for e in range(ne):
            sl = slice(2 * e, 2 * e + 4)
            k[sl, sl] += ke
            m[sl, sl] += me
        free = self.free_dofs
        return m[np.ix_(free, free)], k[np.ix_(free, free)]

    @cached_property
    def free_dofs(self) -> NDArray[np.intp]:
        """Indices of the free DOFs among the ``2 (n_elements + 1)`` nodal DOFs."""
        n_full = 2 * (self.bridge.n_elements + 1)
        return np.setdiff1d(np.arange(n_full), [0, n_full - 2])

    @property
    def mass_matrix(self) -> NDArray[Float]:
        """Consistent mass matrix ``M_b`` of the free DOFs [kg, kg m, kg m²]."""
        return self._matrices[0]

    @property
    def stiffness_matrix(self) -> NDArray[Float]:
        """Stiffness matrix ``K_b`` of the free DOFs."""
        return self._matrices[1]

    @cached_property
    def _modes(self) -> tuple[NDArray[Float], NDArray[Float]]:
        w2, phi = scipy.linalg.eigh(self.stiffness_matrix, self.mass_matrix)
        return np.sqrt(w2), phi

    @property
    def circular_frequencies(self) -> NDArray[Float]:
        """FE natural circular frequencies ω_j [rad/s], ascending, shape (n_dof,)."""
        return self._modes[0]

    @property
    def mode_shapes(self) -> NDArray[Float]:
        """Mass-normalised mode shapes Φ (``Φ^T M Φ = I``), shape (n_dof, n_dof)."""
        return self._modes[1]

    def natural_frequencies(self) -> NDArray[Float]:
        """FE natural frequencies [Hz], ascending."""
        return self.circular_frequencies / (2.0 * np.pi)

    @property
    def rayleigh_coefficients(self) -> tuple[float, float]:
        """``(α, β)`` with ``α = 2ξω1ω2/(ω1+ω2)``, ``β = 2ξ/(ω1+ω2)`` (paper section 2.2)."""
        w1, w2 = self.circular_frequencies[:2]
        xi = self.bridge.damping_ratio
        return 2.0 * xi * w1 * w2 / (w1 + w2), 2.0 * xi / (w1 + w2)

    @property
    def damping_matrix(self) -> NDArray[Float]:
        """Rayleigh damping matrix ``C_b = α M_b + β K_b`` (paper eq. 7)."""
        alpha, beta = self.rayleigh_coefficients
        return alpha * self.mass_matrix + beta * self.stiffness_matrix

    @property
    def modal_damping_ratios(self) -> NDArray[Float]:
        """``ξ_j = α/(2ω_j) + β ω_j/2`` of every mode."""
        alpha, beta = self.rayleigh_coefficients
        w = self.circular_frequencies
        return alpha / (2.0 * w) + beta * w / 2.0

    def shape_functions(self, x: ArrayLike) -> tuple[NDArray[np.intp], NDArray[Float], NDArray[Float]]:
        """Hermite shape functions at positions ``x`` along the beam.

        Parameters
        ----------
        x : array_like, shape (n,)
            Positions [m]; points outside ``[0, L]`` get zero shape functions.

        Returns
        -------
        dofs : ndarray of int, shape (n, 4)
            Free-DOF index of each element DOF, ``-1`` where the DOF is constrained.
        n, dn : ndarray, shape (n, 4)
            ``N(x)`` and ``dN/dx`` of the element containing each point.
        """
        xs = np.asarray(x, dtype=float)
        ne, le = self.bridge.n_elements, self.element_length
        on = (xs >= 0.0) & (xs <= self.bridge.span)
        e = np.clip(np.floor(xs / le).astype(np.intp), 0, ne - 1)
        s = np.where(on, xs / le - e, 0.0)
        s2, s3 = s * s, s * s * s
        n = np.stack([1 - 3 * s2 + 2 * s3, le * (s - 2 * s2 + s3), 3 * s2 - 2 * s3, le * (s3 - s2)], axis=-1)
        dn = np.stack(
            [(-6 * s + 6 * s2) / le, 1 - 4 * s + 3 * s2, (6 * s - 6 * s2) / le, 3 * s2 - 2 * s], axis=-1
        )
        n[~on] = 0.0
        dn[~on] = 0.0
        full_to_free = -np.ones(2 * (ne + 1), dtype=np.intp)
        full_to_free[self.free_dofs] = np.arange(self.free_dofs.size)
        dofs = full_to_free[2 * e[:, None] + np.arange(4)]
        return dofs, n, dn

    def interpolation_matrix(self, x: ArrayLike) -> tuple[NDArray[Float], NDArray[Float]]:
        """Dense ``N(x)`` and ``N'(x)`` on the free DOFs, shapes (n, n_dof): ``w(x) = N u``."""
        dofs, n, dn = self.shape_functions(x)
        nd = self.mass_matrix.shape[0]
        out_n = np.zeros((dofs.shape[0], nd + 1))  # last column collects the constrained DOFs
        out_dn = np.zeros((dofs.shape[0], nd + 1))
        rows = np.arange(dofs.shape[0])[:, None]
        out_n[rows, dofs] = n  # the 4 DOFs of an element are distinct: plain assignment
        out_dn[rows, dofs] = dn
        return out_n[:, :nd], out_dn[:, :nd]

    def modal_interpolation(self, x: ArrayLike) -> tuple[NDArray[Float], NDArray[Float]]:
        """Mode shapes and their slopes at ``x``: ``(N Φ, N' Φ)``, shapes (n, n_modes)."""
        dofs, n, dn = self.shape_functions(x)
        rows = self._mode_rows(dofs)
        return np.einsum("na,nam->nm", n, rows), np.einsum("na,nam->nm", dn, rows)

    def _mode_rows(self, dofs: NDArray[np.intp], n_modes: int | None = None) -> NDArray[Float]:
        """The rows of Φ at each point's 4 element DOFs, (n, 4, n_modes), zero where constrained:
        ``N`` has 4 non-zeros per row, so ``N Φ`` is a gather, not a dense product."""
        modes = self.mode_shapes[:, :n_modes]
        phi = np.vstack([modes, np.zeros((1, modes.shape[1]))])  # index −1: constrained
        return np.asarray(phi[dofs], dtype=Float)

    def moving_loads(self, x: NDArray[Float], n_modes: int) -> tuple[list[NDArray[Float]], NDArray[Float]]:
        """What loads moving along the beam need: the first ``n_modes`` mode shapes under each
        load and the static flexibility of the others between the loads.

        Parameters
        ----------
        x : ndarray, shape (n, k)
            Positions of ``k`` loads at ``n`` instants [m] (outside ``[0, L]``: off the beam).
        n_modes : int
            Modes kept dynamic.

        Returns
        -------
        phi : list of k ndarrays, shape (n_modes, n)
            ``φ_j(x_i)``, mode-major (contiguous rows).
        flex : ndarray, shape (n, k, k)
            ``G_il = Σ_{j ≥ n_modes} φ_j(x_i) φ_j(x_l) / ω_j²`` [m/N]: with mass-normalised modes
            ``K⁻¹ = Φ Ω⁻² Φᵀ``, so this is ``N(x_i) H N(x_l)ᵀ`` with ``H = K⁻¹ − Σ_{j < n_modes}
            φ_j φ_jᵀ / ω_j²`` (the mode-acceleration method's higher modes; Craig & Kurdila,
            *Fundamentals of Structural Dynamics*, 2006, §14.3), through the 4 non-zeros of
            each ``N``, without the higher mode shapes.
        """
        k = x.shape[1]
        sf = [self.shape_functions(x[:, i]) for i in range(k)]
        phi = [
            np.ascontiguousarray(np.einsum("na,nam->mn", n, self._mode_rows(d, n_modes))) for d, n, _ in sf
        ]
        h = self._flexibility_matrix(n_modes)
        flex = np.empty((x.shape[0], k, k))
        for i in range(k):
            di, ni, _ = sf[i]
            for j in range(i, k):
                dj, nj, _ = sf[j]
                h_ij = h[di[:, :, None], dj[:, None, :]]  # H between the two elements' DOFs, (n, 4, 4)
                flex[:, i, j] = flex[:, j, i] = np.einsum("na,nab,nb->n", ni, h_ij, nj)
        return phi, flex

    def _flexibility_matrix(self, skip_modes: int) -> NDArray[Float]:
        """``Σ_{j ≥ skip_modes} φ_j φ_jᵀ / ω_j²`` on the free DOFs, with a zero last row and column
        (index −1: constrained DOFs); cached."""
        cache = self.__dict__.setdefault("_flex_cache", {})
        h = cache.get(skip_modes)
        if h is None:
            phi = self.mode_shapes[:, skip_modes:]
            nd = self.mode_shapes.shape[0]
            h = np.zeros((nd + 1, nd + 1))
            h[:nd, :nd] = (phi / self.circular_frequencies[skip_modes:] ** 2) @ phi.T
            cache[skip_modes] = h
        return np.asarray(h, dtype=Float)

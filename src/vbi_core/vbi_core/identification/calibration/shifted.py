"""The wheels shifted against the bridge by an offset ``δ`` (the bridge position search of
:mod:`~.location`, issue 11).

Shifting the wheels by ``δ`` is, against a fixed bridge geometry, delaying the vehicle-derived
signals (``w_v``, ``R``) by ``s_k = δ / Δx_k`` samples (``Δx_k`` the local distance per sample,
so a varying speed is followed). Each trial ``δ`` therefore costs one fractional resampling: the
mode shapes at the wheel positions, the comparison geometry and the static response of the high
modes (``w_s,i = −Σ_l R_l G_il``, ``G_il = Σ_{j>n_dyn} φ_j(x_i) φ_j(x_l) / ω_j²``) are computed
once (:class:`ShiftedCrossing`).
"""

from __future__ import annotations

import numpy as np
import scipy
from numpy.typing import NDArray

from ..inversion import ProfileInversion
from ..objectives import RError, _as_slice
from ..response import BridgeResponse
from .projection import cubic_value, drift_basis

__all__ = ["BRIDGE_CUTOFF", "ShiftedCrossing"]

Float = np.float64
#: Drift-projection cut-off of the bridge mismatch [Hz]: below the bridges' first frequency
#: (3.0-5.7 Hz), above the random walk of doubly integrated sensor noise.
BRIDGE_CUTOFF = 2.0


class ShiftedCrossing:
    """``r_est,1 − r_est,2`` over the bridge (drift projected) for the wheels shifted by ``δ``.

    Parameters
    ----------
    inv, response
        Steps 1-4 of the crossing at ``δ = 0``.
    max_offset : float
        Largest shift searched [m]; the record must extend this far beyond the crossing, on the
        side the shift needs (``limits`` gives what the record allows).
    cutoff : float
        Drift-projection cut-off [Hz].
    """

    def __init__(
        self,
        inv: ProfileInversion,
        response: BridgeResponse,
        max_offset: float,
        cutoff: float = BRIDGE_CUTOFF,
    ) -> None:
        self.inv, self.response = inv, response
        self.base = base = RError.of(inv, response)
        n = inv.x.shape[0]
        self.k = np.arange(n, dtype=float)
        self.dxdk = np.gradient(inv.x[:, 0])
        r0 = response.start
        on = (inv.x >= 0.0) & (inv.x <= inv.span)
        last = int(max(base.front.max(), base.rear.max() + 1, np.flatnonzero(on.any(axis=1))[-1])) + 3
        self.lo, self.hi = r0, min(last + 1, n)
        m = self.hi - r0
        self.on = on[r0 : self.hi].astype(float)
        # how far the record allows the shift: sample k reads k − s, within [1, n − 3]
        per_m = 1.0 / float(np.median(self.dxdk))
        room_before = (r0 - 1) / per_m  # δ > 0 reads earlier samples
        room_after = (n - 3 - self.hi) / per_m
        self.limits = (
            -min(max_offset, max(room_after - 0.05, 0.0)),
            min(max_offset, max(room_before - 0.05, 0.0)),
        )
        nd = response.n_dyn
        self.g = response.flex_high[:m]  # (m, 2, 2)
        self.phi_dyn = [p[:, :m] for p in response.phi_dynamic]
        self.om = response.omega[:nd]
        self.unit_xi = response._unit_xi[:nd]
        self.front = base.front
        self.s_rear = np.interp(inv.x[base.front, 0], inv.x[:, 1], self.k)
        self.q = drift_basis(inv.record.elapsed[base.front], cutoff)
        self.signals = np.hstack([inv.w_v, inv.contact_force])
        self._cache: dict[float, tuple[NDArray[Float], NDArray[Float], NDArray[Float]]] = {}
        self._filters: dict[float, tuple[NDArray[Float], NDArray[Float]]] = {}
        #: the samples [a, b) a shift reads with the paper's linear correction (steady speed, no
        #: free vibration: it reads ``w_v`` only at the supports), else None (the whole record)
        self._window = None if inv.uses_approach else self._paper_window()
        # the higher modes' flexibility at the compared samples (front: the front wheel's row;
        # rear: the rear wheel's, at the two samples bracketing the front one's position)
        f_idx, r_idx = base.front - r0, base.rear - r0
        self._compared = (
            _as_slice(f_idx),
            _as_slice(r_idx),
            _as_slice(r_idx + 1),
            self.g[f_idx, 0, :].T.copy(),
            self.g[r_idx, 1, :].T.copy(),
            self.g[r_idx + 1, 1, :].T.copy(),
        )

    def _paper_window(self) -> tuple[int, int, NDArray[np.intp], NDArray[np.intp]]:
        """``(a, b, j_front, j_rear)``: the samples the shifted signals are needed at (the bridge
        section, the rear wheel's interpolation and the supports' brackets), and the supports'
        brackets in the front and rear wheels' positions (as :func:`~.inversion._interp`)."""
        x, n = self.inv.x, self.k.size
        ends = np.array([0.0, self.inv.span])
        j = [np.clip(np.searchsorted(x[:, i], ends, side="right") - 1, 0, n - 2) for i in range(2)]
        k_rear = np.floor(self.s_rear).astype(np.intp)
        brackets = np.concatenate(j)
        a = min(self.lo, int(self.front.min()), int(k_rear.min()) - 1, int(brackets.min()))
        b = max(self.hi, int(self.front.max()) + 1, int(k_rear.max()) + 3, int(brackets.max()) + 2)
        return a, b, j[0], j[1]

    def _state(self, delta: float) -> tuple[NDArray[Float], NDArray[Float], NDArray[Float]]:
        """``(dv, modal_force, static)`` for shift ``delta``."""
        key = float(delta)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        inv, n = self.inv, self.k.size
        lo, hi = self.lo, self.hi
        if self._window is None:
            idx = np.clip(self.k - delta / self.dxdk, 1.0, n - 3.0 - 1e-9)
            sig = cubic_value(self.signals, idx)
            mf, static = self._loads(sig[lo:hi, 2:] * self.on)
            wc = inv.linear_correction(sig[:, :2])
            dv = wc[self.front, 0] - cubic_value(wc[:, 1], self.s_rear)
        else:  # only the samples read, the paper's correction as ProfileInversion.linear_correction
            a, b, j_front, j_rear = self._window
            idx = np.clip(self.k[a:b] - delta / self.dxdk[a:b], 1.0, n - 3.0 - 1e-9)
            sig = cubic_value(self.signals, idx)
            mf, static = self._loads(sig[lo - a : hi - a, 2:] * self.on)
            x, span = inv.x, inv.span
            ends = np.array([0.0, span])
            ends_diff = _bracketed(ends, x[:, 0], j_front, sig[:, 0], a) - _bracketed(
                ends, x[:, 1], j_rear, sig[:, 1], a
            )
            d0, d1 = ends_diff[:1], ends_diff[1:]
            rear = sig[:, 1] + (d0 + (d1 - d0) * x[a:b, 1] / span)
            dv = sig[self.front - a, 0] - cubic_value(rear, self.s_rear, a)
        if len(self._cache) > 64:
            self._cache.clear()
        out = (dv, mf, static)
        self._cache[key] = out
        return out

    def _loads(self, forces: NDArray[Float]) -> tuple[NDArray[Float], NDArray[Float]]:
        """The modal forces and the higher modes' static ``w_b,1 − w_b,2`` at the compared
        positions for contact forces (m, 2) from sample ``lo``: :func:`~.response.wheel_loads`
        then :meth:`RError.compared`, the static response computed at the compared samples only
        (the same values)."""
        p1, p2 = self.phi_dyn
        modal_force = -(forces[None, :, 0] * p1 + forces[None, :, 1] * p2)
        f, r, r1, g_front, g_rear, g_rear1 = self._compared
        f0, f1 = forces[:, 0], forces[:, 1]
        w = self.base.weight
        front = -(g_front[0] * f0[f] + g_front[1] * f1[f])
        rear = -(g_rear[0] * f0[r] + g_rear[1] * f1[r])
        rear1 = -(g_rear1[0] * f0[r1] + g_rear1[1] * f1[r1])
        return modal_force, np.asarray(front - ((1.0 - w) * rear + w * rear1), dtype=Float)

    def difference(self, xi: float, delta: float) -> NDArray[Float]:
        """``d = r_est,1 − r_est,2`` over the bridge at ``(ξ, δ)``, the drift not projected [m]."""
        dv, mf, static = self._state(delta)
        key = float(xi)
        filters = self._filters.get(key)
        if filters is None:
            if len(self._filters) > 64:
                self._filters.clear()
            filters = self._filters[key] = self.response.wilson.sdof_filters(self.om, xi * self.unit_xi)
        num, den = filters
        q = np.empty(mf.shape)
        for j in range(self.om.size):
            q[j] = scipy.signal.lfilter(num[j, 0], den[j], mf[j])
        return np.asarray(dv - (self.base.bridge_term(q) + static))

    def residual(self, xi: float, delta: float) -> NDArray[Float]:
        """Projected per-sample mismatch over the bridge at ``(ξ, δ)`` [m]."""
        d = self.difference(xi, delta)
        return np.asarray(d - self.q @ (self.q.T @ d))

    def error(self, xi: float, delta: float) -> float:
        d = self.residual(xi, delta)
        return float(d @ d)


def _bracketed(
    x: NDArray[Float], xp: NDArray[Float], j: NDArray[np.intp], fp: NDArray[Float], offset: int
) -> NDArray[Float]:
    """:func:`~.inversion._interp` with the brackets ``j`` given and ``fp`` holding the samples
    from ``offset`` on (bit for bit the same values)."""
    slope = (fp[j + 1 - offset] - fp[j - offset]) / (xp[j + 1] - xp[j])
    return np.asarray(slope * (x - xp[j]) + fp[j - offset], dtype=Float)

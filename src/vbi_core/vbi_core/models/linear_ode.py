"""Exact one-step solutions of linear ODEs for inputs linear between samples (the vehicle models'
steps 1-3): a complex first-order mode, a system in its modal coordinates, and the tyre's
first-order contact relation. Vectorised over leading axes (..., n)."""

from __future__ import annotations

import numpy as np
import scipy
from numpy.typing import NDArray

from .vehicle import _wheel_displacement

__all__ = ["first_order_complex", "free_response", "modal_response", "tyre_contact"]

Float = np.float64
Complex = np.complex128


def tyre_contact(
    kt: float, ct: float, ya: NDArray[Float], ya_rate: NDArray[Float], force: NDArray[Float], dt: float
) -> NDArray[Float]:
    """The total displacement under the wheel ``w`` of ``Ct ẇ + Kt w = Kt y_a + Ct ẏ_a − F_t``
    (..., n) [m]: ``y_a − F_t / Kt`` without tyre damping."""
    if ct == 0.0:
        return np.asarray(ya - force / kt, dtype=Float)
    return _wheel_displacement(kt, ct, ya, ya_rate, force, dt)


def first_order_complex(lam: complex, force: NDArray[Float], dt: float, x0: complex) -> NDArray[Complex]:
    """``x`` of ``ẋ = λ x + f`` (..., n), exact for ``f`` linear between samples, ``x[0] = x0``:
    ``x[k+1] = e^{λΔt} x[k] + (I0 − I1) f[k] + I1 f[k+1]`` with ``I0 = ∫₀^Δt e^{λ(Δt−s)} ds``,
    ``I1 = ∫₀^Δt e^{λ(Δt−s)} s/Δt ds`` (the first-order hold; e.g. Franklin, Powell and Workman,
    *Digital Control of Dynamic Systems*, 1998, §6.3)."""
    e = np.exp(lam * dt)
    i0 = (e - 1.0) / lam
    i1 = (i0 - dt) / (lam * dt)
    out = np.empty(force.shape, dtype=Complex)
    out[..., 0] = x0
    zi = (e * x0 + (i0 - i1) * force[..., 0])[..., None]
    b = np.array([i1, i0 - i1], dtype=Complex)
    a = np.array([1.0, -e], dtype=Complex)
    out[..., 1:] = scipy.signal.lfilter(b, a, force[..., 1:], axis=-1, zi=zi)[0]
    return out


def modal_response(
    a_mat: NDArray[Float], b_mat: NDArray[Float], inputs: list[NDArray[Float]], dt: float, x0: NDArray[Float]
) -> list[NDArray[Float]]:
    """The states (one (..., n) array each) of ``ẋ = A x + B u`` from ``x0``, for inputs ``u``
    (one (..., n) array each) linear between samples, solved exactly in the modal coordinates of
    a diagonalisable ``A`` (``A = V Λ V⁻¹``; each mode by :func:`first_order_complex`).

    ``A``, ``B``, ``u`` and ``x0`` are real, so a complex pair of modes has conjugate
    coordinates, ``z̄_j``, and adds ``2 Re(v_j z_j)`` to the states: one mode of each pair is
    filtered (half the work of the underdamped body's four modes).

    A defective or nearly defective ``A`` (a repeated eigenvalue: a critically damped mode) has
    no well-conditioned eigenvectors (``cond V`` > :data:`_COND_LIMIT`); its states are then
    stepped by the same first-order hold in the original coordinates (:func:`_stepped_response`,
    exact, one matrix product per sample: slower)."""
    lam, vec = np.linalg.eig(a_mat)
    if not np.isfinite(vec).all() or np.linalg.cond(vec) > _COND_LIMIT:
        return _stepped_response(a_mat, b_mat, inputs, dt, x0)
    vinv = np.linalg.inv(vec)
    gain = vinv @ b_mat  # (modes, inputs)
    z0 = vinv @ x0
    out: list[NDArray[Float]] = [np.zeros(np.shape(inputs[0])) for _ in range(lam.size)]
    for j, weight in _mode_representatives(lam):
        force = sum(gain[j, m] * inputs[m] for m in range(len(inputs)))
        mode = first_order_complex(complex(lam[j]), np.asarray(force), dt, complex(z0[j]))
        for r in range(lam.size):
            out[r] += weight * np.real(vec[r, j] * mode)
    return out


def free_response(a_mat: NDArray[Float], c_mat: NDArray[Float], n: int, dt: float) -> NDArray[Float]:
    """The outputs ``y = C x`` of the free vibration ``ẋ = A x`` from each unit initial state,
    (states, n, outputs): ``y[k, m] = C e^{A m Δt} e_k``, in the modal coordinates of a
    diagonalisable ``A`` (``e^{At} = V e^{Λt} V⁻¹``; a complex pair of modes adds
    ``2 Re(e^{λ_j t} (C v_j)(V⁻¹)_j)``, so one mode of each pair is evaluated), else (a defective
    ``A``, ``cond V`` > :data:`_COND_LIMIT`) stepped by ``Φ = e^{AΔt}`` (:func:`_stepped_response`).
    """
    lam, vec = np.linalg.eig(a_mat)
    size = a_mat.shape[0]
    if not np.isfinite(vec).all() or np.linalg.cond(vec) > _COND_LIMIT:
        # every unit state at once, a leading axis of the (zero) input: one pass of n steps
        states = _stepped_response(a_mat, np.zeros((size, 1)), [np.zeros((size, n))], dt, np.eye(size))
        return np.ascontiguousarray(np.stack(states, axis=-1) @ np.asarray(c_mat).T)
    vinv = np.linalg.inv(vec)
    cv = np.asarray(c_mat) @ vec  # (outputs, modes)
    reps = _mode_representatives(lam)
    modes = np.exp(np.outer(np.arange(n) * dt, [lam[j] for j, _ in reps]))  # (n, representatives)
    coef = np.stack([w * vinv[j, :, None] * cv[None, :, j] for j, w in reps])  # (reps, states, outputs)
    flat = coef.reshape(len(reps), -1)
    out = modes.real @ flat.real - modes.imag @ flat.imag  # (n, states · outputs)
    return np.ascontiguousarray(out.reshape(n, size, -1).transpose(1, 0, 2))


#: Condition number of the eigenvectors above which :func:`modal_response` and
#: :func:`free_response` step the states instead: the modal coordinates lose accuracy as ``cond V``
#: grows (a nearly defective body against ``expm``: 2.6e-7 of the peak at ``cond V`` = 4.7e6,
#: 2.8e-10 at 4.7e4, 3e-14 at 1.5e3); realistic vehicles have 14-52 (``tests/test_linear_ode.py``).
_COND_LIMIT = 1e4


def _stepped_response(
    a_mat: NDArray[Float], b_mat: NDArray[Float], inputs: list[NDArray[Float]], dt: float, x0: NDArray[Float]
) -> list[NDArray[Float]]:
    """:func:`modal_response` for any ``A``: ``x[k+1] = Φ x[k] + (Γ₁ − Γ₂) u[k] + Γ₂ u[k+1]``,
    ``Φ = e^{AΔt}``, ``Γ₁ = ∫₀^Δt e^{As} ds B``, ``Γ₂ = ∫₀^Δt e^{As} (Δt − s)/Δt ds B``, from one
    matrix exponential of ``[[A Δt, B Δt, 0], [0, 0, I], [0, 0, 0]]`` (the first-order hold;
    Franklin, Powell and Workman, *Digital Control of Dynamic Systems*, 1998, §6.3)."""
    n, m = a_mat.shape[0], b_mat.shape[1]
    big = np.zeros((n + 2 * m, n + 2 * m))
    big[:n, :n], big[:n, n : n + m] = a_mat * dt, b_mat * dt
    big[n : n + m, n + m :] = np.eye(m)
    e = scipy.linalg.expm(big)
    phi, g1, g2 = e[:n, :n], e[:n, n : n + m], e[:n, n + m :]
    u = np.stack([np.asarray(x, dtype=Float) for x in inputs], axis=-1)  # (..., samples, m)
    drive = u[..., :-1, :] @ (g1 - g2).T + u[..., 1:, :] @ g2.T  # (..., samples − 1, n)
    x = np.empty((*u.shape[:-1], n))
    x[..., 0, :] = x0
    phi_t = phi.T
    for k in range(u.shape[-2] - 1):
        x[..., k + 1, :] = x[..., k, :] @ phi_t + drive[..., k, :]
    return [np.ascontiguousarray(x[..., r]) for r in range(n)]


def _mode_representatives(lam: NDArray[Complex]) -> list[tuple[int, float]]:
    """``(j, weight)``: each real eigenvalue with weight 1, one of each complex-conjugate pair
    (its upper half-plane member, matched to the nearest conjugate) with weight 2."""
    scale = float(np.max(np.abs(lam))) if lam.size else 1.0
    tol = 1e-9 * scale
    taken = np.zeros(lam.size, dtype=bool)
    out: list[tuple[int, float]] = []
    for j in np.argsort(-lam.imag, kind="stable"):
        if taken[j]:
            continue
        taken[j] = True
        if abs(lam[j].imag) <= tol:
            out.append((int(j), 1.0))
            continue
        free = np.flatnonzero(~taken)
        if free.size == 0:
            raise ValueError(f"the eigenvalue {lam[j]} of a real system has no conjugate")
        k = int(free[np.argmin(np.abs(lam[free] - np.conj(lam[j])))])
        if abs(lam[k] - np.conj(lam[j])) > 1e-6 * scale:
            raise ValueError(f"the eigenvalue {lam[j]} of a real system has no conjugate")
        taken[k] = True
        out.append((int(j), 2.0))
    return out

"""What the configured axle loads' uncertainty does to ξ.

The static axle loads ``P_i`` (from the weighed vehicle, or ``m g D_j/(D1+D2)``) drive the bridge
model; the approach road cannot check them (a static load does not move a rigid road). A load
configured ``ε`` too high scales the modelled response under it, and the estimate takes up part of
that as damping: measured with the chain on honest 2-DOF data, ``∂ln ξ̂/∂ln P`` (both loads
together) is 1.45 on the 15 m bridge at 20 m/s, 0.22 on the 25 m at 15 m/s and 0.10 on the 35 m
at 25 m/s (``benchmarks/validate_load_uncertainty.py --sensitivity``, docs/intervals.md); a
hostile tester's 18 m bridge: 2.2.

With a relative load uncertainty ``σ_P`` (``LikelihoodOptions.load_uncertainty``, each axle's
independent) the interval carries ``σ_L = σ_P √(g₁² + g₂²)`` of ``ln ξ`` with
``g_i = ∂ln ξ̂/∂ln P_i``, added to the model-form floor in quadrature (:mod:`.uncertainty`). It is
systematic, common to the crossings of one vehicle, so :mod:`.fusion` gives it back in full to a
joint interval, as it does the floor.

``g_i`` by implicit differentiation of the likelihood's minimum. Scaling ``P_i`` by ``1 + ε``
adds ``ε`` times the bridge mismatch of ``P_i`` alone to ``d(ξ)`` (the pipeline is affine in the
contact forces): ``X(ξ) + ε Y_i(ξ)`` on the likelihood's bins, so with ``u = ln ξ``,
``W_k = Σw² Ŝ_k``,

    ``g_i = −ℓ_uε/ℓ_uu``, ``ℓ_uε = 2 Re Σ_k (Ȳ_i X_u + X̄ Y_i,u)/W_k``,
    ``ℓ_uu = 2 Re Σ_k (|X_u|² + X̄ X_uu)/W_k``

(``X_u`` and ``X_uu`` from the likelihood's spline in ``ln ξ``, ``Y_i,u`` by a central difference).
When the chain searched the bridge position, the search takes up part of a load error as a shift
of the wheels and ξ follows it: ``g_i`` then adds that move
(``WhittleLikelihood.position_shift``: :func:`~.calibration.position_share.profiled_shift` of
``Y_i``'s mismatch at ξ̂). Checked against re-identifying with the loads scaled
(``tests/test_load_share.py``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from .inversion import ProfileInversion
from .objectives import RError
from .response import BridgeResponse

__all__ = ["load_sensitivity", "with_scaled_loads"]

Float = np.float64


class _Likelihood(Protocol):
    """What :func:`load_sensitivity` reads of a :class:`~.likelihood.WhittleLikelihood`."""

    inv: ProfileInversion
    response: BridgeResponse
    r_error: RError
    w2: float
    psd: NDArray[Float]
    xi_fine: NDArray[Float]
    position_shift: Callable[[NDArray[Float]], float] | None
    _spline: Any

    def _tapered_fft(self, d: NDArray[Float]) -> NDArray[np.complex128]: ...

    def spectrum(self, xis: NDArray[Float]) -> NDArray[np.complex128]: ...


#: Step in ``ln ξ`` of the central difference of ``Y_i``.
_STEP = 0.02


def load_sensitivity(lik: _Likelihood, xi: float) -> NDArray[Float]:
    """``∂ln ξ̂/∂ln P_i`` of each axle's static load at the minimum ``xi`` of ``lik``, (2,) [-]
    (module docstring).

    Examples
    --------
    >>> from vbi_core import AxleRecord, Bridge, Scenario, simulate_crossing
    >>> from vbi_core.identification import IdentificationOptions, ProfileInversion
    >>> from vbi_core.identification.likelihood import WhittleLikelihood
    >>> from vbi_core.identification.response import BridgeResponse
    >>> sc = Scenario(bridge=Bridge.preset("15m"), speed=20.0)
    >>> rec, x0 = AxleRecord.from_crossing(simulate_crossing(sc))
    >>> inv = ProfileInversion(rec, sc.vehicle, sc.bridge.span, x0, IdentificationOptions())
    >>> lik = WhittleLikelihood(inv, BridgeResponse(inv, sc.bridge, inv.options))
    >>> g = load_sensitivity(lik, lik.uncertainty().damping)
    >>> bool(g.sum() > 0.1)  # heavier loads in the model: a higher ξ
    True
    """
    fine = lik.xi_fine
    if not fine[1] < xi < fine[-2]:  # a minimum at the grid's edge is no stationary point
        return np.full(2, math.nan)
    inv, response = lik.inv, lik.response
    loads = inv.vehicle.static_axle_loads(inv.options.gravity)
    n = inv.record.n_samples
    forces = np.zeros((2, n, 2))
    forces[0, :, 0], forces[1, :, 1] = loads  # each load alone, pressing on the road
    alone = lik.r_error.for_records(np.zeros((2, lik.r_error.dv.size)), response.with_forces(forces))
    u = math.log(xi)
    xis = np.exp(u + _STEP * np.array([-1.0, 0.0, 1.0]))
    d = alone.differences(xis)  # (2 loads, 3 ξ, n_front) per unit ε
    y = lik._tapered_fft(d)  # (2 loads, 3 ξ, bins)
    y0, y_u = y[:, 1], (y[:, 2] - y[:, 0]) / (2.0 * _STEP)
    x = lik.spectrum(np.array([xi]))[0]
    x_u = np.asarray(lik._spline(u, 1), dtype=np.complex128)
    x_uu = np.asarray(lik._spline(u, 2), dtype=np.complex128)
    w = lik.w2 * lik.psd
    l_uu = 2.0 * float(np.sum((np.abs(x_u) ** 2 + np.real(np.conj(x) * x_uu)) / w))
    l_ue = 2.0 * np.sum(np.real(np.conj(y0) * x_u + np.conj(x) * y_u) / w, axis=-1)
    if not l_uu > 0.0:
        return np.full(2, math.nan)
    g = np.asarray(-l_ue / l_uu, dtype=Float)
    if lik.position_shift is not None:  # the wheels placed again: the search follows the loads
        g = g + np.array([lik.position_shift(d[i, 1]) for i in range(2)])
    return g


def with_scaled_loads(vehicle: Any, front: float, rear: float) -> Any:
    """``vehicle`` (a frozen-dataclass model) whose static axle loads are ``front`` and ``rear``
    times its own, its dynamics unchanged: a vehicle configured with the loads off (a payload
    entered wrong), for studies of :func:`load_sensitivity` and ``load_uncertainty``. Scaling a
    scaled one multiplies the factors; it pickles (for process pools).

    Examples
    --------
    >>> from vbi_core.models.vehicle import HalfCar
    >>> car = HalfCar()
    >>> heavy = with_scaled_loads(car, 1.05, 1.0)
    >>> bool(heavy.static_axle_loads()[0] == 1.05 * car.static_axle_loads()[0]), heavy.k1 == car.k1
    (True, True)
    """
    base_cls = getattr(type(vehicle), "_unscaled", type(vehicle))
    factors = (getattr(vehicle, "load_factor_front", 1.0), getattr(vehicle, "load_factor_rear", 1.0))
    values = {f.name: getattr(vehicle, f.name) for f in dataclasses.fields(base_cls) if f.init}
    cls = _scaled_class(base_cls)  # type: ignore[arg-type]
    front, rear = factors[0] * float(front), factors[1] * float(rear)
    return cls(**values, load_factor_front=front, load_factor_rear=rear)


@functools.cache
def _scaled_class(cls: type[Any]) -> type[Any]:
    @dataclasses.dataclass(frozen=True)
    class WithScaledLoads(cls):  # type: ignore[misc]
        load_factor_front: float = 1.0
        load_factor_rear: float = 1.0
        _unscaled = cls

        def static_axle_loads(self, *args: Any, **kwargs: Any) -> tuple[float, float]:
            p1, p2 = super().static_axle_loads(*args, **kwargs)
            return self.load_factor_front * p1, self.load_factor_rear * p2

        def __reduce__(self) -> tuple[Any, ...]:
            base = cls(**{f.name: getattr(self, f.name) for f in dataclasses.fields(cls) if f.init})
            return with_scaled_loads, (base, self.load_factor_front, self.load_factor_rear)

    WithScaledLoads.__name__ = WithScaledLoads.__qualname__ = f"{cls.__name__}WithScaledLoads"
    return WithScaledLoads

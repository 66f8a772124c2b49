"""Step 6 of the identification: the objective whose minimum over the damping ratio is the
estimate, as a small protocol and a registry (as ``scipy.integrate.solve_ivp(method=...)``).

An objective is built from a crossing's :class:`~vbi_core.identification.inversion.ProfileInversion`
(steps 1-3) and a :class:`~vbi_core.identification.response.BridgeResponse` (step 4) by the
factory registered under its name; :class:`~vbi_core.identification.options.IdentificationOptions`
selects it with ``objective="name"``. A new objective is one new module that calls
:func:`register_objective`.

Examples
--------
>>> from vbi_core.identification.objectives import OBJECTIVES, register_objective
>>> "r_error" in OBJECTIVES
True
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from .inversion import ProfileInversion
from .objective_registry import OBJECTIVES, Objective, ObjectiveFactory, register_objective
from .response import BridgeResponse

__all__ = ["OBJECTIVES", "Objective", "ObjectiveFactory", "RError", "make_objective", "register_objective"]

Float = np.float64


def make_objective(name: str, inv: ProfileInversion, response: BridgeResponse) -> Objective:
    """The objective registered as ``name`` for one crossing and bridge model."""
    try:
        factory = OBJECTIVES[name]
    except KeyError as err:
        raise ConfigError(
            f"objective must be one of {', '.join(map(repr, OBJECTIVES))} (got {name!r})"
        ) from err
    return factory(inv, response)


class RError:
    """The paper's objective (eq. 10): ``r_error(ξ) = Σ (r_est,1 − r_est,2)²`` over the front
    axle's samples on the bridge, the rear wheel's estimate taken at the same road position.

    Parameters
    ----------
    inv : ProfileInversion
        Steps 1-3 of the crossing.
    response : BridgeResponse
        Step 4 for the bridge model.
    """

    name = "r_error"

    def __init__(self, inv: ProfileInversion, response: BridgeResponse) -> None:
        self.inv = inv
        self.response = response
        self.front, self.rear, self.weight = inv.comparison()
        self.dv = inv.profile_difference(inv.w_v_corrected)
        # the bridge term at the compared positions is Σ_m (A_m q_m[f] − B_m q_m[r] − C_m q_m[r+1])
        r0 = response.start
        f_idx, r_idx = self.front - r0, self.rear - r0
        w = self.weight
        p1, p2 = response.phi_dynamic
        # C order, like the modal histories they multiply (the gathers of the mode-major shapes
        # come out in Fortran order, and einsum over mismatched layouts took 2.5× as long)
        self._a = np.ascontiguousarray(p1[:, f_idx])
        self._b = np.ascontiguousarray((1.0 - w) * p2[:, r_idx])
        self._c = np.ascontiguousarray(w * p2[:, r_idx + 1])
        self._static = self._static_term(response)
        #: the modal histories' samples the comparison reads (they are causal: the later ones are
        #: not computed)
        self._length = int(max(f_idx.max(), r_idx.max() + 1)) + 1 if f_idx.size else None
        # consecutive samples (constant speed) are gathered as slices, without copies
        self._f = _as_slice(f_idx)
        self._r = _as_slice(r_idx)
        self._r1 = _as_slice(r_idx + 1)

    @classmethod
    def of(cls, inv: ProfileInversion, response: BridgeResponse) -> RError:
        """``RError(inv, response)``, built once per response (the position search, the
        likelihood and the projected r_error of one crossing share its arrays; read them, do not
        change them).

        The response keeps the objective's state without its ``response``: an objective kept on
        the response it points to would be a reference cycle, freed only by the cyclic garbage
        collector, and a long-running identifier then held every crossing's responses (RSS
        214 → 665 MB over 40 crossings; 214-238 MB with the cycle gone)."""
        kept = response.__dict__.get("_r_error_state")
        if kept is not None and kept[0] is cls and kept[1]["inv"] is inv:
            made = object.__new__(cls)
            made.__dict__.update(kept[1])
        else:
            made = cls(inv, response)
            state = {k: v for k, v in made.__dict__.items() if k != "response"}
            response.__dict__["_r_error_state"] = (cls, state)
        made.response = response
        return made

    def for_record(self, inv: ProfileInversion, response: BridgeResponse) -> RError:
        """The same objective for another record at the **same positions** (e.g. a bootstrap
        noise record, its inversion ``inv`` and ``response`` under its forces): the mode shapes
        at the compared positions are reused; ``d`` and the static term are recomputed."""
        other = self.for_response(response)
        other.inv = inv
        other.dv = inv.profile_difference(inv.w_v_corrected)
        return other

    def for_response(self, response: BridgeResponse) -> RError:
        """The same objective for another response of the **same record** (e.g.
        :meth:`BridgeResponse.with_stiffness`): the profile difference is reused, the static term
        recomputed."""
        other = object.__new__(RError)
        other.__dict__.update(self.__dict__)
        other.response = response
        other._static = self._static_term(response)
        return other

    def for_records(self, dv: NDArray[Float], response: BridgeResponse) -> RError:
        """The same objective for several records at the **same positions**, given by their
        profile differences ``dv`` (records, n_front) [m] (:meth:`ProfileInversion.profile_difference`)
        and ``response`` under their forces (:meth:`BridgeResponse.with_forces`, leading axis
        the records): :meth:`differences` is then (records, len(xis), n_front)."""
        other = object.__new__(RError)
        other.__dict__.update(self.__dict__)
        other.response = response
        other.dv = np.asarray(dv, dtype=Float)[..., None, :]
        other._static = self._static_term(response)[..., None, :]
        return other

    def _static_term(self, response: BridgeResponse) -> NDArray[Float]:
        """The higher modes' static ``w_b,1 − w_b,2`` at the compared positions, (..., n_front) [m]."""
        return self.compared(response.w_static_high, response.start)

    def compared(self, values: NDArray[Float], start: int = 0) -> NDArray[Float]:
        """Front minus rear wheel's ``values`` (..., n − start, 2) (from sample ``start`` on) at the
        compared positions, the rear one interpolated linearly: (..., n_front)."""
        w = self.weight
        f_idx, r_idx = self.front - start, self.rear - start
        v = values
        return np.asarray(
            v[..., f_idx, 0] - ((1.0 - w) * v[..., r_idx, 1] + w * v[..., r_idx + 1, 1]), dtype=Float
        )

    def with_profile(self, w_v_corrected: NDArray[Float]) -> RError:
        """The same objective for another estimate of ``w_v`` (the suspension search)."""
        other = object.__new__(RError)
        other.__dict__.update(self.__dict__)
        other.dv = self.inv.profile_difference(w_v_corrected)
        return other

    def __call__(self, xi: float) -> float:
        return float(self.errors(np.array([xi]))[0])

    def errors(self, xis: NDArray[Float], *, chunk: int = 8) -> NDArray[Float]:
        """``r_error`` for each damping ratio of ``xis`` (evaluated in chunks)."""
        out = np.empty(xis.size)
        for s0 in range(0, xis.size, chunk):
            d = self.differences(xis[s0 : s0 + chunk])
            out[s0 : s0 + chunk] = np.einsum("gf,gf->g", d, d)
        return out

    def differences(self, xis: NDArray[Float]) -> NDArray[Float]:
        """``d(ξ) = r_est,1 − r_est,2`` at the front axle's samples on the bridge, the rear
        wheel's estimate at the same road position, for each damping ratio: (len(xis), n_front) [m]."""
        q = self.response.modal_histories(np.atleast_1d(np.asarray(xis, dtype=float)), self._length)
        return np.asarray(self.dv - (self.bridge_term(q) + self._static), dtype=Float)

    def bridge_term(self, q: NDArray[Float]) -> NDArray[Float]:
        """The dynamic modes' ``w_b,1 − w_b,2`` at the compared positions for modal displacements
        ``q`` (..., n_dyn, n') from the response's first sample: (..., n_front) [m]."""
        return np.asarray(
            np.einsum("mf,...mf->...f", self._a, q[..., self._f])
            - np.einsum("mf,...mf->...f", self._b, q[..., self._r])
            - np.einsum("mf,...mf->...f", self._c, q[..., self._r1]),
            dtype=Float,
        )

    def error_of(self, w_b: NDArray[Float]) -> float:
        wb2 = (1.0 - self.weight) * w_b[self.rear, 1] + self.weight * w_b[self.rear + 1, 1]
        d = self.dv - (w_b[self.front, 0] - wb2)
        return float(d @ d)


def _as_slice(idx: NDArray[np.intp]) -> slice | NDArray[np.intp]:
    if idx.size > 1 and np.all(np.diff(idx) == 1):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


register_objective(RError.name, RError)

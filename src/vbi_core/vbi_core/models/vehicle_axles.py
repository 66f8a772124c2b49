"""The 4-DOF half-car: a body in bounce and pitch on two unsprung masses (axles) on tyres
(``docs/vehicle_axles.md``: the equations, steps 1-3, what must be known and how well).

``q = (y_s, θ_s, y_a1, y_a2)``: body bounce [m], pitch [rad] and the front and rear unsprung
masses' displacements [m], positive up from static equilibrium; the body point above axle ``i``
moves with ``z = T q_b``, ``T = [[1, D1], [1, −D2]]``. With ``M_b = diag(m_s, I_s)`` (Cebon,
*Handbook of Vehicle-Road Interaction*, 1999, ch. 5; per axle Wong, *Theory of Ground
Vehicles*, 2008, §7.2):

    M_b q̈_b + Tᵀ S = 0,                     S_i = K_i (z_i − y_ai) + C_i (ż_i − ẏ_ai)
    m_ai ÿ_ai − S_i + F_t,i = 0,            F_t,i = Kt_i (y_ai − w_i) + Ct_i (ẏ_ai − ẇ_i)

``w_i``: total displacement under the wheel; contact force ``R_i = P_i − F_t,i`` with
``P_i = m_s g D_j / L + m_ai g`` (``j ≠ i``). The accelerometers read ``ÿ_ai``
(``sensors="axle"``, the default) or ``z̈_i`` (``"body"``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from .._validate import one_of, positive
from ..parameters import check
from .axle_inversion import AxleInversion
from .pitching_body import PitchingBody
from .vehicle import STANDARD_GRAVITY, HalfCar
from .vehicle_model import register_vehicle_model

__all__ = ["MAX_OMEGA_DT", "SENSOR_PLACES", "HalfCarAxles"]

Float = np.float64

#: Where the two accelerometers can be.
SENSOR_PLACES: tuple[str, ...] = ("axle", "body")
#: Largest ``ω Δt`` of the vehicle's highest mode in the simulator's integration
#: (:meth:`HalfCarAxles.simulation_substeps`): Wilson-θ's and Newmark's acceleration errors are
#: ``O((ω Δt)²)``; at 0.004 the issue's truck is integrated 5 steps per sample at 8192 Hz.
MAX_OMEGA_DT = 0.004


@dataclass(frozen=True)
class HalfCarAxles(AxleInversion, PitchingBody):
    """Half-car with axle masses on tyres (see the module docstring).

    Parameters
    ----------
    body_mass : float
        Sprung mass ``m_s`` [kg].
    pitch_inertia : float
        Pitch moment of inertia ``I_s`` [kg m²].
    d1, d2 : float
        Centre of gravity to axle 1 (front) and axle 2 (rear) [m].
    k1, k2 : float
        Suspension stiffness [N/m].
    c1, c2 : float
        Suspension damping [N s/m].
    axle_mass1, axle_mass2 : float
        Unsprung masses [kg].
    kt1, kt2 : float
        Tyre stiffness [N/m].
    ct1, ct2 : float
        Tyre damping [N s/m] (0: none).
    sensors : {"axle", "body"}
        Where the accelerometers are.

    Examples
    --------
    >>> car = HalfCarAxles.two_axle_truck()
    >>> [round(f, 2) for f in car.natural_frequencies()]
    [1.28, 1.41, 8.84, 10.21]
    """

    body_mass: float = 16200.0
    pitch_inertia: float = 93000.0
    d1: float = 3.66
    d2: float = 1.84
    k1: float = 4.0e5
    k2: float = 1.0e6
    c1: float = 10.0e3
    c2: float = 20.0e3
    axle_mass1: float = 700.0
    axle_mass2: float = 1100.0
    kt1: float = 1.75e6
    kt2: float = 3.5e6
    ct1: float = 0.0
    ct2: float = 0.0
    sensors: str = "axle"

    #: ``q = (y_s, θ_s, y_a1, y_a2)``.
    n_dof: ClassVar[int] = 4
    #: What the approach-road calibration may fit: its names → the fields they scale.
    calibration_fields: ClassVar[Mapping[str, str]] = MappingProxyType(
        dict(
            k1="k1",
            k2="k2",
            c1="c1",
            c2="c2",
            inertia="pitch_inertia",
            kt1="kt1",
            kt2="kt2",
            mass="body_mass",
        )
    )
    #: Fitted by default: the suspension, the pitch inertia and the tyres (whose stiffness
    #: changes with pressure and temperature).
    default_calibration: ClassVar[tuple[str, ...]] = ("k1", "k2", "c1", "c2", "inertia", "kt1", "kt2")

    def __post_init__(self) -> None:
        for name in ("body_mass", "pitch_inertia", "d1", "d2", "k1", "k2", "c1", "c2"):
            check(f"vehicle.{name}", getattr(self, name))
        for name in ("axle_mass1", "axle_mass2", "kt1", "kt2", "ct1", "ct2", "sensors"):
            check(f"vehicle.{name}", getattr(self, name))
        one_of("vehicle.sensors", self.sensors, SENSOR_PLACES)

    # --- presets and construction ---------------------------------------------------------------
    @classmethod
    def two_axle_truck(cls) -> HalfCarAxles:
        """A two-axle truck as used in vehicle-bridge interaction studies (Harris, OBrien and
        González, *J. Sound Vib.* 302, 2007, and later drive-by work of that group): body
        16.2 t, axles 700 / 1100 kg, tyres 1.75 / 3.5 MN/m, suspension 0.4 / 1.0 MN/m and
        10 / 20 kN s/m, axle spacing 5.5 m."""
        return cls()

    @classmethod
    def from_axle_loads(
        cls,
        front: float,
        rear: float,
        *,
        wheelbase: float,
        gravity: float = STANDARD_GRAVITY,
        **fields: float | str,
    ) -> HalfCarAxles:
        """The model whose body mass and centre of gravity follow from weighed axle loads [N].

        The unsprung masses (``fields`` or the defaults) carry their own weight:
        ``m_s = (P1 + P2)/g − m_a1 − m_a2``, ``D1 = L (P2/g − m_a2)/m_s``, ``D2 = L − D1``.
        """
        m1 = float(fields.get("axle_mass1", cls.axle_mass1))
        m2 = float(fields.get("axle_mass2", cls.axle_mass2))
        body_rear = positive("rear axle load − rear axle weight", rear / gravity - m2)
        body_front = positive("front axle load − front axle weight", front / gravity - m1)
        mass = body_front + body_rear
        d1 = wheelbase * body_rear / mass
        return cls(body_mass=mass, d1=d1, d2=wheelbase - d1, **fields)  # type: ignore[arg-type]

    def with_stiffness_factor(self, factor_k1: float = 1.0, factor_k2: float = 1.0) -> HalfCarAxles:
        """A copy with the suspension stiffness K1, K2 multiplied (paper 4.7.2)."""
        return replace(self, k1=self.k1 * factor_k1, k2=self.k2 * factor_k2)

    def equivalent_half_car(self) -> HalfCar:
        """The 2-DOF half-car of the same body whose axle stiffness is the suspension and the tyre
        in series, ``K K_t / (K + K_t)``, and whose body carries the axle masses (what a user
        with the paper's model would configure for this vehicle)."""
        span = self.wheelbase
        mass = self.body_mass + self.axle_mass1 + self.axle_mass2
        d1 = (self.body_mass * self.d1 + self.axle_mass2 * span) / mass
        return HalfCar(
            body_mass=mass,
            pitch_inertia=self.pitch_inertia
            + self.body_mass * (self.d1 - d1) ** 2
            + self.axle_mass1 * d1**2
            + self.axle_mass2 * (span - d1) ** 2,
            d1=d1,
            d2=span - d1,
            k1=self.k1 * self.kt1 / (self.k1 + self.kt1),
            k2=self.k2 * self.kt2 / (self.k2 + self.kt2),
            c1=self.c1,
            c2=self.c2,
        )

    # --- the protocol ---------------------------------------------------------------------------
    @property
    def mass_matrix(self) -> NDArray[Float]:
        """``diag(m_s, I_s, m_a1, m_a2)`` (4, 4)."""
        return np.diag([self.body_mass, self.pitch_inertia, self.axle_mass1, self.axle_mass2])

    def _assemble(self, susp: NDArray[Float], tyre: NDArray[Float]) -> NDArray[Float]:
        t = self.contact_matrix
        s = np.diag(susp)
        return np.block([[t.T @ s @ t, -t.T @ s], [-s @ t, s + np.diag(tyre)]])

    @property
    def stiffness_matrix(self) -> NDArray[Float]:
        """``[[Tᵀ K T, −Tᵀ K], [−K T, K + K_t]]`` (4, 4) [N/m, N, N m]."""
        return self._assemble(np.array([self.k1, self.k2]), np.array([self.kt1, self.kt2]))

    @property
    def damping_matrix(self) -> NDArray[Float]:
        """As :attr:`stiffness_matrix` with ``C``, ``C_t`` (4, 4)."""
        return self._assemble(np.array([self.c1, self.c2]), np.array([self.ct1, self.ct2]))

    def natural_frequencies(self) -> tuple[float, ...]:
        """Undamped natural frequencies [Hz], ascending (two body, two axle-hop modes)."""
        w2 = np.linalg.eigvals(np.linalg.solve(self.mass_matrix, self.stiffness_matrix))
        return tuple(float(f) for f in np.sort(np.sqrt(w2.real)) / (2.0 * np.pi))

    def simulation_substeps(self, dt: float) -> int:
        """Integrator steps per sample the simulator takes for this vehicle (sampling interval
        ``dt`` [s]): enough that ``ω_max Δt/k ≤`` :data:`MAX_OMEGA_DT` on the axle-hop modes.

        The axle accelerometers read the axles directly, and steps 1-3 turn their acceleration
        into the tyre force ``S − m_a ÿ_a``: an integrator's acceleration error of order
        ``(ω Δt)²`` on the 10-25 Hz hop modes becomes a contact-displacement error the whitened
        likelihood weights heavily (35 m at 30 m/s, Wilson-θ at 8192 Hz: ξ −9.7 %, docs/vehicle_axles.md)."""
        w_max = 2.0 * np.pi * max(self.natural_frequencies())
        return max(1, int(np.ceil(w_max * positive("dt", dt) / MAX_OMEGA_DT - 1e-9)))

    @property
    def assumed_state(self) -> tuple[float, ...]:
        """Assumed initial state (paper 4.6.3 for this model): the vehicle 2 mm up, at rest,
        springs at their static length: ``(y_s, θ_s, y_a1, y_a2, ẏ_s, θ̇_s, ẏ_a1, ẏ_a2)``."""
        return (2e-3, 0.0, 2e-3, 2e-3, 0.0, 0.0, 0.0, 0.0)

    @property
    def settling_time(self) -> float:
        """10 time constants of the first-order parts of steps 1-3 [s]: the suspension's ``C/K``
        (body sensors) and the tyre's ``Ct/Kt``. (The body's free vibration with axle sensors is
        fitted instead, :meth:`transient_basis`.)"""
        tau = max(self.ct1 / self.kt1, self.ct2 / self.kt2)
        if self.sensors == "body":
            tau = max(tau, self.c1 / self.k1, self.c2 / self.k2)
        return 10.0 * tau

    def static_axle_loads(self, g: float = STANDARD_GRAVITY) -> tuple[float, float]:
        """``P1 = m_s g D2/L + m_a1 g``, ``P2 = m_s g D1/L + m_a2 g`` [N]."""
        g = positive("g", g)
        w = self.body_mass * g
        return (
            w * self.d2 / self.wheelbase + self.axle_mass1 * g,
            w * self.d1 / self.wheelbase + self.axle_mass2 * g,
        )

    def road_load(self, w_contact: NDArray[Float], w_contact_rate: NDArray[Float]) -> NDArray[Float]:
        """Generalised force (n, 4): ``(0, 0, Kt_1 w_1 + Ct_1 ẇ_1, Kt_2 w_2 + Ct_2 ẇ_2)``."""
        kt = np.array([self.kt1, self.kt2])
        ct = np.array([self.ct1, self.ct2])
        out = np.zeros((w_contact.shape[0], 4), dtype=np.result_type(w_contact, w_contact_rate, Float))
        out[:, 2:] = w_contact * kt + w_contact_rate * ct
        return out

    def tyre_forces(
        self,
        q: NDArray[Float],
        q_rate: NDArray[Float],
        w_contact: NDArray[Float],
        w_contact_rate: NDArray[Float],
    ) -> NDArray[Float]:
        """``F_t,i = Kt_i (y_ai − w_i) + Ct_i (ẏ_ai − ẇ_i)`` (n, 2) [N]."""
        kt = np.array([self.kt1, self.kt2])
        ct = np.array([self.ct1, self.ct2])
        return kt * (q[:, 2:] - w_contact) + ct * (q_rate[:, 2:] - w_contact_rate)

    def axle_accelerations(self, q_acc: NDArray[Float]) -> NDArray[Float]:
        """What the accelerometers read (n, 2) [m/s²]: ``ÿ_a`` (axle) or ``T q̈_b`` (body)."""
        if self.sensors == "axle":
            return np.ascontiguousarray(q_acc[:, 2:4])
        return q_acc[:, :2] @ self.contact_matrix.T


register_vehicle_model(
    "half_car_axles",
    HalfCarAxles,
    presets={"two_axle_truck": HalfCarAxles.two_axle_truck},
    default_preset="two_axle_truck",
)

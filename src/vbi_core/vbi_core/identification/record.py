"""What the instrumented vehicle measures: axle accelerations and front-axle position."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._validate import finite_array, positive, positive_int
from ..errors import DataError
from ..simulation.crossing import Crossing

__all__ = ["AxleRecord"]

Float = np.float64


@dataclass(frozen=True, eq=False)
class AxleRecord:
    """Uniformly sampled axle accelerations with the front axle's road position.

    Parameters
    ----------
    acceleration : array_like, shape (n, 2)
        Vertical acceleration of axle 1 (front) and axle 2 (rear) [m/s²], gravity removed.
    position : array_like, shape (n,)
        Front-axle road distance [m], 0 at the bridge entrance support; strictly increasing.
    sampling_rate : float
        [Hz].
    t0 : float
        Time of the first sample [s], e.g. an epoch stamp (~1.8e9 s): only reported (the
        estimate's ``enter_time``/``exit_time``); every numerical step uses :attr:`elapsed`, so
        the answer does not depend on the epoch of the stamps.
    """

    acceleration: NDArray[Float]
    position: NDArray[Float]
    sampling_rate: float
    t0: float = 0.0

    def __post_init__(self) -> None:
        acc = finite_array("acceleration", self.acceleration, ndim=2)
        pos = finite_array("position", self.position, ndim=1)
        positive("sampling_rate", self.sampling_rate)
        if not 1.0 <= self.sampling_rate <= 1.0e6:
            raise DataError(f"sampling_rate must be in [1, 1e6] Hz (got {self.sampling_rate!r})")
        if acc.shape[1] != 2:
            raise DataError(f"acceleration must have 2 columns (front, rear axle); got shape {acc.shape}")
        if acc.shape[0] != pos.shape[0]:
            raise DataError(
                f"acceleration and position must have the same length (got {acc.shape[0]} and {pos.shape[0]})"
            )
        if pos.size < 16:
            raise DataError(f"a record needs at least 16 samples (got {pos.size})")
        steps = np.diff(pos)
        if np.any(steps <= 0.0):
            bad = int(np.flatnonzero(steps <= 0.0)[0])
            raise DataError(
                f"position must increase strictly (sample {bad + 1}: {pos[bad + 1]:.6g} m "
                f"after {pos[bad]:.6g} m)"
            )
        object.__setattr__(self, "acceleration", acc)
        object.__setattr__(self, "position", pos)

    @property
    def n_samples(self) -> int:
        return int(self.position.size)

    @property
    def time(self) -> NDArray[Float]:
        """Sample times ``t0 + elapsed`` [s]: for reporting only (at an epoch of 1.8e9 s a float
        resolves 0.24 µs, and least squares in such times are ill-conditioned)."""
        return self.t0 + self.elapsed

    @property
    def elapsed(self) -> NDArray[Float]:
        """Time since the first sample [s]: what every numerical step uses (computed once; a
        read-only array)."""
        t = self.__dict__.get("_elapsed")
        if t is None:
            t = np.arange(self.n_samples, dtype=np.float64) / self.sampling_rate
            t.flags.writeable = False
            self.__dict__["_elapsed"] = t
        return t

    def time_at(self, elapsed: float) -> float:
        """The absolute time [s] of a time ``elapsed`` [s] after the first sample."""
        return float(self.t0 + elapsed)

    @property
    def speed(self) -> float:
        """Mean speed [m/s]."""
        return float((self.position[-1] - self.position[0]) * self.sampling_rate / (self.n_samples - 1))

    @classmethod
    def from_crossing(
        cls,
        crossing: Crossing,
        *,
        pre_roll: float = 0.25,
        approach: float = 0.0,
        run_out: float = 0.0,
        measured: bool = True,
        decimate: int = 1,
    ) -> tuple[AxleRecord, NDArray[Float]]:
        """The record of a simulated crossing, and the true body state at its first sample.

        Parameters
        ----------
        crossing : Crossing
        pre_roll : float
            Seconds of data kept before the front axle enters the bridge [s].
        approach : float
            Also keep at least this road before the entrance [m] (what the approach-road
            calibration needs; as much as the crossing has when it has less).
        run_out : float
            Road kept after the rear axle leaves the bridge [m] (as much as there is).
        measured : bool
            Use the noisy measured accelerations (default) or the true ones.
        decimate : int
            Keep every ``decimate``-th sample (data from a finer simulation, measured at a lower
            rate; no anti-alias filter, the content above the new Nyquist rate is negligible).

        Returns
        -------
        record : AxleRecord
        initial_state : ndarray, shape (4,)
            True ``(y_s, θ_s, ẏ_s, θ̇_s)`` at the record's first sample.
        """
        positive_int("decimate", decimate, maximum=64)
        fs = crossing.sampling_rate
        start = max(0, crossing.enter_index - round(pre_roll * fs))
        if approach > 0.0:
            start = min(start, int(np.searchsorted(crossing.position, -approach)))
        start -= start % decimate  # keep the decimated grid aligned with sample 0
        stop = crossing.exit_index
        if run_out > 0.0:
            stop = max(stop, int(np.searchsorted(crossing.position, crossing.position[stop] + run_out)))
        sl = slice(start, min(stop + decimate, crossing.position.size), decimate)
        acc = crossing.measured_acceleration if measured else crossing.acceleration
        rec = cls(
            acceleration=acc[sl].copy(),
            position=crossing.position[sl].copy(),
            sampling_rate=fs / decimate,
            t0=float(crossing.time[start]),
        )
        return rec, crossing.body_state[start].copy()

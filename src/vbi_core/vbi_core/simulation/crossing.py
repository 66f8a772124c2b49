"""The result of a simulated drive over the bridge, with its ground truth, saved as ``.npz``."""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..config.scenario import Scenario
from ..errors import DataError

__all__ = ["Crossing", "load_crossing"]

Float = np.float64


@dataclass(frozen=True, eq=False)
class Crossing:
    """A drive from the start of the approach until the rear axle leaves the bridge (+ run-out).

    Arrays are sampled at ``t = n / sampling_rate``; axis 1 of the (n, 2) arrays is the axle
    (0 = front, axle 1 of the paper; 1 = rear). Displacements are positive up.

    Attributes
    ----------
    scenario : Scenario
    time : (n,) [s]
    position : (n,) front-axle road distance [m], 0 at the bridge entrance support
    acceleration : (n, 2) true axle accelerations, eq. (8) [m/s²] (gravity excluded)
    measured_acceleration : (n, 2) accelerations with the measurement noise [m/s²]
    noise_sigma : (2,) noise standard deviation per axle [m/s²] (0 when noise-free)
    contact_force : (n, 2) total wheel forces ``R_i``, eq. (5) [N]
    bridge_displacement : (n, 2) bridge displacement under each wheel ``w_b,i`` [m]
    midspan_displacement : (n,) bridge displacement at midspan [m]
    profile : (n, 2) road elevation under each wheel ``r_i`` [m]
    body_state : (n, 4) ``(y_s, θ_s, ẏ_s, θ̇_s)`` [m, rad, m/s, rad/s]
    enter_index : first sample with the front axle on the bridge
    exit_index : first sample with the rear axle past the bridge
    iterations : coupling iterations to convergence
    max_change : relative change of ``w_b`` in the last iteration
    """

    scenario: Scenario
    time: NDArray[Float]
    position: NDArray[Float]
    acceleration: NDArray[Float]
    measured_acceleration: NDArray[Float]
    noise_sigma: NDArray[Float]
    contact_force: NDArray[Float]
    bridge_displacement: NDArray[Float]
    midspan_displacement: NDArray[Float]
    profile: NDArray[Float]
    body_state: NDArray[Float]
    enter_index: int
    exit_index: int
    iterations: int
    max_change: float

    @property
    def sampling_rate(self) -> float:
        """[Hz]."""
        return self.scenario.sampling_rate

    @property
    def window(self) -> slice:
        """Samples from the front axle entering to the rear axle leaving the bridge."""
        return slice(self.enter_index, self.exit_index + 1)

    @property
    def initial_state(self) -> NDArray[Float]:
        """True ``(y_s, θ_s, ẏ_s, θ̇_s)`` at the start of :attr:`window`."""
        return self.body_state[self.enter_index].copy()

    def summary(self) -> str:
        """A few lines for humans."""
        sc = self.scenario
        w = self.window
        acc = self.acceleration[w]
        return "\n".join(
            [
                f"bridge      {sc.bridge.span:g} m, xi = {100 * sc.bridge.damping_ratio:.2f} %, "
                f"{sc.bridge.n_elements} elements",
                f"vehicle     {sc.speed:g} m/s, road {sc.road.kind} {sc.road.road_class}, "
                f"approach {sc.approach:g} m",
                f"samples     {self.time.size} at {sc.sampling_rate:g} Hz ({self.time[-1]:.3f} s); "
                f"on bridge {w.stop - w.start}",
                f"coupling    {self.iterations} iterations, last change {100 * self.max_change:.2e} %",
                f"midspan     min {1e3 * self.midspan_displacement.min():.3f} mm",
                f"axle acc    rms front {np.sqrt(np.mean(acc[:, 0] ** 2)):.4f}, rear "
                f"{np.sqrt(np.mean(acc[:, 1] ** 2)):.4f} m/s^2 (on bridge)",
            ]
        )

    @property
    def speed(self) -> NDArray[Float]:
        """Vehicle speed at every sample [m/s], shape (n,) (``v² = v_bridge² + 2 a x``)."""
        sc = self.scenario
        if sc.acceleration == 0.0:
            return np.full(self.time.size, sc.speed)
        return np.sqrt(np.maximum(sc.speed**2 + 2.0 * sc.acceleration * self.position, 0.0))

    def save(self, path: str | Path) -> Path:
        """Write an ``.npz`` with every array and the scenario as JSON; returns the path."""
        p = Path(path)
        arrays = {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if isinstance(getattr(self, f.name), np.ndarray)
        }
        meta = {
            "scenario": self.scenario.to_dict(),
            "enter_index": self.enter_index,
            "exit_index": self.exit_index,
            "iterations": self.iterations,
            "max_change": self.max_change,
            "format": "vbi-crossing-1",
        }
        with p.open("wb") as fh:
            np.savez_compressed(fh, meta=np.array(json.dumps(meta)), **arrays)
        return p


def load_crossing(path: str | Path) -> Crossing:
    """Read a crossing written by :meth:`Crossing.save`."""
    p = Path(path)
    try:
        with np.load(p, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            arrays = {k: data[k] for k in data.files if k != "meta"}
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as err:
        raise DataError(f"{p}: not a vbi crossing file ({err or type(err).__name__})") from err
    if meta.get("format") != "vbi-crossing-1":
        raise DataError(f"{p}: unknown crossing format {meta.get('format')!r}")
    return Crossing(
        scenario=Scenario.from_dict(meta["scenario"]),
        enter_index=int(meta["enter_index"]),
        exit_index=int(meta["exit_index"]),
        iterations=int(meta["iterations"]),
        max_change=float(meta["max_change"]),
        **arrays,
    )

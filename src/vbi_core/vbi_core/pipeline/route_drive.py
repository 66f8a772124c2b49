"""The simulated drive over a catalogued route (issue 26): what ``vbi_sim_node`` publishes when
the configuration names a ``bridge_catalog``.

One pass (a "crossing" of the simulator) drives every catalogued bridge that has an
``entrance``, in the order of the entrances. Each bridge is simulated as its own crossing
(:func:`~vbi_core.simulation.simulate_crossing`) with the catalog's model (its
``damping_ratio`` the simulated truth) and the configuration's vehicle, speed, road and noise;
its approach road is the road from where the previous bridge's drive ended (the first: from
the odometry's 0) to its entrance, and the drives are joined end to end, the odometry and the
clock running on. Each bridge's drive starts at static equilibrium: its approach must be at
least the configured ``approach`` so that the start-up transient has died out before the road
the identifier keeps. Segment ``i`` of pass ``k`` has the seeds of
:meth:`~vbi_core.pipeline.config.PipelineConfig.scenario_for` ``(k * n + i)`` (``n`` bridges).

Without a catalog the drive is the one configured bridge at ``approach``, as before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config.scenario import Scenario
from ..errors import ConfigError
from ..io.drive import DriveMessages, drive_messages
from ..simulation.interaction import simulate_crossing
from .config import PipelineConfig

__all__ = ["RouteDrive", "RouteSegment", "join_drives", "route_drive", "route_segments"]


@dataclass(frozen=True)
class RouteSegment:
    """One bridge's part of a simulated drive.

    Attributes
    ----------
    bridge_id : str
        The catalog's id ("" without a catalog).
    scenario : Scenario
        What is simulated: the bridge's model, its approach road from the segment's start.
    entrance : float
        Odometry x of the bridge's entrance [m].
    """

    bridge_id: str
    scenario: Scenario
    entrance: float


@dataclass(frozen=True, eq=False)
class RouteDrive:
    """A simulated pass: its messages, its segments, and per segment the index of its first
    sample and of the first sample with the front axle on the bridge."""

    messages: DriveMessages
    segments: tuple[RouteSegment, ...]
    starts: tuple[int, ...]
    entrances: tuple[int, ...]


def route_segments(cfg: PipelineConfig, crossing: int) -> tuple[RouteSegment, ...]:
    """The segments of pass number ``crossing`` (module docstring).

    Raises
    ------
    ConfigError
        A catalog with no bridge placed by ``entrance`` (bridges found by GNSS only cannot be
        simulated), or an approach shorter than the configured ``approach``, naming the bridge.
    """
    cat = cfg.catalog()
    if cat is None:
        return (RouteSegment("", cfg.scenario_for(crossing), cfg.bridge_start),)
    placed = sorted((b for b in cat if math.isfinite(b.entrance)), key=lambda b: b.entrance)
    if not placed:
        raise ConfigError(
            "bridge catalog: the simulator drives the catalogued bridges by their entrance; none has one"
        )
    least = cfg.scenario.approach
    out: list[RouteSegment] = []
    x = 0.0  # odometry x where the next segment's road starts
    for i, b in enumerate(placed):
        base = cfg.scenario_for(crossing * len(placed) + i)
        approach = b.entrance - x
        if not approach >= least:
            after = f"the drive over {out[-1].bridge_id} ends at {x:.3f} m" if out else "from 0 m"
            raise ConfigError(
                f"bridge catalog: {b.id} (entrance {b.entrance:g} m) leaves {approach:.3f} m of approach "
                f"road ({after}); the simulator needs at least approach = {least:g} m before each bridge: "
                "move the bridge on, or lower approach"
            )
        sc = base.replace(bridge=b.bridge, approach=approach)
        out.append(RouteSegment(b.id, sc, b.entrance))
        # the next segment starts one sample on from this one's last (its odometry runs on)
        x = b.entrance + _next_sample(sc)
    return tuple(out)


def _next_sample(sc: Scenario) -> float:
    """Road position [m, from the entrance] one sample after the last of ``sc``'s simulation
    (:func:`~vbi_core.simulation.simulate_crossing`'s time grid: the first sample at or past
    the run-out's end)."""
    dt = 1.0 / sc.sampling_rate
    n = math.ceil(sc.duration / dt - 1e-9) + 1
    t = n * dt
    return -sc.approach + sc.speed_at(-sc.approach) * t + 0.5 * sc.acceleration * t**2


def join_drives(parts: list[DriveMessages]) -> DriveMessages:
    """Drives one after the other as one (their stamps and odometry already running on)."""
    offsets = np.cumsum([0] + [p.stamps_ns.size for p in parts[:-1]])
    return DriveMessages(
        stamps_ns=np.concatenate([p.stamps_ns for p in parts]),
        front=[m for p in parts for m in p.front],
        rear=[m for p in parts for m in p.rear],
        odom_index=np.concatenate([p.odom_index + o for p, o in zip(parts, offsets, strict=True)]),
        odom=[m for p in parts for m in p.odom],
        midspan=[m for p in parts for m in p.midspan],
        true_damping=parts[0].true_damping,
    )


def route_drive(cfg: PipelineConfig, crossing: int, *, t0_ns: int = 0) -> RouteDrive:
    """Pass number ``crossing`` simulated and serialised, its first sample stamped ``t0_ns``
    [ns] (each later segment one sample period after the one before)."""
    segments = route_segments(cfg, crossing)
    parts: list[DriveMessages] = []
    starts: list[int] = []
    entrances: list[int] = []
    t, n = t0_ns, 0
    for seg in segments:
        cr = simulate_crossing(seg.scenario)
        d = drive_messages(cr, bridge_start=seg.entrance, t0_ns=t)
        parts.append(d)
        starts.append(n)
        entrances.append(n + int(np.searchsorted(cr.position, 0.0)))
        n += d.stamps_ns.size
        t = int(d.stamps_ns[-1]) + round(1e9 / seg.scenario.sampling_rate)
    return RouteDrive(join_drives(parts), segments, tuple(starts), tuple(entrances))

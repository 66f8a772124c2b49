"""How the road profile of a simulated drive is built: ISO 8608, smooth, or a measured file,
with the optional pothole and tyre footprint."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from .._validate import one_of
from ..errors import ConfigError
from ..models.road import ISO8608_CLASSES, RoadProfile, iso8608_profile, load_profile, pothole, smooth_profile
from ..parameters import PARAMETERS, check

__all__ = ["ROAD_KINDS", "RoadKind", "RoadSpec"]

RoadKind = Literal["iso8608", "smooth", "file"]
ROAD_KINDS: tuple[str, ...] = PARAMETERS["road.kind"].choices or ()


@dataclass(frozen=True)
class RoadSpec:
    """How to build the road profile.

    Parameters
    ----------
    kind : {"iso8608", "smooth", "file"}
    road_class : {"A", ..., "H"}
        ISO 8608 class (``kind="iso8608"``).
    seed : int
        Seed of the random phases.
    n_min, n_max : float
        ISO 8608 band [cycle/m].
    file : str
        Two-column text file, distance [m] and elevation [m] (``kind="file"``); the distance is
        road distance with 0 at the bridge entrance support.
    pothole : bool
        Add the paper's pothole (section 4.8) ending at ``pothole_end`` [m].
    pothole_end : float
        Road distance at which the pothole ends [m] (default 0.5 m before the entrance).
    footprint : float
        Tyre-footprint moving-average length [m]; 0 disables it (the paper's 0.24 m is optional).
    dx : float
        Profile grid spacing [m].
    """

    kind: RoadKind = "iso8608"
    road_class: str = "A"
    seed: int = 1
    n_min: float = 0.01
    n_max: float = 4.0
    file: str = ""
    pothole: bool = False
    pothole_end: float = -0.5
    footprint: float = 0.0
    dx: float = 0.005

    def __post_init__(self) -> None:
        for name in ("kind", "road_class", "seed", "n_min", "n_max", "file", "pothole", "pothole_end"):
            check(f"road.{name}", getattr(self, name))
        one_of("road.road_class", self.road_class, tuple(ISO8608_CLASSES))
        if not self.n_max > self.n_min:
            raise ConfigError(f"road.n_max must be > road.n_min = {self.n_min:g} (got {self.n_max!r})")
        if self.kind == "file" and not self.file:
            raise ConfigError("road.file must name a profile file when road.kind is 'file'")
        check("road.footprint", self.footprint)
        check("road.dx", self.dx)

    def build(self, x0: float, x1: float) -> RoadProfile:
        """The profile over road distances ``[x0, x1]`` [m]."""
        prof: RoadProfile
        if self.kind == "iso8608":
            prof = iso8608_profile(
                self.road_class, x0, x1, seed=self.seed, dx=self.dx, n_min=self.n_min, n_max=self.n_max
            )
        elif self.kind == "smooth":
            prof = smooth_profile(x0, x1, dx=self.dx)
        else:
            prof = load_profile(self.file, dx=self.dx)
            if not prof.covers(x0, x1):
                raise ConfigError(
                    f"road.file {self.file!r} covers [{prof.x0:g}, {prof.x_end:g}] m but the drive "
                    f"needs [{x0:g}, {x1:g}] m"
                )
        if self.footprint > 0.0:
            prof = prof.with_footprint(self.footprint)
        if self.pothole:
            prof = prof + pothole(x0, x1, end=self.pothole_end, dx=self.dx)
        return prof

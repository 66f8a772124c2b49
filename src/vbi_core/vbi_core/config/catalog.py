"""A bridge catalog: every bridge on a route, its model and where it is (issue 26).

A catalog file (``bridge_catalog: FILE``, a parameter of the nodes and ``vbi identify``) is YAML
or CSV. YAML: a list of bridges, or a mapping with the key ``bridges`` holding one::

    bridges:
      - id: river_crossing
        entrance: 120.0          # odometry distance of the entrance support along the route [m]
        span: 21.0               # the keys of bridge.* (span, youngs_modulus, second_moment,
        second_moment: 1.02      # mass_per_length, damping_ratio, stiffness_factor, n_elements,
        mass_per_length: 29500.0 # preset)
        latitude: 48.1375        # optional: the entrance's position [deg] (WGS 84)
        longitude: 11.5755
        direction: 87.0          # optional: direction of travel over the bridge [deg from north]

CSV: one header row with the same keys, one row per bridge (empty cells: not given).

Examples
--------
>>> cat = BridgeCatalog.from_entries([{"id": "a", "entrance": 50.0, "span": 18.0}])
>>> cat["a"].bridge.span, cat["a"].entrance
(18.0, 50.0)
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import io
import itertools
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..models.bridge import Bridge
from .files import parse_yaml, read_yaml
from .scenario import Scenario

__all__ = ["BridgeCatalog", "CatalogBridge", "load_catalog"]

#: Keys of a catalog entry that are not the bridge model's (``bridge.*``).
PLACE_KEYS = ("id", "entrance", "latitude", "longitude", "direction")
#: The bridge model's keys (those of ``bridge.*`` in a parameter file).
MODEL_KEYS = (*(f.name for f in dataclasses.fields(Bridge)), "preset")
#: Largest catalog file read [bytes] (a few thousand bridges).
MAX_CSV_BYTES = 4 * 2**20
_ID = re.compile(r"^[A-Za-z0-9_.\-]{1,64}$")


@dataclass(frozen=True)
class CatalogBridge:
    """One catalogued bridge.

    Parameters
    ----------
    id : str
        Its name (letters, digits, ``_ . -``; at most 64 characters), unique in the catalog.
    bridge : Bridge
        Its model (the identification's; ``damping_ratio`` is only the simulator's truth).
    entrance : float
        Odometry distance of the entrance support along the route [m]; NaN (left out) for a
        bridge found by position only (``latitude``/``longitude`` and ``gnss_radius``).
    latitude, longitude : float
        The entrance's position [deg] (WGS 84); NaN when not given.
    direction : float
        Direction of travel over the bridge [deg clockwise from north]; NaN when not given.
    """

    id: str
    bridge: Bridge
    entrance: float = math.nan
    latitude: float = math.nan
    longitude: float = math.nan
    direction: float = math.nan

    def __post_init__(self) -> None:
        if not isinstance(self.id, str) or not _ID.match(self.id):
            raise ConfigError(f"bridge catalog: id {self.id!r} must be 1-64 letters, digits, '_', '.' or '-'")
        located = math.isfinite(self.latitude) and math.isfinite(self.longitude)
        if not (math.isfinite(self.entrance) and self.entrance >= 0.0) and not (
            math.isnan(self.entrance) and located
        ):
            raise ConfigError(
                f"bridge catalog: {self.id}: entrance must be >= 0 m (got {self.entrance!r}); it may be "
                "left out only when latitude and longitude are given (bridges found by GNSS)"
            )
        for name, lim in (("latitude", 90.0), ("longitude", 180.0)):
            v = getattr(self, name)
            if not (math.isnan(v) or -lim <= v <= lim):
                raise ConfigError(
                    f"bridge catalog: {self.id}: {name} must be in [-{lim:g}, {lim:g}] deg (got {v!r})"
                )
        if not (math.isnan(self.direction) or 0.0 <= self.direction < 360.0):
            raise ConfigError(
                f"bridge catalog: {self.id}: direction must be in [0, 360) deg (got {self.direction!r})"
            )

    @property
    def exit(self) -> float:
        """Odometry distance of the exit support [m]."""
        return self.entrance + self.bridge.span


@dataclass(frozen=True)
class BridgeCatalog:
    """The bridges of a route, by id (in the file's order)."""

    bridges: tuple[CatalogBridge, ...]

    def __post_init__(self) -> None:
        if not self.bridges:
            raise ConfigError("bridge catalog: no bridge listed")
        seen: set[str] = set()
        for b in self.bridges:
            if b.id in seen:
                raise ConfigError(f"bridge catalog: id {b.id!r} is listed twice")
            seen.add(b.id)
        spans = sorted((b for b in self.bridges if math.isfinite(b.entrance)), key=lambda b: b.entrance)
        for a, b in itertools.pairwise(spans):
            if b.entrance < a.exit:
                raise ConfigError(
                    f"bridge catalog: {a.id} ({a.entrance:g}-{a.exit:g} m) and {b.id} "
                    f"(from {b.entrance:g} m) overlap along the route"
                )

    def __getitem__(self, bridge_id: str) -> CatalogBridge:
        for b in self.bridges:
            if b.id == bridge_id:
                return b
        raise ConfigError(
            f"bridge {bridge_id!r} is not in the catalog (ids: {', '.join(b.id for b in self.bridges)})"
        )

    def __iter__(self) -> Iterator[CatalogBridge]:
        return iter(self.bridges)

    def __len__(self) -> int:
        return len(self.bridges)

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(b.id for b in self.bridges)

    @classmethod
    def from_entries(
        cls, entries: Sequence[Mapping[str, Any]], *, where: str = "bridge catalog"
    ) -> BridgeCatalog:
        """From plain entries (each a mapping of the keys in the module docstring)."""
        if not isinstance(entries, Sequence) or isinstance(entries, (str, bytes)):
            raise ConfigError(f"{where}: expected a list of bridges")
        return cls(tuple(_entry(e, where, i) for i, e in enumerate(entries)))


def _entry(raw: Any, where: str, i: int) -> CatalogBridge:
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{where}: bridge {i} must be a mapping of keys (got {type(raw).__name__})")
    e = {str(k): v for k, v in raw.items() if v is not None and v != ""}
    unknown = sorted(set(e) - set(PLACE_KEYS) - set(MODEL_KEYS))
    if unknown:
        raise ConfigError(
            f"{where}: bridge {i}: unknown key(s) {', '.join(unknown)}; allowed: "
            f"{', '.join(PLACE_KEYS + MODEL_KEYS)}"
        )
    for key in ("id", "entrance"):
        if key not in e and not (key == "entrance" and "latitude" in e and "longitude" in e):
            raise ConfigError(f"{where}: bridge {i} has no {key!r}")
    model = {f"bridge.{k}": e[k] for k in MODEL_KEYS if k in e}
    try:
        bridge = Scenario.from_dict(model).bridge
    except ConfigError as err:
        raise ConfigError(f"{where}: bridge {e['id']!r}: {err}") from err
    place: dict[str, float] = {}
    for key in PLACE_KEYS[1:]:
        if key in e:
            try:
                place[key] = float(e[key])
            except (TypeError, ValueError) as err:
                raise ConfigError(
                    f"{where}: bridge {e['id']!r}: {key} must be a number (got {e[key]!r})"
                ) from err
    return CatalogBridge(id=str(e["id"]), bridge=bridge, **place)


def _csv_value(text: str) -> Any:
    """A CSV cell as YAML would read it (numbers as numbers, the rest as text)."""
    text = text.strip()
    if not text:
        return None
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def _read_csv(path: Path) -> list[dict[str, Any]]:
    try:
        data = path.read_bytes()[: MAX_CSV_BYTES + 1]
    except OSError as err:
        raise ConfigError(f"cannot read bridge catalog {str(path)!r}: {err.strerror}") from err
    if len(data) > MAX_CSV_BYTES:
        raise ConfigError(f"bridge catalog {str(path)!r} is larger than {MAX_CSV_BYTES} bytes")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise ConfigError(f"bridge catalog {str(path)!r} is not UTF-8 text") from err
    rows = list(csv.DictReader(io.StringIO(text)))
    out = []
    for r in rows:
        if None in r:
            raise ConfigError(f"bridge catalog {str(path)!r}: a row has more cells than the header")
        out.append({k.strip(): _csv_value(v or "") for k, v in r.items() if k})
    return out


@functools.lru_cache(maxsize=16)
def _load(path: str, mtime_ns: int, size: int) -> BridgeCatalog:
    p = Path(path)
    where = f"bridge catalog {path!r}"
    if p.suffix.lower() == ".csv":
        return BridgeCatalog.from_entries(_read_csv(p), where=where)
    doc = read_yaml(p, "bridge catalog")
    if isinstance(doc, Mapping):
        if "bridges" not in doc:
            raise ConfigError(f"{where}: expected a list of bridges or a mapping with the key 'bridges'")
        doc = doc["bridges"]
    return BridgeCatalog.from_entries(doc, where=where)


def load_catalog(path: str | Path) -> BridgeCatalog:
    """Read a catalog file (``.csv``: CSV; anything else: YAML), cached while the file is unchanged."""
    p = Path(path)
    try:
        st = p.stat()
    except OSError as err:
        raise ConfigError(f"cannot read bridge catalog {str(p)!r}: {err.strerror}") from err
    return _load(str(p), st.st_mtime_ns, st.st_size)


def parse_catalog(text: str) -> BridgeCatalog:
    """A YAML catalog given as text (tests, examples)."""
    doc = parse_yaml(text, "bridge catalog")
    if isinstance(doc, Mapping):
        doc = doc.get("bridges")
    return BridgeCatalog.from_entries(doc)

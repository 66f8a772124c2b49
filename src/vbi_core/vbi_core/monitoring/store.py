"""The estimate store: every crossing's estimate in one SQLite file (issue 26).

One row per crossing: the bridge, the vehicle (its namespace), the crossing's time, ξ with its
standard error and 90 % interval, status and reason, the calibration, and where it came from
(the bag or live topic and the crossing's number there). The row's key is (bridge, vehicle,
crossing end to the millisecond), so writing the same crossing twice, e.g. ``vbi identify BAG
--store S`` run twice, keeps one row (the later write replaces the earlier). Every row is its
own transaction in WAL mode with ``synchronous=FULL``: a writer killed mid-write loses at most
the row being written, and the store opens afterwards with every row committed before. The schema is versioned
(``PRAGMA user_version``) and migrated forward when an older store is opened.

Examples
--------
>>> import tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "s.sqlite"
>>> with EstimateStore(path) as s:
...     s.add(StoredEstimate(bridge_id="b1", vehicle="/car1", crossing_time=1.8e9, damping=0.02))
...     s.add(StoredEstimate(bridge_id="b1", vehicle="/car1", crossing_time=1.8e9, damping=0.021))
...     [r.damping for r in s.records()]
[0.021]
"""

from __future__ import annotations

import dataclasses
import json
import math
import sqlite3
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import DataError
from ..identification.estimate import DampingEstimate

if TYPE_CHECKING:
    from ..studies.bags import BagCrossing

__all__ = ["SCHEMA_VERSION", "EstimateStore", "StoredEstimate", "record_from_estimate", "records_from_bags"]

#: The schema each migration leads to: MIGRATIONS[k] takes version k to k + 1.
MIGRATIONS: tuple[str, ...] = (
    # 0 -> 1: the estimates
    """
    CREATE TABLE estimates (
        bridge_id TEXT NOT NULL,
        vehicle TEXT NOT NULL,
        crossing_ms INTEGER NOT NULL,
        crossing_time REAL NOT NULL,
        enter_time REAL,
        damping REAL,
        std REAL,
        interval_low REAL,
        interval_high REAL,
        status TEXT NOT NULL,
        reason TEXT NOT NULL DEFAULT '',
        calibration TEXT NOT NULL DEFAULT '{}',
        source TEXT NOT NULL DEFAULT '',
        crossing_index INTEGER NOT NULL DEFAULT 0,
        written_at REAL NOT NULL,
        PRIMARY KEY (bridge_id, vehicle, crossing_ms)
    );
    """,
    # 1 -> 2: the speed and the calibration's status as columns, an index by time
    """
    ALTER TABLE estimates ADD COLUMN speed REAL;
    ALTER TABLE estimates ADD COLUMN calibration_status TEXT NOT NULL DEFAULT '';
    UPDATE estimates SET calibration_status = COALESCE(json_extract(calibration, '$.status'), '');
    CREATE INDEX estimates_by_time ON estimates (bridge_id, crossing_time);
    """,
)
#: The schema version this code writes.
SCHEMA_VERSION = len(MIGRATIONS)

_COLUMNS = (
    "bridge_id",
    "vehicle",
    "crossing_ms",
    "crossing_time",
    "enter_time",
    "damping",
    "std",
    "interval_low",
    "interval_high",
    "status",
    "reason",
    "calibration",
    "source",
    "crossing_index",
    "written_at",
    "speed",
    "calibration_status",
)


def _num(v: Any) -> float:
    return math.nan if v is None else float(v)


def _sql(v: float) -> float | None:
    return None if not math.isfinite(v) else float(v)


@dataclass(frozen=True, kw_only=True)
class StoredEstimate:
    """One crossing's estimate as the store holds it.

    Parameters
    ----------
    bridge_id, vehicle : str
        The bridge crossed and the vehicle (its namespace, e.g. ``/car1``).
    crossing_time : float
        The crossing's end (rear axle leaving the bridge) on the data's clock [s]; the key.
    enter_time : float
        Front axle entering [s] (NaN: unknown).
    damping, std : float
        Refined ξ and its standard error [-] (NaN where not computed).
    interval : tuple of float
        90 % interval [-].
    status, reason : str
    speed : float
        Mean speed [m/s].
    calibration : dict
        The approach-road calibration (:meth:`VehicleCalibration.to_dict`).
    source : str
        Where it came from: the bag's path or the live topic.
    crossing_index : int
        The crossing's number in its source.
    """

    bridge_id: str
    vehicle: str
    crossing_time: float
    enter_time: float = math.nan
    damping: float = math.nan
    std: float = math.nan
    interval: tuple[float, float] = (math.nan, math.nan)
    status: str = "ok"
    reason: str = ""
    speed: float = math.nan
    calibration: dict[str, Any] = dataclasses.field(default_factory=dict)
    source: str = ""
    crossing_index: int = 0

    def __post_init__(self) -> None:
        if not self.bridge_id or not self.vehicle:
            raise DataError(
                f"a stored estimate needs a bridge and a vehicle (got {self.bridge_id!r}, {self.vehicle!r})"
            )
        if not math.isfinite(self.crossing_time):
            raise DataError(f"a stored estimate needs its crossing's time (got {self.crossing_time!r})")

    @property
    def crossing_ms(self) -> int:
        """The key's time: the crossing's end to the millisecond."""
        return round(self.crossing_time * 1e3)

    @property
    def usable(self) -> bool:
        """Enters the fusion and the change test: ``ok`` or ``low_confidence`` with a finite ξ
        and standard error."""
        return self.status in ("ok", "low_confidence") and math.isfinite(self.damping) and self.std > 0

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["interval"] = list(self.interval)
        return d


def record_from_estimate(
    est: DampingEstimate,
    *,
    bridge_id: str,
    vehicle: str,
    source: str,
    crossing_index: int,
    end_ns: int = 0,
) -> StoredEstimate | None:
    """The store's row of an estimate; ``None`` when the crossing has no time (nothing was read)."""
    t = est.exit_time if math.isfinite(est.exit_time) else (end_ns * 1e-9 if end_ns else math.nan)
    if not math.isfinite(t) or not bridge_id:
        return None
    return StoredEstimate(
        bridge_id=bridge_id,
        vehicle=vehicle,
        crossing_time=t,
        enter_time=est.enter_time,
        damping=est.damping_refined,
        std=est.std,
        interval=(float(est.interval[0]), float(est.interval[1])),
        status=est.status,
        reason=est.reason,
        speed=est.speed,
        calibration=est.calibration.to_dict(),
        source=source,
        crossing_index=crossing_index,
    )


def records_from_bags(bags: Sequence[BagCrossing], *, vehicle: str) -> list[StoredEstimate]:
    """The rows of ``vbi identify``'s crossings (those with a bridge and a time)."""
    out = []
    for b in bags:
        c = b.case.crossing
        if b.case.config.catalog() is not None and not c.bridge_id:
            continue  # an unreadable remainder of a bag: no bridge
        r = record_from_estimate(
            b.estimate,
            bridge_id=b.bridge_id,
            vehicle=vehicle,
            source=b.case.bag,
            crossing_index=c.index,
            end_ns=c.end_ns,
        )
        if r is not None:
            out.append(r)
    return out


class EstimateStore:
    """The SQLite estimate store (a context manager; see the module docstring).

    Parameters
    ----------
    path : path
        The store's file; created when missing.

    One connection; a caller that writes from several threads serialises its calls (the nodes
    hold a lock).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self._db = sqlite3.connect(
                str(self.path), timeout=10.0, isolation_level=None, check_same_thread=False
            )
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=FULL")
            self._migrate()
        except sqlite3.DatabaseError as err:
            raise DataError(f"estimate store {str(self.path)!r} cannot be opened: {err}") from err

    def _migrate(self) -> None:
        version = int(self._db.execute("PRAGMA user_version").fetchone()[0])
        if version > SCHEMA_VERSION:
            raise DataError(
                f"estimate store {str(self.path)!r} has schema version {version}; this vbi reads up to "
                f"{SCHEMA_VERSION} (a newer vbi wrote it)"
            )
        for v in range(version, SCHEMA_VERSION):
            self._db.execute("BEGIN IMMEDIATE")
            try:
                for stmt in _statements(MIGRATIONS[v]):
                    self._db.execute(stmt)
                self._db.execute(f"PRAGMA user_version = {v + 1}")
                self._db.execute("COMMIT")
            except BaseException:
                self._db.execute("ROLLBACK")
                raise

    @property
    def version(self) -> int:
        return int(self._db.execute("PRAGMA user_version").fetchone()[0])

    def add(self, rec: StoredEstimate) -> None:
        """Write one crossing (its own transaction); the same crossing again replaces it."""
        row = (
            rec.bridge_id,
            rec.vehicle,
            rec.crossing_ms,
            rec.crossing_time,
            _sql(rec.enter_time),
            _sql(rec.damping),
            _sql(rec.std),
            _sql(rec.interval[0]),
            _sql(rec.interval[1]),
            rec.status,
            rec.reason,
            json.dumps(rec.calibration, allow_nan=True),
            rec.source,
            int(rec.crossing_index),
            time.time(),
            _sql(rec.speed),
            str(rec.calibration.get("status", "")),
        )
        marks = ", ".join("?" * len(_COLUMNS))
        self._db.execute(f"INSERT OR REPLACE INTO estimates ({', '.join(_COLUMNS)}) VALUES ({marks})", row)

    def add_many(self, records: Iterable[StoredEstimate]) -> int:
        """Write each record in turn (one transaction each); returns how many."""
        n = 0
        for r in records:
            self.add(r)
            n += 1
        return n

    def records(self, bridge_id: str | None = None) -> list[StoredEstimate]:
        """The rows (of one bridge), in the order of their crossings' times."""
        where, args = ("WHERE bridge_id = ?", (bridge_id,)) if bridge_id else ("", ())
        cur = self._db.execute(
            f"SELECT {', '.join(_COLUMNS)} FROM estimates {where} ORDER BY crossing_time, vehicle", args
        )
        out = []
        for row in cur.fetchall():
            d = dict(zip(_COLUMNS, row, strict=True))
            out.append(
                StoredEstimate(
                    bridge_id=d["bridge_id"],
                    vehicle=d["vehicle"],
                    crossing_time=float(d["crossing_time"]),
                    enter_time=_num(d["enter_time"]),
                    damping=_num(d["damping"]),
                    std=_num(d["std"]),
                    interval=(_num(d["interval_low"]), _num(d["interval_high"])),
                    status=d["status"],
                    reason=d["reason"],
                    speed=_num(d["speed"]),
                    calibration=json.loads(d["calibration"] or "{}"),
                    source=d["source"],
                    crossing_index=int(d["crossing_index"]),
                )
            )
        return out

    def bridges(self) -> list[str]:
        """The bridges in the store, in the order they were first crossed."""
        cur = self._db.execute(
            "SELECT bridge_id, MIN(crossing_time) AS t FROM estimates GROUP BY bridge_id ORDER BY t"
        )
        return [r[0] for r in cur.fetchall()]

    def __len__(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM estimates").fetchone()[0])

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> EstimateStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _statements(script: str) -> list[str]:
    return [s.strip() for s in script.split(";") if s.strip()]

"""The estimate store (issue 26, item 2): one row per crossing, a killed writer loses at most
the row being written, older schemas are migrated."""

from __future__ import annotations

import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from vbi_core.errors import DataError
from vbi_core.monitoring.store import MIGRATIONS, SCHEMA_VERSION, EstimateStore, StoredEstimate

T0 = 1_800_000_000.0


def _rec(i: int, *, bridge: str = "b1", vehicle: str = "/car1", damping: float = 0.02) -> StoredEstimate:
    return StoredEstimate(
        bridge_id=bridge,
        vehicle=vehicle,
        crossing_time=T0 + 60.0 * i + 0.0004,
        enter_time=T0 + 60.0 * i - 1.5,
        damping=damping,
        std=0.002,
        interval=(damping - 0.0033, damping + 0.0033),
        status="ok",
        speed=20.5,
        calibration={"status": "calibrated", "k1_factor": 1.01, "reason": ""},
        source="bag_a",
        crossing_index=i,
    )


def test_writing_the_same_crossing_twice_keeps_one_row(tmp_path: Path) -> None:
    path = tmp_path / "s.sqlite"
    with EstimateStore(path) as s:
        s.add_many(_rec(i) for i in range(3))
        s.add_many(_rec(i, damping=0.025) for i in range(3))  # the same crossings again
        s.add(_rec(0, vehicle="/car2"))  # another vehicle's crossing at the same time
        assert len(s) == 4
    with EstimateStore(path) as s:
        rows = s.records("b1")
        assert [(r.vehicle, r.crossing_index) for r in rows] == [
            ("/car1", 0),
            ("/car2", 0),
            ("/car1", 1),
            ("/car1", 2),
        ]
        assert [r.damping for r in rows if r.vehicle == "/car1"] == [0.025] * 3
        assert rows[0].calibration["k1_factor"] == 1.01
        assert rows[0].interval == pytest.approx((0.025 - 0.0033, 0.025 + 0.0033), abs=1e-15)
        assert s.version == SCHEMA_VERSION


def test_nan_values_are_stored_as_null_and_read_back_as_nan(tmp_path: Path) -> None:
    rec = StoredEstimate(bridge_id="b", vehicle="/v", crossing_time=T0, status="rejected", reason="gap")
    with EstimateStore(tmp_path / "s.sqlite") as s:
        s.add(rec)
        (back,) = s.records()
    assert math.isnan(back.damping)
    assert math.isnan(back.interval[0])
    assert (back.status, back.reason, back.usable) == ("rejected", "gap", False)


def test_an_older_schema_is_migrated_keeping_its_rows(tmp_path: Path) -> None:
    path = tmp_path / "v1.sqlite"
    db = sqlite3.connect(path)
    db.executescript(MIGRATIONS[0])
    db.execute(
        "INSERT INTO estimates (bridge_id, vehicle, crossing_ms, crossing_time, damping, status,"
        " calibration, written_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
        ("b1", "/car1", 1_800_000_000_000, 1.8e9, 0.031, "ok", '{"status": "nominal"}', 0.0),
    )
    db.execute("PRAGMA user_version = 1")
    db.commit()
    db.close()
    with EstimateStore(path) as s:
        assert s.version == SCHEMA_VERSION == 2
        (row,) = s.records()
        assert (row.bridge_id, row.damping, math.isnan(row.speed)) == ("b1", 0.031, True)
        s.add(_rec(1))
    db = sqlite3.connect(path)
    assert db.execute("SELECT calibration_status FROM estimates ORDER BY crossing_time").fetchall() == [
        ("nominal",),
        ("calibrated",),
    ]
    db.close()


def test_a_store_of_a_newer_schema_or_not_a_store_is_refused(tmp_path: Path) -> None:
    newer = tmp_path / "newer.sqlite"
    db = sqlite3.connect(newer)
    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    db.close()
    with pytest.raises(DataError, match="schema version 3; this vbi reads up to 2"):
        EstimateStore(newer)
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"not a database at all" * 100)
    with pytest.raises(DataError, match="cannot be opened"):
        EstimateStore(junk)


WRITER = """
import sys
from vbi_core.monitoring.store import EstimateStore, StoredEstimate
store = EstimateStore(sys.argv[1])
i = 0
while True:
    store.add(StoredEstimate(bridge_id="b1", vehicle="/car1", crossing_time=1.8e9 + i, damping=0.02,
                             std=0.001, reason="x" * 300_000, crossing_index=i))
    print(i, flush=True)
    i += 1
"""


def test_a_writer_killed_mid_write_leaves_every_committed_crossing(tmp_path: Path) -> None:
    path = tmp_path / "s.sqlite"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(path)], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    done = [int(proc.stdout.readline()) for _ in range(5)]  # 5 rows committed
    time.sleep(0.017)  # then somewhere in the writing of a later one (300 kB each)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done += [int(line) for line in proc.stdout.read().split()]
    with EstimateStore(path) as s:
        idx = [r.crossing_index for r in s.records()]
        assert idx == list(range(len(idx)))  # no hole, no torn row
        assert len(idx) >= len(done)  # every crossing reported written is there
        assert len(idx) <= len(done) + 1  # at most the one being written when killed
        s.add(_rec(10_000))  # and it takes new rows
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    db.close()


def test_store_and_catalog_flags_on_a_npz_crossing_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from vbi_core.cli import main as vbi

    assert vbi(["identify", str(tmp_path / "c.npz"), "--store", str(tmp_path / "s.sqlite")]) == 2
    assert "--store works on bags" in capsys.readouterr().err
    assert not (tmp_path / "s.sqlite").exists()

"""Three real pipelines live in one graph (issue 26, the acceptance line "three vehicles live
over one catalog"): ``/car1``, ``/car2``, ``/car3`` each a simulator and an identifier process
(``tests/fleet.py``: their own vehicles, speeds, roads and noise), one catalog of two bridges,
one ``vbi_monitor``. The monitor's per-bridge fused estimates (its topic and its store) equal
the offline fusion (:func:`vbi_core.monitoring.history.bridge_history`, what ``vbi history``
prints) of exactly the crossings the three identifiers published."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import rclpy  # a hard dependency: a broken install fails here, never skips  # noqa: F401
from fleet import BRIDGES, CARS, EPOCH_S, run_fleet

from vbi_core.cli import main as vbi
from vbi_core.monitoring.change import ChangeOptions
from vbi_core.monitoring.history import bridge_history
from vbi_core.monitoring.store import EstimateStore

REL = 1e-9  # the same numbers, through a message and SQLite: equal to rounding


def test_three_simulated_vehicles_live_give_the_monitor_the_offline_fusion_of_their_crossings(
    ros_env: dict[str, str], context: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = run_fleet(tmp_path, ros_env, context)
    assert all(rc == 0 for rc in run.returncodes.values()), (run.returncodes, run.logs())

    # what the identifiers published: each vehicle both bridges, in the order of the route,
    # stamped on its own epoch clock, usable, the simulated truth within 3 of the estimate's
    # standard errors (one crossing at SNR 30: 19 m at 25 m/s gave 1.38 % ± 0.60 % for 2.5 %)
    published = []
    for k, (ns, msgs) in enumerate(run.estimates.items()):
        assert [m.bridge_id for m in msgs] == list(BRIDGES), ns
        for m in msgs:
            t = m.crossing_end.sec + 1e-9 * m.crossing_end.nanosec
            assert EPOCH_S + 3600.0 * k < t < EPOCH_S + 3600.0 * k + 60.0
            assert m.status in (m.STATUS_OK, m.STATUS_LOW_CONFIDENCE), (ns, m.bridge_id, m.reason)
            truth = BRIDGES[m.bridge_id]["damping_ratio"]
            assert abs(m.damping_refined - truth) < 3.0 * m.std, (ns, m.bridge_id, m.damping_refined, m.std)
            published.append((ns, m))

    # the identifiers' own stores hold exactly those crossings (one row each, the same numbers)
    offline = []
    for ns in CARS:
        with EstimateStore(run.store(ns)) as s:
            offline += s.records()
    assert len(offline) == len(published) == len(CARS) * len(BRIDGES)
    by_key = {(r.vehicle, r.bridge_id, r.crossing_index): r for r in offline}
    for ns, m in published:
        r = by_key[(ns, m.bridge_id, m.crossing_index)]
        assert r.damping == pytest.approx(m.damping_refined, rel=REL)
        assert r.std == pytest.approx(m.std, rel=REL)

    # the monitor: its fused estimate per bridge is the offline fusion of those crossings
    opts = ChangeOptions()  # the monitor's defaults
    for bid in BRIDGES:
        want = bridge_history(bid, [r for r in offline if r.bridge_id == bid], options=opts)
        got = run.fused[bid]
        assert (got.n_used, got.n_rejected) == (want.fused.n_used, want.fused.n_rejected) == (3, 0)
        assert got.damping == pytest.approx(want.fused.damping, rel=REL)
        assert got.std == pytest.approx(want.fused.std, rel=REL)
        assert (got.interval_low, got.interval_high) == pytest.approx(want.fused.interval, rel=REL)
        assert got.spread == pytest.approx(want.fused.spread, rel=REL)
        diag = run.diagnostics[bid]
        values = {kv.key: kv.value for kv in diag.values}
        assert values["vehicles"] == ",".join(CARS)
        assert float(values["fused_damping"]) == pytest.approx(want.fused.damping, abs=1e-6)  # as printed
        assert want.verdict == "insufficient data"  # 3 crossings, a reference period of 40
        assert diag.level == diag.WARN

    # and its store holds the same crossings with the same numbers: `vbi history` of it prints
    # the same fused estimate per bridge
    with EstimateStore(run.store("monitor")) as s:
        stored = s.records()
    assert len(stored) == len(offline)
    assert _same(stored, offline)
    assert vbi(["history", str(run.store("monitor")), "--json"]) == 0
    printed = {b["bridge_id"]: b["fused"] for b in json.loads(capsys.readouterr().out)["bridges"]}
    assert set(printed) == set(BRIDGES)
    for bid, f in printed.items():
        got = run.fused[bid]
        assert f["damping"] == pytest.approx(got.damping, rel=REL)
        assert f["interval"] == pytest.approx([got.interval_low, got.interval_high], rel=REL)


def _same(a: list[Any], b: list[Any]) -> bool:
    """The same crossings (vehicle, bridge, end to the millisecond) with ξ equal within REL."""
    ka = {(r.vehicle, r.bridge_id, r.crossing_ms): r.damping for r in a}
    kb = {(r.vehicle, r.bridge_id, r.crossing_ms): r.damping for r in b}
    return ka.keys() == kb.keys() and all(ka[k] == pytest.approx(kb[k], rel=REL) for k in ka)

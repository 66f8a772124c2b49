"""The fleet monitor live (issue 26, item 6): three vehicles (``/car1``, ``/car2``, ``/car3``)
publish their estimates of two catalogued bridges in one graph; the monitor's per-bridge
estimates equal the offline fusion of the same crossings, its store holds each crossing once,
and the bridge whose damping rose raises the change alarm (its own topic and ``/diagnostics``).

The estimates are published by three stand-in identifiers with the identifier's own message
code (:func:`vbi_identify_node.messages.to_message`), from seeded synthetic estimates: 180
crossings, enough for the change test. Three real pipelines (a simulator and an identifier
process per vehicle) feed the monitor in ``tests/test_fleet_live.py``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosutil import spin_until

from vbi_core.identification.estimate import DampingEstimate
from vbi_core.io.crossing import AssembledCrossing
from vbi_core.monitoring.change import ChangeOptions
from vbi_core.monitoring.history import bridge_history
from vbi_core.monitoring.store import EstimateStore, record_from_estimate

rclpy = pytest.importorskip("rclpy")

T0 = 1_800_000_000.0
CARS = {"/car1": (0.0, 0.0009), "/car2": (0.0005, 0.0013), "/car3": (-0.0003, 0.0011)}  # bias, σ
RISE_AT = 20  # south_27m's damping is 30 % higher from its 20th crossing by each vehicle on
BRIDGES: dict[str, tuple[float, int | None]] = {"north_18m": (0.022, None), "south_27m": (0.036, RISE_AT)}
PER_CAR = 30  # crossings of each bridge by each vehicle


def _estimates() -> dict[str, list[tuple[int, DampingEstimate, str]]]:
    """Per vehicle, its crossings in time order: (index, estimate, bridge)."""
    rng = np.random.default_rng(26)
    out: dict[str, list[tuple[int, DampingEstimate, str]]] = {car: [] for car in CARS}
    for car, (bias, sd) in CARS.items():
        k = 0
        for j in range(PER_CAR):
            for b, (xi, rise_at) in BRIDGES.items():
                true = xi * (1.3 if rise_at is not None and j >= rise_at else 1.0)
                sigma = sd * float(rng.uniform(0.8, 1.2))
                x = true + bias + sigma * float(rng.standard_normal())
                t = T0 + 86400.0 * j + 600.0 * list(BRIDGES).index(b) + 60.0 * list(CARS).index(car)
                est = DampingEstimate(
                    damping=x,
                    damping_refined=x,
                    grid=np.empty(0),
                    error=np.empty(0),
                    depth=0.5,
                    sharpness=1.0,
                    dynamic_fraction=0.3,
                    status="ok",
                    reason="",
                    speed=20.0,
                    enter_time=t - 1.6,
                    exit_time=t,
                    std=sigma,
                    interval=(x - 1.645 * sigma, x + 1.645 * sigma),
                )
                out[car].append((k, est, b))
                k += 1
    return out


def test_three_vehicles_live_give_the_offline_fusion_per_bridge_and_the_change_alarm(
    context: Any, tmp_path: Path
) -> None:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from vbi_identify_node.messages import to_message
    from vbi_interfaces.msg import BridgeEstimate
    from vbi_interfaces.msg import DampingEstimate as Msg
    from vbi_ros.qos import DIAGNOSTICS_QOS, LATCHED_QOS
    from vbi_tools.monitor import MonitorNode

    store = tmp_path / "fleet.sqlite"
    opts = ChangeOptions(reference=30)
    monitor = MonitorNode(
        context=context,
        parameter_overrides=[
            Parameter("namespaces", value=list(CARS)),
            Parameter("store", value=str(store)),
            Parameter("reference", value=opts.reference),
        ],
    )
    cars = {car: rclpy.create_node("identifier", namespace=car, context=context) for car in CARS}
    pubs = {car: n.create_publisher(Msg, "damping_estimate", LATCHED_QOS) for car, n in cars.items()}
    probe = rclpy.create_node("probe", context=context)
    fused: dict[str, Any] = {}
    alarms: list[Any] = []
    diags: dict[str, Any] = {}
    probe.create_subscription(
        BridgeEstimate, "/monitor/bridge_estimate", lambda m: fused.__setitem__(m.bridge_id, m), LATCHED_QOS
    )
    probe.create_subscription(DiagnosticStatus, "/monitor/change_alarm", alarms.append, LATCHED_QOS)

    def on_diag(arr: Any) -> None:
        for s in arr.status:
            if s.name.startswith("vbi_monitor/"):
                diags[s.hardware_id] = s

    probe.create_subscription(DiagnosticArray, "/diagnostics", on_diag, DIAGNOSTICS_QOS)
    ex = SingleThreadedExecutor(context=context)
    for n in (monitor, probe, *cars.values()):
        ex.add_node(n)
    try:
        assert spin_until(ex, lambda: all(p.get_subscription_count() == 1 for p in pubs.values()), 10.0)
        data = _estimates()
        offline: dict[str, list[Any]] = {b: [] for b in BRIDGES}
        for j in range(2 * PER_CAR):  # the three vehicles drive at the same time
            for car in CARS:
                k, est, b = data[car][j]
                pubs[car].publish(to_message(est, AssembledCrossing(k, None, (), 0, 0, 8192), b))
                rec = record_from_estimate(
                    est, bridge_id=b, vehicle=car, source=f"{car}/damping_estimate", crossing_index=k
                )
                assert rec is not None
                offline[b].append(rec)
            ex.spin_once(timeout_sec=0.01)
        n_all = 2 * PER_CAR * len(CARS)
        assert spin_until(
            ex, lambda: sum(len(v) for v in monitor.records.values()) == n_all and len(diags) == 2, 20.0
        ), (sum(len(v) for v in monitor.records.values()), list(diags))
        wants = {b: bridge_history(b, offline[b], options=opts) for b in BRIDGES}
        spin_until(
            ex, lambda: all(b in fused and fused[b].n_used == w.fused.n_used for b, w in wants.items()), 10.0
        )
        for b, want in wants.items():
            got = fused[b]
            assert got.n_used == want.fused.n_used
            assert got.damping == pytest.approx(want.fused.damping, rel=1e-12)
            assert (got.interval_low, got.interval_high) == pytest.approx(want.fused.interval, rel=1e-12)
            assert got.spread == pytest.approx(want.fused.spread, rel=1e-12)
            assert monitor.histories[b].verdict == want.verdict
        assert monitor.histories["north_18m"].verdict == "no change"
        assert monitor.histories["south_27m"].verdict == "changed"
        assert [a.hardware_id for a in alarms] == ["south_27m"]  # said once, not at every restart
        assert alarms[0].level == DiagnosticStatus.ERROR
        assert "damping rose" in alarms[0].message
        # the diagnostics come on their own timer: a message sent before the last records were
        # stored may still say OK (1 of 7 runs with a core busy); wait for the one after the alarm
        spin_until(ex, lambda: diags["south_27m"].level == DiagnosticStatus.ERROR, 10.0)
        assert diags["south_27m"].level == DiagnosticStatus.ERROR
        assert diags["north_18m"].level == DiagnosticStatus.OK
        first = monitor.histories["south_27m"].alarm_record
        assert first is not None
        assert 0 <= (first.crossing_time - T0) / 86400.0 - RISE_AT < 20  # within 20 crossings
        # the latched estimates again (a monitor that joins late): no crossing counted twice
        for car, p in pubs.items():
            k, est, b = data[car][-1]
            p.publish(to_message(est, AssembledCrossing(k, None, (), 0, 0, 8192), b))
        spin_until(ex, lambda: False, 0.5)
        assert sum(len(v) for v in monitor.records.values()) == n_all
    finally:
        for n in (monitor, probe, *cars.values()):
            ex.remove_node(n)
            n.destroy_node()
        ex.shutdown()
    with EstimateStore(store) as s:
        rows = s.records()
    assert len(rows) == n_all
    assert {r.vehicle for r in rows} == set(CARS)
    assert all(math.isfinite(r.damping) for r in rows)

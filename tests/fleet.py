"""A fleet live (issue 26): three vehicles (``/car1``, ``/car2``, ``/car3``), each its own
``vbi_sim_node`` and ``vbi_identify_node`` process in its namespace, and one ``vbi_monitor``,
in one ROS graph over one bridge catalog of two bridges. Used by ``tests/test_fleet_live.py``
and ``benchmarks/fleet_live.py``.

Each vehicle has its own half-car (mass, inertia, geometry, suspension), speed, road and noise
seeds (SNR 30); its simulator drives the catalog's route (both bridges, the odometry running on)
as fast as its identifier acknowledges (``real_time_factor`` 0), stamped from an epoch time;
its identifier cuts and identifies both bridges with the default calibrated chain and writes
its own estimate store; the monitor fuses the three vehicles' estimates per bridge into a store
of its own. A process is waited for by what it says (its log line, an estimate), never by a
fixed sleep.
"""

from __future__ import annotations

import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rosutil import reap, spawn, wait_for_line

#: The route: two bridges of their own (no preset), their ``damping_ratio`` the simulated truth.
BRIDGES: dict[str, dict[str, float]] = {
    "east_19m": {
        "entrance": 50.0,
        "span": 19.0,
        "youngs_modulus": 3.5e10,
        "second_moment": 0.9,
        "mass_per_length": 25000.0,
        "damping_ratio": 0.025,
    },
    "west_23m": {
        "entrance": 135.0,
        "span": 23.0,
        "youngs_modulus": 3.4e10,
        "second_moment": 1.3,
        "mass_per_length": 22000.0,
        "damping_ratio": 0.034,
    },
}
#: The fleet: namespace → its configuration (vehicle.*, speed [m/s], seeds).
CARS: dict[str, dict[str, Any]] = {
    "/car1": {
        "vehicle": {"body_mass": 15e3, "pitch_inertia": 47e3, "d1": 1.8, "d2": 1.1, "k1": 1.8e6, "k2": 4.5e6},
        "speed": 18.0,
        "road_seed": 101,
        "noise_seed": 11,
    },
    "/car2": {
        "vehicle": {
            "body_mass": 21000.0,
            "pitch_inertia": 64000.0,
            "d1": 2.0,
            "d2": 1.2,
            "k1": 2.3e6,
            "k2": 5.6e6,
            "c1": 12e3,
            "c2": 23e3,
        },
        "speed": 22.0,
        "road_seed": 202,
        "noise_seed": 22,
    },
    "/car3": {
        "vehicle": {
            "body_mass": 17.5e3,
            "pitch_inertia": 52e3,
            "d1": 1.9,
            "d2": 1.0,
            "k1": 2.1e6,
            "k2": 4.8e6,
        },
        "speed": 25.0,
        "road_seed": 303,
        "noise_seed": 33,
    },
}
#: The first car's drive starts at this epoch time [s]; each next car's an hour later.
EPOCH_S = 1_800_000_000.0
APPROACH = 50.0  # the least road the simulator drives before each bridge [m]
SNR = 30.0


def write_fleet(work: Path, *, crossings: int = 1) -> dict[str, Path]:
    """The catalog (``route.yaml``) and one parameter file per vehicle in ``work``; returns the
    vehicles' files by namespace."""
    lines = ["bridges:"]
    for bid, keys in BRIDGES.items():
        lines.append(f"  - id: {bid}")
        lines += [f"    {k}: {v!r}" for k, v in keys.items()]
    catalog = work / "route.yaml"
    catalog.write_text("\n".join(lines) + "\n")
    out = {}
    for ns, car in CARS.items():
        vehicle = "\n".join(f"      {k}: {v!r}" for k, v in car["vehicle"].items())
        path = work / f"{ns.strip('/')}.yaml"
        path.write_text(
            "/**:\n  ros__parameters:\n"
            f"    bridge_catalog: {str(catalog)!r}\n"
            f"    vehicle:\n{vehicle}\n"
            f"    speed: {car['speed']!r}\n"
            f"    approach: {APPROACH!r}\n"
            f"    snr: {SNR!r}\n"
            f"    noise_seed: {car['noise_seed']}\n"
            f"    road:\n      seed: {car['road_seed']}\n"
            f"    crossings: {crossings}\n"
            "    real_time_factor: 0.0\n"
        )
        out[ns] = path
    return out


@dataclass
class FleetRun:
    """What one run of the fleet gave."""

    work: Path
    estimates: dict[str, list[Any]] = field(default_factory=dict)  # namespace → DampingEstimate msgs
    fused: dict[str, Any] = field(default_factory=dict)  # bridge → the monitor's BridgeEstimate
    diagnostics: dict[str, Any] = field(default_factory=dict)  # bridge → its DiagnosticStatus
    wall_s: float = 0.0
    phases: dict[str, float] = field(default_factory=dict)  # what took how long [s]
    returncodes: dict[str, int | None] = field(default_factory=dict)

    def store(self, name: str) -> Path:
        """The estimate store of ``name`` (a namespace, or ``monitor``)."""
        return self.work / f"{name.strip('/')}.sqlite"

    def log(self, name: str) -> Path:
        return self.work / f"{name}.log"

    def logs(self) -> str:
        """The tail of every process's log (for a failure's message)."""
        return "\n".join(
            f"--- {p.name}\n{p.read_text(errors='replace')[-1500:]}" for p in sorted(self.work.glob("*.log"))
        )


def run_fleet(
    work: Path,
    env: dict[str, str],
    context: Any,
    *,
    crossings: int = 1,
    sequential: bool = False,
    timeout: float = 240.0,
) -> FleetRun:
    """Run the fleet once in ``env``'s graph (its domain, LOCALHOST discovery, its ROS_LOG_DIR);
    ``context`` is an rclpy context of that graph for the probe that takes the estimates. With
    ``sequential`` each vehicle's simulator starts when the one before it has had all its
    estimates published (all the identifiers and the monitor run throughout)."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor

    from vbi_interfaces.msg import BridgeEstimate, DampingEstimate
    from vbi_ros.qos import DIAGNOSTICS_QOS, LATCHED_QOS

    t0 = time.monotonic()
    configs = write_fleet(work, crossings=crossings)
    run = FleetRun(work)
    per_car = crossings * len(BRIDGES)
    probe = rclpy.create_node("fleet_probe", context=context)
    for ns in CARS:
        got: list[Any] = []
        run.estimates[ns] = got
        probe.create_subscription(DampingEstimate, f"{ns}/damping_estimate", got.append, LATCHED_QOS)
    on_fused = lambda m: run.fused.__setitem__(m.bridge_id, m)  # noqa: E731
    probe.create_subscription(BridgeEstimate, "/monitor/bridge_estimate", on_fused, LATCHED_QOS)

    def on_diag(arr: Any) -> None:
        for s in arr.status:
            if s.name.startswith("vbi_monitor/"):
                run.diagnostics[s.hardware_id] = s

    probe.create_subscription(DiagnosticArray, "/diagnostics", on_diag, DIAGNOSTICS_QOS)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(probe)
    procs: dict[str, subprocess.Popen[bytes]] = {}
    end = t0 + timeout

    def spin_until(done: Any, what: str) -> None:
        while not done():
            if time.monotonic() > end:
                raise TimeoutError(f"{what}: not within {timeout:g} s\n{run.logs()}")
            dead = [n for n, p in procs.items() if p.poll() not in (None, 0)]
            if dead:
                raise RuntimeError(f"{', '.join(dead)} exited with an error\n{run.logs()}")
            ex.spin_once(timeout_sec=0.05)

    try:
        procs["monitor"] = spawn(
            "vbi_tools.monitor",
            {"namespaces": str(list(CARS)), "store": str(run.store("monitor"))},
            env,
            run.log("monitor"),
        )
        for ns, cfg in configs.items():
            name = f"identifier_{ns.strip('/')}"
            procs[name] = spawn(
                "vbi_identify_node.node",
                {"config_file": str(cfg), "store": str(run.store(ns))},
                env,
                run.log(name),
                ros_args=("-r", f"__ns:={ns}"),
            )
        for name in procs:
            left = max(1.0, end - time.monotonic())
            if wait_for_line(run.log(name), r"watching|monitoring", left) is None:
                raise TimeoutError(f"{name} did not start\n{run.logs()}")
        run.phases["start_s"] = time.monotonic() - t0
        for k, (ns, cfg) in enumerate(configs.items()):
            name = f"sim_{ns.strip('/')}"
            procs[name] = spawn(
                "vbi_sim_node.node",
                {
                    "config_file": str(cfg),
                    "exit_when_done": True,
                    "startup_wait": 60.0,
                    "subscribers": 1,
                    "start_stamp": EPOCH_S + 3600.0 * k,
                },
                env,
                run.log(name),
                ros_args=("-r", f"__ns:={ns}"),
            )
            if sequential:
                spin_until(lambda ns=ns: len(run.estimates[ns]) >= per_car, f"{ns}'s estimates")
        spin_until(lambda: all(len(v) >= per_car for v in run.estimates.values()), "every estimate")
        run.phases["estimates_s"] = time.monotonic() - t0
        n_bridge = crossings * len(CARS)
        spin_until(
            lambda: all(
                b in run.fused
                and run.fused[b].n_used + run.fused[b].n_rejected == n_bridge
                and _diagnosed(run.diagnostics.get(b)) == run.fused[b].n_used
                for b in BRIDGES
            ),
            "the monitor's fused estimates and its status of them",
        )
        run.phases["monitor_s"] = time.monotonic() - t0
    finally:
        for name, p in procs.items():
            if not name.startswith("sim_") and p.poll() is None:
                p.send_signal(signal.SIGINT)
        for name, p in procs.items():
            try:
                run.returncodes[name] = p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                run.returncodes[name] = None
        reap(*procs.values())
        ex.remove_node(probe)
        probe.destroy_node()
        ex.shutdown()
    run.wall_s = time.monotonic() - t0
    return run


def _diagnosed(status: Any) -> int:
    """The crossings fused in a monitor's status on ``/diagnostics`` (-1 without one)."""
    values = {kv.key: kv.value for kv in status.values} if status is not None else {}
    return int(values.get("n_used", -1))


def offline_fusion(run: FleetRun) -> dict[str, Any]:
    """Per bridge the offline fusion (:func:`vbi_core.monitoring.history.bridge_history` with the
    monitor's default options, what ``vbi history`` prints) of the crossings in the three
    identifiers' own stores."""
    from vbi_core.monitoring.change import ChangeOptions
    from vbi_core.monitoring.history import bridge_history
    from vbi_core.monitoring.store import EstimateStore

    records = []
    for ns in CARS:
        with EstimateStore(run.store(ns)) as s:
            records += s.records()
    opts = ChangeOptions()
    return {b: bridge_history(b, [r for r in records if r.bridge_id == b], options=opts) for b in BRIDGES}


def largest_difference(run: FleetRun) -> float:
    """The largest relative difference between the monitor's fused estimates (ξ, its standard
    error, interval, spread) and :func:`offline_fusion`'s; infinite when a bridge is missing or
    a count differs."""
    worst = 0.0
    for b, want in offline_fusion(run).items():
        got = run.fused.get(b)
        f = want.fused
        if got is None or (got.n_used, got.n_rejected) != (f.n_used, f.n_rejected):
            return float("inf")
        pairs = [
            (got.damping, f.damping),
            (got.std, f.std),
            (got.interval_low, f.interval[0]),
            (got.interval_high, f.interval[1]),
            (got.spread, f.spread),
        ]
        worst = max(worst, *(abs(a - w) / abs(w) for a, w in pairs))
    return worst

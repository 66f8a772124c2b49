"""Benchmark: a fleet live, three real pipelines and the monitor in one ROS graph (issue 26).

    .venv/bin/python benchmarks/fleet_live.py [--runs 5] [--crossings 1] [--sequential] [--offline]

Runs ``tests/fleet.py``'s fleet (``/car1``-``/car3``: each a ``vbi_sim_node`` and a
``vbi_identify_node`` process in its namespace, its own vehicle, speed, road and noise seeds;
one catalog of two bridges; one ``vbi_monitor``) ``--runs`` times, each in a reserved ROS domain
of its own with LOCALHOST discovery and the bringup's Fast DDS profiles, as the tests run it.
``--crossings`` passes of the route per vehicle (two bridges each); ``--sequential`` starts each
vehicle's simulator when the one before has had its estimates published. Per run it prints the
wall time (start of the processes to the monitor's last fused estimate and every process
stopped), when the nodes were listening, when the last estimate and the monitor's fused
estimates had come, each vehicle's estimates, and the largest relative difference between the
monitor's fused estimates and the offline fusion of the identifiers' stores. ``--offline``
also simulates each vehicle's drives again, writes them to a bag and identifies it offline
(``vbi identify``'s code), and compares those ξ with the live ones.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from fleet import CARS, largest_difference, run_fleet
from rosutil import reserved_domain


def offline_identification(work: Path, *, crossings: int) -> dict[str, list[float]]:
    """Per vehicle ξ of its crossings identified offline: its simulator's drives (the same
    configuration and start stamps) written to a bag and read by ``vbi identify``'s code."""
    from fleet import EPOCH_S, write_fleet

    from vbi_core.io.bag_writer import write_drive_bag
    from vbi_core.pipeline.config import PipelineConfig
    from vbi_core.pipeline.offline import identify_bag
    from vbi_core.pipeline.route_drive import route_drive

    out = {}
    for k, (ns, path) in enumerate(write_fleet(work, crossings=crossings).items()):
        cfg = PipelineConfig.from_file(path, {"namespace": ns})
        t, drives = round((EPOCH_S + 3600.0 * k) * 1e9), []
        for c in range(crossings):  # as the simulator: the next pass 1 s after the last sample
            d = route_drive(cfg, c, t0_ns=t).messages
            drives.append(d)
            t = int(d.stamps_ns[-1]) + 1_000_000_000
        write_drive_bag(work / f"offline_{ns.strip('/')}", drives, namespace=ns)
        out[ns] = [e.damping_refined for _, e in identify_bag(work / f"offline_{ns.strip('/')}", cfg)]
    return out


def one_run(work: Path, *, crossings: int, sequential: bool) -> dict[str, object]:
    import rclpy

    from vbi_bringup.fastdds import use_profiles

    with reserved_domain() as domain:
        env = {
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
            "ROS_DOMAIN_ID": str(domain),
            "ROS_LOG_DIR": str(work / "roslog"),
        }
        profiles: dict[str, str] = {}
        use_profiles(profiles)
        env.update(profiles)
        os.environ.update(env)
        ctx = rclpy.context.Context()
        rclpy.init(context=ctx)
        try:
            run = run_fleet(work, env, ctx, crossings=crossings, sequential=sequential)
        finally:
            rclpy.try_shutdown(context=ctx)
    estimates = {
        ns: " ".join(f"{m.bridge_id}:{100 * m.damping_refined:.3f}%({m.status})" for m in run.estimates[ns])
        for ns in CARS
    }
    live = {ns: [m.damping_refined for m in run.estimates[ns]] for ns in CARS}
    return {
        "live": live,
        "wall_s": run.wall_s,
        **run.phases,
        "rel_diff": largest_difference(run),
        "rcs": sorted(set(run.returncodes.values()), key=str),
        "estimates": estimates,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--crossings", type=int, default=1)
    ap.add_argument("--sequential", action="store_true")
    ap.add_argument(
        "--offline",
        action="store_true",
        help="also identify the same drives offline and compare with the live ξ",
    )
    args = ap.parse_args()
    walls = []
    print(
        "| run | wall [s] | nodes listening [s] | last estimate [s] | monitor fused [s] | monitor vs offline (rel) | exit codes |"
    )
    print("|---|---|---|---|---|---|---|")
    for i in range(args.runs):
        with tempfile.TemporaryDirectory(prefix="vbi_fleet_") as tmp:
            r = one_run(Path(tmp), crossings=args.crossings, sequential=args.sequential)
            if args.offline:
                (Path(tmp) / "offline").mkdir()
                off = offline_identification(Path(tmp) / "offline", crossings=args.crossings)
        walls.append(float(r["wall_s"]))  # type: ignore[arg-type]
        print(
            f"| {i + 1} | {r['wall_s']:.1f} | {r['start_s']:.1f} | {r['estimates_s']:.1f} | {r['monitor_s']:.1f} "
            f"| {r['rel_diff']:.1e} | {r['rcs']} |",
            flush=True,
        )
        for ns, text in r["estimates"].items():  # type: ignore[attr-defined]
            print(f"|   | {ns}: {text} |||||", flush=True)
    if args.offline:
        live: dict[str, list[float]] = r["live"]  # type: ignore[assignment]
        worst = max(abs(a - b) for ns in CARS for a, b in zip(live[ns], off[ns], strict=True))
        print(f"live against offline identification of the same drives (last run): max |d xi| = {worst:.1e}")
    print(f"wall: median {statistics.median(walls):.1f} s, max {max(walls):.1f} s over {len(walls)} runs")


if __name__ == "__main__":
    main()

"""vbi_demo: the live pipeline in one process — simulator, identifier and recorder nodes.

Runs the built-in default scenario (15 m bridge, 20 m/s, ξ = 3 %, class A) unless told
otherwise, prints each estimate and the bag's path. Fast DDS reads the bringup's profiles
(:mod:`vbi_bringup.fastdds`) unless ``FASTRTPS_DEFAULT_PROFILES_FILE`` names another file.

    vbi_demo [--config FILE] [--crossings N] [--rtf X] [--bag DIR] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from vbi_core.config.files import parse_yaml


def _overrides(args: argparse.Namespace) -> list[Any]:
    from rclpy.parameter import Parameter

    out = []
    if args.config:
        out.append(Parameter("config_file", value=str(Path(args.config).resolve())))
    if args.crossings is not None:
        out.append(Parameter("crossings", value=args.crossings))
    if args.rtf is not None:
        out.append(Parameter("real_time_factor", value=float(args.rtf)))
    for item in args.set:
        key, _, raw = item.partition("=")
        out.append(Parameter(key, value=parse_yaml(raw, f"--set {item!r}")))
    return out


def achieved(paces: list[tuple[float, float]], asked: float) -> str:
    """The real-time factor the simulator achieved: data [s] over the wall time [s] its samples
    took to go out (per crossing ``(data, wall)``, the next crossing's simulation excluded)."""
    data_s, wall_s = sum(p[0] for p in paces), sum(p[1] for p in paces)
    if not paces or wall_s <= 0:
        return f"real-time factor achieved: - (asked {asked:g}; nothing published)"
    goal = "" if asked <= 0 else f", {100 * (data_s / wall_s / asked - 1):+.1f} % of the asked pace"
    return (
        f"real-time factor achieved: {data_s / wall_s:.3f} ({data_s:.2f} s of data in {wall_s:.2f} s; "
        f"asked {asked:g}{goal})"
    )


def run(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="vbi_demo", description=__doc__.splitlines()[0])
    ap.add_argument("--config", help="ROS 2 parameter file (default: built-in scenario)")
    ap.add_argument("--crossings", type=int, help="number of crossings")
    ap.add_argument("--rtf", type=float, help="real-time factor (0 = as fast as possible)")
    ap.add_argument("--bag", help="bag directory to create (default bags/vbi_<time>)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--timeout", type=float, default=600.0, help="give up after this many seconds")
    args = ap.parse_args(argv)

    from .fastdds import use_profiles

    use_profiles()  # before the first participant: Fast DDS reads it then
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter

    from vbi_core.pipeline.config import PipelineConfig
    from vbi_identify_node.node import IdentifyNode
    from vbi_ros.entry import STARTUP_ERRORS, localhost_by_default, startup_failed
    from vbi_ros.shm import remove_dead_files
    from vbi_sim_node.node import SimNode
    from vbi_tools.recorder import RecorderNode, default_bag_path

    localhost_by_default()
    remove_dead_files()  # what killed processes left in /dev/shm, before this one's participant
    rclpy.init()
    nodes: list[Any] = []
    try:
        params = _overrides(args)
        bag = args.bag or str(default_bag_path())
        try:
            given = {p.name: p.value for p in params if p.name != "config_file"}
            namespace = PipelineConfig.from_file(args.config, given).namespace
            # one time base: the simulator's data clock (/clock), which the others follow
            sim_time = Parameter("use_sim_time", value=True)
            ident = IdentifyNode(namespace=namespace, parameter_overrides=[*params, sim_time])
            recorder = RecorderNode(
                namespace=namespace, parameter_overrides=[*params, sim_time, Parameter("bag", value=bag)]
            )
            sim = SimNode(
                namespace=namespace, parameter_overrides=[*params, Parameter("startup_wait", value=10.0)]
            )
        except STARTUP_ERRORS as err:
            raise startup_failed("vbi_demo", err) from err
        nodes = [ident, recorder, sim]
        executor = EventsExecutor()
        for n in nodes:
            executor.add_node(n)
        cfg = sim.cfg
        sc = cfg.scenario
        print(
            f"vbi_demo: {cfg.crossings} crossing(s) of the {sc.bridge.span:g} m bridge at {sc.speed:g} m/s, "
            f"xi = {100 * sc.bridge.damping_ratio:.2f} %, road class {sc.road.road_class}, "
            f"real-time factor {cfg.real_time_factor:g}"
        )
        # spin in this thread: EventsExecutor.spin() would not let the simulator's thread run
        t_end = time.monotonic() + args.timeout
        while rclpy.ok() and time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.05)
            if sim.done.is_set() and len(ident.estimates) >= cfg.crossings:
                break
        for _ in range(10):
            executor.spin_once(timeout_sec=0.05)
        ident.flush()
        for _ in range(10):
            executor.spin_once(timeout_sec=0.05)
        recorder.close()
        print(f"{'crossing':>8} {'status':>15} {'xi [%]':>8} {'truth [%]':>9}  reason")
        for crossing, est in ident.estimates:
            truth = 100 * cfg.scenario_for(crossing.index).bridge.damping_ratio
            xi = 100 * est.damping_refined
            print(f"{crossing.index:>8} {est.status:>15} {xi:>8.3f} {truth:>9.3f}  {est.reason}")
        front, rear, odom = ident.received
        print(f"samples received: front {front}, rear {rear}, odometry {odom}")
        print(achieved(sim.paces, cfg.real_time_factor))
        print(f"bag: {recorder.path.resolve()}")
        return 0 if ident.estimates else 1
    except KeyboardInterrupt:
        return 130
    finally:
        for n in reversed(nodes):
            n.destroy_node()  # stops the simulator, closes the bag
        rclpy.try_shutdown()


def main() -> None:
    sys.exit(run())


if __name__ == "__main__":
    main()

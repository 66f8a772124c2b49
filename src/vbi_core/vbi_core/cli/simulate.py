"""``vbi simulate``: one drive over the bridge, saved as ``.npz``."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..config.files import default_config_path, load_parameters
from ..config.scenario import ROAD_KINDS, Scenario
from ..errors import ConfigError
from ..models.bridge import BRIDGE_PRESETS
from ..models.road import ISO8608_CLASSES
from ..models.vehicle_model import VEHICLE_MODELS
from ..pipeline.config import PIPELINE_KEYS
from ..simulation.interaction import simulate_crossing
from .common import _check_out, _help, _json, _parse_set


def _simulate_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("simulate", help="simulate one drive over the bridge and save it")
    p.add_argument("--config", type=Path, help="ROS 2 parameter file with the scenario")
    p.add_argument("--bridge", choices=list(BRIDGE_PRESETS), help=_help("bridge.preset"))
    p.add_argument("--damping", type=float, help=_help("bridge.damping_ratio"))
    p.add_argument("--speed", type=float, help=_help("speed"))
    p.add_argument(
        "--vehicle", choices=sorted(VEHICLE_MODELS["half_car"].presets), help=_help("vehicle.preset")
    )
    p.add_argument("--road-class", choices=list(ISO8608_CLASSES), help=_help("road.road_class"))
    p.add_argument("--road", choices=ROAD_KINDS, help=_help("road.kind"))
    p.add_argument("--profile-file", help=_help("road.file"))
    p.add_argument("--seed", type=int, help=_help("road.seed"))
    p.add_argument("--pothole", action="store_true", default=None, help=_help("road.pothole"))
    p.add_argument("--snr", type=float, help=_help("snr"))
    p.add_argument("--elements", type=int, help=_help("bridge.n_elements"))
    p.add_argument("--approach", type=float, help=_help("approach"))
    p.add_argument("--fs", type=float, help=_help("sampling_rate"))
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="any parameter")
    p.add_argument("--out", type=Path, default=Path("crossing.npz"), help="output .npz file")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


_FLAG_KEYS = {
    "bridge": "bridge.preset",
    "damping": "bridge.damping_ratio",
    "speed": "speed",
    "vehicle": "vehicle.preset",
    "road_class": "road.road_class",
    "road": "road.kind",
    "profile_file": "road.file",
    "seed": "road.seed",
    "pothole": "road.pothole",
    "snr": "snr",
    "elements": "bridge.n_elements",
    "approach": "approach",
    "fs": "sampling_rate",
}


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """Default file, then ``--config``, then flags, then ``--set``."""
    params = load_parameters(default_config_path())
    if args.config is not None:
        params.update(load_parameters(args.config))
    for attr, key in _FLAG_KEYS.items():
        val = getattr(args, attr)
        if val is not None:
            params[key] = val
    params.update(_parse_set(args.set))
    from ..pipeline.config import PipelineConfig

    PipelineConfig.from_file(None, params)  # the nodes' keys of a shared file are checked too
    for key in PIPELINE_KEYS:
        params.pop(key, None)
    return Scenario.from_dict(params)


def _cmd_simulate(args: argparse.Namespace) -> int:
    sc = scenario_from_args(args)
    _check_out(args.out)
    sc.check_simulation_size()
    t0 = time.perf_counter()
    crossing = simulate_crossing(sc)
    elapsed = time.perf_counter() - t0
    try:
        path = crossing.save(args.out)
    except OSError as err:
        raise ConfigError(f"cannot write --out {str(args.out)!r}: {err.strerror}") from err
    if args.json:
        print(
            _json(
                {
                    "path": str(path),
                    "samples": int(crossing.time.size),
                    "iterations": crossing.iterations,
                    "max_change": crossing.max_change,
                    "midspan_min_m": float(crossing.midspan_displacement.min()),
                    "elapsed_s": elapsed,
                    "scenario": sc.to_dict(),
                }
            )
        )
    else:
        print(crossing.summary())
        print(f"simulated   in {elapsed:.3f} s; saved to {path}")
    return 0

"""Command line: ``vbi simulate``, ``vbi identify`` and ``vbi study``.

Scenario values come from the built-in default, then ``--config FILE`` (ROS 2 parameter-file
format), then the flags; ``--set KEY=VALUE`` sets any parameter by its dotted name.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .config.files import default_config_path, flatten_parameters, load_parameters, parse_yaml
from .config.scenario import ROAD_KINDS, Scenario
from .errors import ConfigError, VbiError
from .identification import IdentificationOptions, error_surface, identify_damping
from .identification.combine import CombinedEstimate
from .identification.fusion import fuse_estimates
from .identification.record import AxleRecord
from .models.bridge import BRIDGE_PRESETS
from .models.road import ISO8608_CLASSES
from .models.vehicle_model import VEHICLE_MODELS
from .parameters import PARAMETERS
from .pipeline.config import PIPELINE_KEYS
from .simulation.crossing import load_crossing
from .simulation.interaction import simulate_crossing
from .studies.bags import BagCrossing, combined_text, identify_bags, write_crossing_table
from .studies.runner import Backend

__all__ = ["default_config_path", "main"]


def _parse_set(items: Sequence[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--set expects KEY=VALUE (got {item!r})")
        out[key.strip()] = parse_yaml(raw)
    return out


def _help(key: str) -> str:
    """CLI help of a parameter, from the one parameter table."""
    p = PARAMETERS[key]
    unit = f" [{p.unit}]" if p.unit else ""
    allowed = f"; {p.range_text}" if p.range_text else ""
    return f"{p.description}{unit}{allowed} (= --set {key}=VALUE)".replace("%", "%%")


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
    from .pipeline.config import PipelineConfig

    PipelineConfig.from_file(None, params)  # the nodes' keys of a shared file are checked too
    for key in PIPELINE_KEYS:
        params.pop(key, None)
    return Scenario.from_dict(params)


def _identify_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("identify", help="identify the bridge damping from a recorded crossing")
    p.add_argument("file", type=Path, help="crossing (.npz from 'vbi simulate') or rosbag2 bag directory")
    p.add_argument("--config", type=Path, help="ROS 2 parameter file with the bridge/vehicle models")
    p.add_argument("--known-ic", action="store_true", help="use the recorded true initial state")
    p.add_argument("--lowpass", type=float, help="low-pass cutoff [Hz]; default 100 if noisy, else off")
    p.add_argument("--elements", type=int, help="elements of the identifier's beam model")
    p.add_argument("--grid", type=float, nargs=3, metavar=("MIN", "MAX", "STEP"), help="damping grid [-]")
    p.add_argument("--no-refine", action="store_true", help="report the grid estimate only")
    p.add_argument(
        "--search", choices=["bridge", "suspension"], help="also search a stiffness factor (EJ or K1)"
    )
    p.add_argument(
        "--stiffness", type=float, nargs=3, metavar=("MIN", "MAX", "STEP"), default=[0.9, 1.1, 0.01]
    )
    p.add_argument("--pre-roll", type=float, default=0.25, help="seconds analysed before the bridge")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("more", nargs="*", type=Path, help="further bags (their crossings are fused with FILE's)")
    p.add_argument("--table", type=Path, help="bags: write the per-crossing table (CSV) here")
    p.add_argument("--workers", type=int, help="bags: local worker processes (default: 1)")
    p.add_argument("--dask", metavar="ADDRESS", help="bags: identify on the Dask scheduler at ADDRESS")
    p.add_argument("--progress", action="store_true", help="bags: progress bar on stderr")


def _grid(values: Sequence[float], name: str) -> tuple[float, ...]:
    lo, hi, step = values
    if not (step > 0 and hi > lo):
        raise ConfigError(f"{name} needs MIN < MAX and STEP > 0 (got {lo:g} {hi:g} {step:g})")
    return tuple(float(v) for v in np.round(np.arange(lo, hi + step / 2, step), 10))


def _cmd_identify_bag(args: argparse.Namespace) -> int:
    from .pipeline.config import PipelineConfig

    cfg = PipelineConfig.from_file(args.config)
    if args.lowpass is not None:
        cfg = dataclasses.replace(cfg, lowpass=args.lowpass)
    t0 = time.perf_counter()
    bags, combined = _identify_bags(args, cfg)
    results = [(b.case.crossing, b.estimate) for b in bags]
    elapsed = time.perf_counter() - t0
    if args.table is not None:
        write_crossing_table(bags, args.table)
    if args.json:
        print(
            json.dumps(
                {
                    "bag": str(args.file),
                    "bags": [str(p) for p in [args.file, *args.more]],
                    "crossings": [
                        {
                            "bag": b.case.bag,
                            "index": c.index,
                            "samples": c.samples,
                            "problems": list(c.problems),
                            "estimate": e.to_dict(),
                        }
                        for b, (c, e) in zip(bags, results, strict=True)
                    ],
                    "combined": combined.to_dict(),
                    "elapsed_s": elapsed,
                }
            )
        )
        return 0
    print(f"bag         {', '.join(map(str, [args.file, *args.more]))}: {len(results)} crossing(s)")
    if not results:
        print(
            f"no crossing found: the odometry never passed the bridge entrance at x = {cfg.bridge_start:g} m "
            f"(span {cfg.scenario.bridge.span:g} m)"
        )
    for c, e in results:
        extra = f" ({e.reason})" if e.reason else ""
        xi = 100 * e.damping_refined
        print(f"crossing {c.index:<3} {c.samples:>7} samples  {e.status:<15} xi = {xi:.3f} %{extra}")
    if results:
        print(combined_text(combined))
    print(f"identified  in {elapsed:.3f} s")
    return 0


def _identify_bags(args: argparse.Namespace, cfg: Any) -> tuple[list[BagCrossing], CombinedEstimate]:
    backend: Backend = "dask" if args.dask else ("local" if (args.workers or 1) > 1 else "serial")
    bags = [args.file, *args.more]
    return identify_bags(
        bags, cfg, backend=backend, workers=args.workers, dask_address=args.dask, progress=args.progress
    )


def _cmd_identify(args: argparse.Namespace) -> int:
    if args.file.is_dir() or args.file.suffix in (".mcap", ".db3"):
        return _cmd_identify_bag(args)
    crossing = load_crossing(args.file)
    sc = crossing.scenario
    if args.config is not None:
        params = flatten_parameters(sc.to_dict())
        params.pop("bridge.damping_ratio", None)
        params.update(load_parameters(args.config))
        sc = Scenario.from_dict(params)
    bridge = sc.bridge if args.elements is None else dataclasses.replace(sc.bridge, n_elements=args.elements)
    noisy = bool(np.any(crossing.noise_sigma > 0))
    cutoff = args.lowpass if args.lowpass is not None else (100.0 if noisy else 0.0)
    kw: dict[str, Any] = {"lowpass": cutoff, "refine": not args.no_refine, "gravity": sc.gravity}
    if args.grid is not None:
        kw["grid"] = _grid(args.grid, "--grid")
    opts = IdentificationOptions(**kw)
    record, state0 = AxleRecord.from_crossing(crossing, pre_roll=args.pre_roll)
    ic = state0 if args.known_ic else None
    t0 = time.perf_counter()
    est = identify_damping(record, sc.vehicle, bridge, initial_state=ic, options=opts)
    elapsed = time.perf_counter() - t0
    surface = None
    if args.search:
        surface = error_surface(
            record,
            sc.vehicle,
            bridge,
            kind=args.search,
            stiffness_grid=_grid(args.stiffness, "--stiffness"),
            damping_grid=opts.grid,
            initial_state=ic,
            options=opts,
        )
    truth = crossing.scenario.bridge.damping_ratio
    if args.json:
        doc: dict[str, Any] = {"file": str(args.file), "estimate": est.to_dict(), "elapsed_s": elapsed}
        doc["combined"] = fuse_estimates([est]).to_dict()
        doc["true_damping"] = truth
        if surface is not None:
            doc["surface"] = {
                "kind": surface.kind,
                "damping": surface.damping,
                "stiffness_factor": surface.stiffness_factor,
                "damping_grid": surface.damping_grid.tolist(),
                "stiffness_grid": surface.stiffness_grid.tolist(),
                "error": surface.error.tolist(),
            }
        print(json.dumps(doc))
        return 0
    print(
        f"crossing    {args.file} ({record.n_samples} samples, {record.sampling_rate:g} Hz, "
        + f"{record.speed:.2f} m/s)"
    )
    print(f"estimate    xi = {100 * est.damping_refined:.3f} % (grid {100 * est.damping:.1f} %)")
    print(f"status      {est.status}{': ' + est.reason if est.reason else ''}")
    if np.isfinite(est.std):
        lo, hi = est.interval
        print(
            f"interval    90 %: {100 * lo:.3f}-{100 * hi:.3f} % (std {100 * est.std:.3f} %); "
            f"noise {est.noise[0]:.3g}, {est.noise[1]:.3g} m/s^2"
        )
    print(
        f"quality     depth {est.depth:.3f}, sharpness {est.sharpness:.3g}, "
        + f"dynamic {est.dynamic_fraction:.3f}"
    )
    print(f"simulated   xi = {100 * truth:.3f} % (truth stored in the file)")
    if surface is not None:
        label = "EJ" if surface.kind == "bridge" else "K1"
        print(
            f"surface     minimum at xi = {100 * surface.damping:.1f} %, "
            + f"{label} x {surface.stiffness_factor:.3f}"
        )
    print(f"identified  in {elapsed:.3f} s")
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    sc = scenario_from_args(args)
    t0 = time.perf_counter()
    crossing = simulate_crossing(sc)
    elapsed = time.perf_counter() - t0
    path = crossing.save(args.out)
    if args.json:
        print(
            json.dumps(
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


def _study_parser(sub: Any) -> None:
    p = sub.add_parser(
        "study",
        help="run the paper's parametric studies (or your own) with figures and a report",
        description="Run studies: 'all', paper study names (see 'vbi study list') or YAML study files.",
    )
    p.add_argument("names", nargs="+", help="'list', 'all', study names or .yaml files")
    p.add_argument("--out", default="study-results", help="output folder (default: %(default)s)")
    p.add_argument("--cache", help="result cache folder (default: OUT/.cache)")
    p.add_argument("--no-cache", action="store_true", help="recompute every run")
    p.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    p.add_argument("--serial", action="store_true", help="run in this process only")
    p.add_argument("--dask", metavar="ADDRESS", help="run on the Dask scheduler at ADDRESS")
    p.add_argument("--reduced", action="store_true", help="a small grid of each study (quick check)")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--no-progress", action="store_true")


def _cmd_study(args: argparse.Namespace) -> int:
    from .studies.campaign import run_study
    from .studies.definitions import PAPER_STUDIES, select
    from .studies.report import render_report
    from .studies.runner import ResultCache

    if args.names == ["list"]:
        for name, st in PAPER_STUDIES.items():
            print(f"{name:<16} {st.figure:<12} {len(st.jobs()):>4} runs  {st.title}")
        return 0
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be ≥ 1 (got {args.workers})")
    if sum(bool(v) for v in (args.serial, args.dask)) > 1:
        raise ConfigError("choose one of --serial and --dask")
    backend: Backend = "serial" if args.serial else "dask" if args.dask else "local"
    studies = select(args.names)
    if args.reduced:
        studies = [st.reduced() for st in studies]
    out = Path(args.out)
    cache = None if args.no_cache else ResultCache(args.cache or out / ".cache")
    t0 = time.perf_counter()
    for st in studies:
        summary = run_study(
            st,
            out,
            cache=cache,
            backend=backend,
            workers=args.workers,
            dask_address=args.dask,
            progress=not args.no_progress,
            figures=not args.no_figures,
        )
        print(f"{st.name}: {summary['runs']} runs ({summary['cached']} cached) in {summary['wall_s']:.1f} s")
    header = [
        f"Generated by `vbi study {' '.join(args.names)}`"
        + (" --reduced" if args.reduced else "")
        + f" ({backend} backend); total {time.perf_counter() - t0:.0f} s for this invocation.",
        "Absolute error = |ξ identified (refined) / ξ true − 1| in %. Paper numbers: SPEC §3.",
    ]
    report = render_report(out, header=header)
    print(f"report: {report}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``vbi`` command."""
    parser = argparse.ArgumentParser(prog="vbi", description="drive-by bridge damping identification")
    sub = parser.add_subparsers(dest="command", required=True)
    _simulate_parser(sub)
    _identify_parser(sub)
    _study_parser(sub)
    args = parser.parse_args(argv)
    try:
        if args.command == "simulate":
            return _cmd_simulate(args)
        if args.command == "identify":
            return _cmd_identify(args)
        if args.command == "study":
            return _cmd_study(args)
    except VbiError as err:
        print(f"vbi {args.command}: error: {err}", file=sys.stderr)
        return 2
    parser.error(f"unknown command {args.command!r}")
    return 2  # pragma: no cover


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

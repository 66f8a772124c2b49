"""``vbi identify``: the damping of a recorded crossing (``.npz``) or of every crossing of a bag."""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..config.files import flatten_parameters
from ..errors import ConfigError
from ..identification import IdentificationOptions, error_surface, identify_damping
from ..identification.calibration.chain import calibrated_inputs, identify_calibrated
from ..identification.calibration.result import VehicleCalibration
from ..identification.combine import CombinedEstimate
from ..identification.fusion import fuse_estimates
from ..identification.record import AxleRecord
from ..pipeline.config import PipelineConfig, file_parameters
from ..simulation.crossing import load_crossing
from .common import _grid, _json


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
    p.add_argument("--pre-roll", type=float, help="seconds analysed before the bridge (default 0.25)")
    p.add_argument(
        "--no-calibrate",
        action="store_true",
        help="do not calibrate the vehicle on the approach road nor locate the bridge (the paper's method)",
    )
    p.add_argument(
        "--fix",
        default=None,
        metavar="NAMES",
        help="comma-separated calibration parameters held at their configured values "
        "(k1, k2, c1, c2, inertia, distance_factor, position)",
    )
    p.add_argument(
        "--record-approach",
        type=float,
        help="road before the bridge kept for the calibration [m] (default 45)",
    )
    p.add_argument(
        "--bridge-catalog",
        type=Path,
        metavar="FILE",
        help="bags: bridge catalog (YAML or CSV; = the config key bridge_catalog): every catalogued "
        "bridge a drive crosses is identified",
    )
    p.add_argument(
        "--store",
        type=Path,
        metavar="FILE",
        help="bags: write every estimate to this SQLite estimate store (one row per crossing)",
    )
    p.add_argument(
        "--vehicle",
        default=None,
        help="bags, --store: the vehicle's name in the store (default: the namespace)",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("more", nargs="*", type=Path, help="further bags (their crossings are fused with FILE's)")
    p.add_argument("--table", type=Path, help="bags: write the per-crossing table (CSV) here")
    p.add_argument("--workers", type=int, help="bags: local worker processes (default: 1)")
    p.add_argument("--dask", metavar="ADDRESS", help="bags: identify on the Dask scheduler at ADDRESS")
    p.add_argument("--progress", action="store_true", help="bags: progress bar on stderr")


def _with_calibration_args(cfg: PipelineConfig, args: argparse.Namespace) -> PipelineConfig:
    """``cfg`` with ``--no-calibrate``, ``--fix`` and ``--record-approach`` applied."""
    kw: dict[str, Any] = {}
    if args.no_calibrate:
        kw["calibrate"] = False
    if args.fix is not None:
        kw["calibration_fixed"] = args.fix
    if args.record_approach is not None:
        kw["record_approach"] = args.record_approach
    return dataclasses.replace(cfg, **kw) if kw else cfg


def _cmd_identify_bag(args: argparse.Namespace) -> int:
    from ..pipeline.config import PipelineConfig
    from ..studies.bags import combined_text, fuse_by_bridge, identify_bags, write_crossing_table
    from ..studies.runner import Backend

    if args.known_ic:
        raise ConfigError("--known-ic needs the true initial state, which a bag does not hold (only .npz)")
    cfg = PipelineConfig.from_file(args.config)
    if args.bridge_catalog is not None:
        cfg = dataclasses.replace(cfg, bridge_catalog=str(args.bridge_catalog))
    if args.lowpass is not None:
        cfg = dataclasses.replace(cfg, lowpass=args.lowpass)
    if args.pre_roll is not None:
        cfg = dataclasses.replace(cfg, pre_roll=args.pre_roll)
    cfg = _with_calibration_args(cfg, args)
    if args.elements is not None:
        bridge = dataclasses.replace(cfg.scenario.bridge, n_elements=args.elements)
        cfg = dataclasses.replace(cfg, scenario=cfg.scenario.replace(bridge=bridge))
    opts = cfg.identification_options()
    if args.grid is not None:
        opts = dataclasses.replace(opts, grid=_grid(args.grid, "--grid"))
    if args.no_refine:
        opts = dataclasses.replace(opts, refine=False)
    backend: Backend = "dask" if args.dask else ("local" if (args.workers or 1) > 1 else "serial")
    paths = [args.file, *args.more]
    t0 = time.perf_counter()
    bags, combined = identify_bags(
        paths,
        cfg,
        backend=backend,
        workers=args.workers,
        dask_address=args.dask,
        progress=args.progress,
        options=opts,
    )
    surfaces: list[dict[str, Any] | None] = []
    for b in bags:  # the paper's joint (ξ, EJ) or (ξ, K1) search, on the calibrated inputs
        c, e = b.case.crossing, b.estimate
        if not args.search or c.record is None or e.status == "rejected":
            surfaces.append(None)
            continue
        rec, veh = calibrated_inputs(c.record, cfg.scenario.vehicle, e.calibration)
        surfaces.append(_surface(rec, veh, cfg.scenario.bridge, args, opts, None))
    elapsed = time.perf_counter() - t0
    if args.table is not None:
        write_crossing_table(bags, args.table)
    by_bridge = fuse_by_bridge(bags, cfg)
    if args.store is not None:
        from ..monitoring.store import EstimateStore, records_from_bags

        with EstimateStore(args.store) as store:
            store.add_many(records_from_bags(bags, vehicle=args.vehicle or cfg.namespace))
    if args.json:
        print(
            _json(
                {
                    "bag": str(args.file),
                    "bags": [str(p) for p in paths],
                    "crossings": [
                        {
                            "bag": b.case.bag,
                            "index": b.case.crossing.index,
                            "bridge_id": b.bridge_id,
                            "samples": b.case.crossing.samples,
                            "problems": list(b.case.crossing.problems),
                            "estimate": b.estimate.to_dict(),
                            **({"surface": srf} if srf is not None else {}),
                        }
                        for b, srf in zip(bags, surfaces, strict=True)
                    ],
                    # one bridge's fusion: crossings of several bridges are fused per bridge only
                    "combined": _one_bridge(combined, by_bridge, cfg),
                    "bridges": {bid: c.to_dict() for bid, c in by_bridge.items()},
                    "elapsed_s": elapsed,
                }
            )
        )
        return 0
    print(f"bag         {', '.join(map(str, paths))}: {len(bags)} crossing(s)")
    if not bags and cfg.catalog() is not None:
        print("no crossing found: the drive passed none of the catalogued bridges")
    elif not bags:
        print(
            f"no crossing found: the odometry never passed the bridge entrance at x = {cfg.bridge_start:g} m "
            f"(span {cfg.scenario.bridge.span:g} m)"
        )
    for b, srf in zip(bags, surfaces, strict=True):
        c, e = b.case.crossing, b.estimate
        extra = f" ({e.reason})" if e.reason else ""
        xi = 100 * e.damping_refined
        where = f" {b.bridge_id}" if cfg.catalog() is not None else ""
        print(f"crossing {c.index:<3}{where} {c.samples:>7} samples  {e.status:<15} xi = {xi:.3f} %{extra}")
        _print_calibration(e.calibration)
        if srf is not None:
            _print_surface(srf)
    if bags and cfg.catalog() is None:
        print(combined_text(combined))
    elif bags:
        for bid, comb in by_bridge.items():
            print(f"bridge      {bid}")
            print(combined_text(comb))
    print(f"identified  in {elapsed:.3f} s")
    return 0


def _one_bridge(
    combined: CombinedEstimate, by_bridge: dict[str, CombinedEstimate], cfg: PipelineConfig
) -> dict[str, Any] | None:
    """The JSON's ``combined``: the fusion of every crossing without a catalog; with one, the
    crossed bridge's, or None when several were crossed (their ξ are not one quantity: a route's
    20 m and 40 m bridges were fused into the 40 m one's, the 20 m one "an outlier")."""
    if cfg.catalog() is None:
        return combined.to_dict()
    return next(iter(by_bridge.values())).to_dict() if len(by_bridge) == 1 else None


def _cmd_identify(args: argparse.Namespace) -> int:
    if args.file.is_dir() or args.file.suffix in (".mcap", ".db3"):
        return _cmd_identify_bag(args)
    for flag, value in (("--store", args.store), ("--bridge-catalog", args.bridge_catalog)):
        if value is not None:
            raise ConfigError(f"{flag} works on bags (a .npz crossing has one bridge and no vehicle clock)")
    crossing = load_crossing(args.file)
    sc = crossing.scenario
    cfg = PipelineConfig(scenario=sc)
    given: dict[str, Any] = {}
    if args.config is not None:  # the crossing's scenario, then the file (the bag path's keys too)
        given = file_parameters(args.config)  # a relative bridge_catalog: beside the file
        params = flatten_parameters(sc.to_dict())
        params.pop("bridge.damping_ratio", None)
        cfg = PipelineConfig.from_params({**params, **given})
        sc = cfg.scenario
    bridge = sc.bridge if args.elements is None else dataclasses.replace(sc.bridge, n_elements=args.elements)
    noisy = bool(np.any(crossing.noise_sigma > 0))
    cutoff = cfg.lowpass if "lowpass" in given else (100.0 if noisy else 0.0)
    if args.lowpass is not None:
        cutoff = args.lowpass
    kw: dict[str, Any] = {"lowpass": cutoff, "refine": not args.no_refine, "gravity": sc.gravity}
    if args.grid is not None:
        kw["grid"] = _grid(args.grid, "--grid")
    opts = dataclasses.replace(cfg.identification_options(), **kw)
    with_roll = cfg if args.pre_roll is None else dataclasses.replace(cfg, pre_roll=args.pre_roll)
    pre_roll = with_roll.analysed_pre_roll
    cfg = _with_calibration_args(cfg, args)
    calibrate = cfg.calibrate and not args.known_ic
    record, state0 = AxleRecord.from_crossing(
        crossing,
        pre_roll=pre_roll,
        approach=cfg.record_approach if calibrate else 0.0,
        run_out=cfg.calibration_options().search_room if calibrate else 0.0,
    )
    ic = state0 if args.known_ic else None
    t0 = time.perf_counter()
    if calibrate:  # the same chain as the bag path and the live identifier
        est = identify_calibrated(
            record, sc.vehicle, bridge, options=opts, calibration=cfg.calibration_options()
        )
    else:
        est = identify_damping(record, sc.vehicle, bridge, initial_state=ic, options=opts)
    elapsed = time.perf_counter() - t0
    surface = None
    if args.search:
        rec, veh = (
            calibrated_inputs(record, sc.vehicle, est.calibration, knot_spacing=cfg.odometry_knot_spacing)
            if calibrate
            else (record, sc.vehicle)
        )
        surface = _surface(rec, veh, bridge, args, opts, ic)
    truth = crossing.scenario.bridge.damping_ratio
    if args.json:
        doc: dict[str, Any] = {"file": str(args.file), "estimate": est.to_dict(), "elapsed_s": elapsed}
        doc["combined"] = fuse_estimates([est]).to_dict()
        doc["true_damping"] = truth
        if surface is not None:
            doc["surface"] = surface
        print(_json(doc))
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
    _print_calibration(est.calibration)
    print(
        f"quality     depth {est.depth:.3f}, sharpness {est.sharpness:.3g}, "
        + f"dynamic {est.dynamic_fraction:.3f}"
    )
    print(f"simulated   xi = {100 * truth:.3f} % (truth stored in the file)")
    if surface is not None:
        _print_surface(surface)
    print(f"identified  in {elapsed:.3f} s")
    return 0


def _print_calibration(cal: VehicleCalibration) -> None:
    if cal.status == "off":
        return
    if cal.status == "nominal":
        print(f"calibration nominal vehicle: {cal.reason}")
        return
    print(
        f"calibration K1 x {cal.k1_factor:.4f}, K2 x {cal.k2_factor:.4f}, C1 x {cal.c1_factor:.3f}, "
        f"C2 x {cal.c2_factor:.3f}, I x {cal.inertia_factor:.4f}, distance x {cal.distance_factor:.5f}, "
        f"entrance {cal.entrance_offset:+.3f} m; approach residual {cal.approach_residual:.3g} m, "
        f"misfit ratio {cal.misfit_ratio:.3g}"
    )


def _surface(
    record: AxleRecord,
    vehicle: Any,
    bridge: Any,
    args: argparse.Namespace,
    opts: IdentificationOptions,
    ic: Any,
) -> dict[str, Any]:
    """The (ξ, stiffness factor) error surface of ``--search`` as JSON-ready data."""
    surface = error_surface(
        record,
        vehicle,
        bridge,
        kind=args.search,
        stiffness_grid=_grid(args.stiffness, "--stiffness"),
        damping_grid=opts.grid,
        initial_state=ic,
        options=opts,
    )
    return {
        "kind": surface.kind,
        "damping": surface.damping,
        "stiffness_factor": surface.stiffness_factor,
        "damping_grid": surface.damping_grid.tolist(),
        "stiffness_grid": surface.stiffness_grid.tolist(),
        "error": surface.error.tolist(),
    }


def _print_surface(surface: dict[str, Any]) -> None:
    label = "EJ" if surface["kind"] == "bridge" else "K1"
    print(
        f"surface     minimum at xi = {100 * surface['damping']:.1f} %, "
        + f"{label} x {surface['stiffness_factor']:.3f}"
    )

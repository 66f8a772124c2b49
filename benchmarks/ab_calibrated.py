"""A/B of the calibrated chain against another commit: CPU time per crossing, and the same results.

    .venv/bin/python benchmarks/ab_calibrated.py BASE_REV [--rounds N] [--repeat N] [--snr 0 20]
        [--spans 15m 25m 35m] [--speeds 10 15 20 25 30]

Checks ``BASE_REV`` out into a temporary git worktree and runs ``identify_calibrated`` on the same
crossings (simulated once, here, and handed to both sides as a pickle) with that commit's
``vbi_core`` (A) and with this tree's (B), in fresh subprocesses alternating A and B for
``--rounds`` rounds, each taking the minimum process CPU time of ``--repeat`` calls (issue 25,
item 6: the goal is ≤ 0.5 s for every crossing of 15-35 m at 10-30 m/s). Every field of the
estimates (and of their calibration) is compared between A and B: an optimisation must leave
them bit for bit the same (the committed study results are checked so).
"""

from __future__ import annotations

import argparse
import dataclasses
import pickle
import tempfile
from pathlib import Path
from typing import Any

from ab import alternate, run_workload, sides

WORKLOAD = r"""
import dataclasses, json, pickle, sys, time
import vbi_core
from vbi_core.identification import identify_calibrated
cases = pickle.load(open(sys.argv[1], "rb"))
repeat = int(sys.argv[2])
def fields(e):
    out = {}
    for f in dataclasses.fields(e):
        v = getattr(e, f.name)
        items = [(f"{f.name}.{g.name}", getattr(v, g.name)) for g in dataclasses.fields(v)] if dataclasses.is_dataclass(v) else [(f.name, v)]
        out.update({k: repr(w) for k, w in items if isinstance(w, (float, int, str, tuple))})
    return out
out = {"file": vbi_core.__file__}
for name, (rec, vehicle, bridge) in cases.items():
    e = identify_calibrated(rec, vehicle, bridge)
    ts = []
    for _ in range(repeat):
        t0 = time.process_time(); e = identify_calibrated(rec, vehicle, bridge); ts.append(time.process_time() - t0)
    out[name] = {"cpu": min(ts), "estimate": fields(e)}
print(json.dumps(out))
"""


def _cases(vehicle: str, spans: list[str], speeds: list[float], snrs: list[float]) -> dict[str, object]:
    from vbi_core import AxleRecord, Bridge, Scenario, simulate_crossing
    from vbi_core.studies.vehicle_form import ISSUE_TRUCK

    cases: dict[str, object] = {}
    for span in spans:
        for speed in speeds:
            for snr in snrs:
                if vehicle == "half_car":
                    sc = Scenario(
                        bridge=Bridge.preset(span, damping_ratio=0.03),
                        speed=speed,
                        approach=50.0,
                        run_out=4.0,
                        snr=snr,
                        noise_seed=7,
                    )
                    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
                    cases[f"{span} {speed:g} m/s SNR {snr:g}"] = (rec, sc.vehicle, sc.bridge)
                    continue
                # bench_identify.py --axles-only: the 4-DOF truck on honest data (Newmark, 2× elements)
                bridge = Bridge.preset(span)
                car = dataclasses.replace(ISSUE_TRUCK, sensors=vehicle)
                sc = Scenario(
                    bridge=dataclasses.replace(bridge, n_elements=2 * bridge.n_elements),
                    vehicle=car,
                    speed=speed,
                    approach=70.0,
                    run_out=5.0,
                    integrator="newmark",
                    snr=snr,
                    noise_seed=7,
                )
                rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=50.0, run_out=4.0)
                cases[f"{span} {speed:g} m/s SNR {snr:g} 4-DOF {vehicle}"] = (rec, car, bridge)
    return cases


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("base", help="git revision to compare against (A)")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--snr", type=float, nargs="+", default=[0.0])
    ap.add_argument("--spans", nargs="+", default=["15m", "25m", "35m"])
    ap.add_argument("--speeds", type=float, nargs="+", default=[10.0, 15.0, 20.0, 25.0, 30.0])
    ap.add_argument(
        "--vehicle",
        choices=["half_car", "axle", "body"],
        default="half_car",
        help="the paper's half-car, or bench_identify's 4-DOF truck with its sensors on the axles or the body",
    )
    args = ap.parse_args()
    best: dict[str, dict[str, float]] = {"A": {}, "B": {}}
    estimates: dict[str, dict[str, object]] = {"A": {}, "B": {}}
    with tempfile.TemporaryDirectory() as tmp, sides(args.base, Path(tmp)) as cores:
        cases = Path(tmp) / "cases.pkl"
        cases.write_bytes(pickle.dumps(_cases(args.vehicle, args.spans, args.speeds, args.snr)))

        def run(core: Path) -> dict[str, Any]:
            return run_workload(core, WORKLOAD, str(cases), str(args.repeat))

        for side, data in alternate(cores, args.rounds, run):
            for name, val in data.items():
                cpu = float(val["cpu"])
                best[side][name] = min(best[side].get(name, cpu), cpu)
                estimates[side][name] = val["estimate"]
    print(f"A = {args.base}, B = this tree; CPU time [s], min of {args.repeat} × {args.rounds} rounds")
    print("| crossing | A [s] | B [s] | B/A | ≤ 0.5 s | estimates |")
    print("|---|---|---|---|---|---|")
    for name, a in best["A"].items():
        b = best["B"][name]
        ea, eb = estimates["A"][name], estimates["B"][name]
        same = "identical"
        if ea != eb:  # how far ξ moved, relative
            xa, xb = (float(e["damping_refined"]) for e in (ea, eb))  # type: ignore[index]
            same = f"different: ξ × (1 {xb / xa - 1:+.1e})"
        print(f"| {name} | {a:.3f} | {b:.3f} | {b / a:.2f} | {'yes' if b <= 0.5 else 'no'} | {same} |")


if __name__ == "__main__":
    main()

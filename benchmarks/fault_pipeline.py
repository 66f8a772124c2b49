"""Benchmark: readers of the live pipeline killed (SIGKILL) mid-crossing and restarted.

    .venv/bin/python benchmarks/fault_pipeline.py [--cycles 10] [--victims identifier recorder subscriber]
        [--load]

The identifier, the recorder and a third reliable subscriber of both axle streams (the
``ECHO`` script of ``tests/test_faults.py``) run as separate processes with the bringup's Fast
DDS profiles and LOCALHOST discovery, as the tests run them. Each cycle drives two crossings of
the 35 m bridge at 10 m/s (5.7 s of data each) at real time, each by its own simulator process
that starts once every reader has matched: in the first the victim is SIGKILLed when the front
axle enters the bridge and started again at once; the second is the next complete crossing.
Per victim the table gives the simulator's publishing time over the data's duration (the
drive with the kill and the restart, and the next one; median and max), the simulator's publish calls that stalled over 1.5 s (a dead reader on shared memory), the time from the restart to the
victim listening (its ready line), what the surviving readers lost (samples published minus
taken: the identifier's crossings not ``ok``, the subscriber's counts, the recorder's bags),
the next crossings the restarted identifier identified ``ok``, and the Fast DDS files in
``/dev/shm`` before and after (files, MB). A second table gives each process's CPU time per
second of data in the drives without a kill (the cores the pipeline asks for: when they add up
to more than the machine has, no pace is kept, kill or not). ``--load`` keeps one core busy
meanwhile.
"""

from __future__ import annotations

import argparse
import multiprocessing
import re
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from readers import Readers, cpu_s, graph_env, simulator_cpu_s
from rosutil import reserved_domain, spawn, wait_for_line
from test_faults import ECHO, SLOW, _bag, _paced

VICTIMS = ("identifier", "recorder", "subscriber")


def _shm() -> tuple[int, float]:
    """Fast DDS files in /dev/shm: (count, MB)."""
    files = [p for p in Path("/dev/shm").glob("*fastrtps*")]
    return len(files), sum(p.stat().st_size for p in files if p.exists()) / 1e6


def _busy() -> None:
    while True:
        pass


def run_victim(victim: str, cycles: int, env: dict[str, str], work: Path) -> dict[str, Any]:
    readers = Readers(env, work, identifier=SLOW, subscriber=("subscriber", ECHO))
    for name in VICTIMS:
        readers.start(name)
    paces: dict[str, list[float]] = {"killed": [], "next": []}
    held: list[int] = []
    restart_s: list[float] = []
    cores: list[dict[str, float]] = []
    published, next_ok = 0, 0
    stamp = 0.0
    try:
        for c in range(cycles):
            for drive in ("killed", "next"):
                log = work / f"sim{c}{drive}.log"
                params = {**SLOW, "crossings": 1, "real_time_factor": 1.0, "exit_when_done": True}
                params.update(startup_wait=60.0, subscribers=3, start_stamp=stamp)
                sim = spawn("vbi_sim_node.node", params, env, log)
                stamp += 100.0
                cpu0 = {k: cpu_s(p.pid) for k, p in readers.procs.items()}
                if drive == "killed":
                    if wait_for_line(log, "front axle on the bridge", 300) is None:  # a busy machine: minutes
                        raise RuntimeError(log.read_text())
                    readers.procs[victim].kill()
                    readers.procs[victim].wait(timeout=10)
                    restart_s.append(readers.start(victim))
                if sim.wait(timeout=300) != 0:
                    raise RuntimeError(log.read_text())
                n, wall, data, _, h = _paced(log)  # h: publish calls stalled over 1.5 s
                published += n
                paces[drive].append(wall / data)
                held.append(h)
                if drive == "next":  # every process's CPU per second of data, no kill
                    use = {k: (cpu_s(p.pid) - cpu0[k]) / data for k, p in readers.procs.items()}
                    cores.append({"simulator": simulator_cpu_s(log) / data, **use})
            if victim == "identifier":  # the next crossing, after the restart
                rx = r"crossing \d+: (\w+), xi = "
                found = None
                end = time.monotonic() + 30
                while time.monotonic() < end and found is None:
                    found = [m.group(1) for m in re.finditer(rx, readers.logs["identifier"][-1].read_text())]
                    found = found if found and found[-1] != "rejected" else None
                    time.sleep(0.1)
                next_ok += bool(found and found[-1] == "ok")
        # the survivors' losses, once the last crossing is identified (or 30 s)
        rx = r"crossing \d+: \w+, xi = "
        end = time.monotonic() + 30
        while time.monotonic() < end:
            if len(re.findall(rx, readers.logs["identifier"][-1].read_text())) >= (
                1 if victim == "identifier" else 2 * cycles
            ):
                break
            time.sleep(0.1)
    finally:
        readers.stop()
    lost: dict[str, int] = {}
    if victim != "identifier":
        statuses = re.findall(r"crossing \d+: (\w+), xi = ", readers.logs["identifier"][0].read_text())
        lost["identifier (crossings not ok)"] = 2 * cycles - statuses.count("ok")
    if victim != "subscriber":
        counts = re.findall(r"received (\d+) (\d+)", readers.logs["subscriber"][0].read_text())
        lost["subscriber"] = published - min(int(x) for x in counts[-1]) if counts else published
    if victim != "recorder":
        topics = _bag(readers.bags[0])
        lost["recorder"] = published - min(
            len(topics["/vbi/axle_front/imu"]), len(topics["/vbi/axle_rear/imu"])
        )
    return {
        "victim": victim,
        "cycles": cycles,
        "pace": paces,
        "held": held,
        "restart": restart_s,
        "lost": lost,
        "next_ok": next_ok if victim == "identifier" else None,
        "published": published,
        "cores": cores,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=10)
    ap.add_argument("--victims", nargs="+", default=list(VICTIMS), choices=list(VICTIMS))
    ap.add_argument("--load", action="store_true", help="keep one core busy meanwhile")
    args = ap.parse_args()
    busy = multiprocessing.Process(target=_busy, daemon=True) if args.load else None
    if busy is not None:
        busy.start()
    rows = []
    try:
        for victim in args.victims:
            with tempfile.TemporaryDirectory() as tmp, reserved_domain() as domain:
                env = graph_env(domain, Path(tmp))
                before = _shm()
                row = run_victim(victim, args.cycles, env, Path(tmp))
                row["shm"] = (before, _shm())
                rows.append(row)
    finally:
        if busy is not None:
            busy.terminate()
    print(
        f"\n{'one core busy' if args.load else 'idle'}; 35 m bridge at 10 m/s, 5.7 s of data per drive, real time\n"
    )
    print(
        "| victim | kills | publish time / data, drive with the kill (median / max) | the next drive (median / max) | publish calls stalled > 1.5 s | restart to ready [s] "
        "(median / max) | lost by the survivors | next crossing ok | /dev/shm before → after |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        (f0, b0), (f1, b1) = r["shm"]
        lost = ", ".join(f"{k}: {v}" for k, v in r["lost"].items())
        nxt = f"{r['next_ok']}/{r['cycles']}" if r["next_ok"] is not None else "—"
        print(
            f"| {r['victim']} | {r['cycles']} | {np.median(r['pace']['killed']):.3f} / {max(r['pace']['killed']):.3f} | "
            f"{np.median(r['pace']['next']):.3f} / {max(r['pace']['next']):.3f} | "
            f"{sum(r['held'])} | {np.median(r['restart']):.2f} / {max(r['restart']):.2f} | {lost} | {nxt} | "
            f"{f0} files {b0:.1f} MB → {f1} files {b1:.1f} MB |"
        )
    print(
        "\nCPU per second of data in the drives without a kill (cores per real-time s, median): what the "
        "pipeline asks of the machine; over its cores the pace falls behind whatever dies\n"
    )
    names = ["simulator", *VICTIMS]
    print("| victim's run | " + " | ".join(names) + " | sum |")
    print("|---|" + "---|" * (len(names) + 1))
    for r in rows:
        med = {k: float(np.median([c[k] for c in r["cores"]])) for k in names}
        print(
            f"| {r['victim']} | "
            + " | ".join(f"{med[k]:.2f}" for k in names)
            + f" | {sum(med.values()):.2f} |"
        )


if __name__ == "__main__":
    main()

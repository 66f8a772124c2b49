"""A bridge catalog (issue 26, item 1): one drive over two catalogued bridges gives two
estimates, each with its bridge's id and within the single-bridge accuracy; without a catalog
nothing changes; ``vbi identify BAG --store S`` twice holds each crossing once (item 2)."""

from __future__ import annotations

import dataclasses
import functools
import json
from pathlib import Path

import numpy as np
import pytest

from vbi_core import simulate_crossing
from vbi_core.cli import main as vbi
from vbi_core.config.catalog import BridgeCatalog, load_catalog, parse_catalog
from vbi_core.errors import ConfigError
from vbi_core.io.bag_writer import write_drive_bag
from vbi_core.io.drive import DriveMessages, drive_messages
from vbi_core.io.route import RouteAssembler
from vbi_core.monitoring.store import EstimateStore
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_bag

EPOCH_NS = 1_800_000_000_123_456_789
SPEED = 21.0
APPROACH = 60.0

#: Two bridges of their own (no preset): 18 m at ξ 2.2 % (4.9 Hz) and 27 m at ξ 3.6 % (3.6 Hz).
BRIDGES = {
    "north_18m": {
        "span": 18.0,
        "youngs_modulus": 3.5e10,
        "second_moment": 0.75,
        "mass_per_length": 26000.0,
        "damping_ratio": 0.022,
    },
    "south_27m": {
        "span": 27.0,
        "youngs_modulus": 3.4e10,
        "second_moment": 1.9,
        "mass_per_length": 24000.0,
        "damping_ratio": 0.036,
    },
}


def _single(name: str) -> PipelineConfig:
    """The one-bridge configuration of ``name`` (bridge at odom x = APPROACH)."""
    params = {f"bridge.{k}": v for k, v in BRIDGES[name].items()}
    return PipelineConfig.from_params({**params, "speed": SPEED, "approach": APPROACH})


@functools.cache
def _drives() -> tuple[list[DriveMessages], dict[str, float], dict[str, DriveMessages]]:
    """One drive over north then south (their simulations joined end to end, the odometry and the
    clock running on), the entrances along it, and each bridge's drive on its own."""
    drives, entrances, alone = [], {}, {}
    x0, t0 = 0.0, EPOCH_NS
    for name in ("north_18m", "south_27m"):
        cfg = _single(name)
        cr = simulate_crossing(cfg.scenario)
        entrance = x0 + APPROACH
        d = drive_messages(cr, bridge_start=entrance, t0_ns=t0, odom_rate=200.0)
        drives.append(d)
        alone[name] = drive_messages(cr, bridge_start=APPROACH, t0_ns=EPOCH_NS, odom_rate=200.0)
        entrances[name] = entrance
        fs = cfg.scenario.sampling_rate
        x0 = entrance + float(cr.position[-1]) + SPEED / fs
        t0 = int(d.stamps_ns[-1]) + round(1e9 / fs)
    return drives, entrances, alone


def _catalog_yaml(entrances: dict[str, float]) -> str:
    lines = ["bridges:"]
    for name in ("south_27m", "north_18m"):  # not in the order of the route
        lines.append(f"  - id: {name}")
        lines.append(f"    entrance: {entrances[name]!r}")
        lines += [f"    {k}: {v!r}" for k, v in BRIDGES[name].items() if k != "damping_ratio"]
    return "\n".join(lines) + "\n"


def test_a_drive_over_two_catalogued_bridges_gives_both_estimates_as_each_bridge_alone(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    drives, entrances, alone = _drives()
    catalog = tmp_path / "route.yaml"
    catalog.write_text(_catalog_yaml(entrances))
    config = tmp_path / "vehicle.yaml"
    config.write_text(f"/**:\n  ros__parameters:\n    speed: {SPEED}\n    bridge_catalog: route.yaml\n")
    bag = tmp_path / "route_bag"
    write_drive_bag(bag, drives, namespace=PipelineConfig.from_file(config).namespace)

    store = tmp_path / "estimates.sqlite"
    docs = []
    for _ in range(2):  # the same bag into the store twice: each crossing once
        assert vbi(["identify", str(bag), "--config", str(config), "--json", "--store", str(store)]) == 0
        docs.append(json.loads(capsys.readouterr().out))
    assert docs[0]["crossings"] == docs[1]["crossings"]
    doc = docs[0]
    assert [c["bridge_id"] for c in doc["crossings"]] == ["north_18m", "south_27m"]  # in the order crossed
    assert set(doc["bridges"]) == {"north_18m", "south_27m"}
    # two bridges' ξ are not one quantity: no fusion of both (it was the 27 m one's, the 18 m one
    # "an outlier"), each bridge's under "bridges"
    assert doc["combined"] is None
    assert all(b["n_outliers"] == 0 and b["n_used"] == 1 for b in doc["bridges"].values())
    for c in doc["crossings"]:
        est, bid = c["estimate"], c["bridge_id"]
        truth = BRIDGES[bid]["damping_ratio"]
        # the single-bridge pipeline on the same crossing alone: the same answer
        one = _single(bid)
        single_bag = tmp_path / f"alone_{bid}"
        write_drive_bag(single_bag, [alone[bid]], namespace=one.namespace)
        ((alone_crossing, ref),) = identify_bag(single_bag, one)  # no catalog: as before
        assert alone_crossing.bridge_id == ""
        assert one.bridge_name("") == f"bridge_{BRIDGES[bid]['span']:g}m"
        assert est["status"] == ref.status == "ok", (est["reason"], ref.reason)
        # (the odometry's x is offset along the route: its rounding differs, ~1e-7 in ξ)
        np.testing.assert_allclose(est["damping_refined"], ref.damping_refined, rtol=0, atol=1e-6)
        np.testing.assert_allclose(est["interval"], ref.interval, rtol=0, atol=1e-6)
        # and the single-bridge accuracy against the simulated truth
        assert est["damping_refined"] == pytest.approx(truth, rel=0.02)
        # (one 90 % interval need not hold the truth: coverage is measured over many seeded runs,
        # docs/intervals.md; here the interval must be the single-bridge pipeline's, as above)
    with EstimateStore(store) as s:
        rows = s.records()
    assert [(r.bridge_id, r.vehicle, r.crossing_index, r.source) for r in rows] == [
        ("north_18m", "/vbi", 0, str(bag)),
        ("south_27m", "/vbi", 1, str(bag)),
    ]
    for r, c in zip(rows, doc["crossings"], strict=True):
        est = c["estimate"]
        assert (r.damping, r.std, r.status) == (est["damping_refined"], est["std"], est["status"])
        assert r.crossing_time == est["exit_time"]


def test_a_csv_catalog_reads_as_the_yaml_one(tmp_path: Path) -> None:
    entrances = {"north_18m": 60.0, "south_27m": 250.5}
    yaml_cat = parse_catalog(_catalog_yaml(entrances))
    keys = ["id", "entrance", "span", "youngs_modulus", "second_moment", "mass_per_length", "latitude"]
    rows = [",".join(keys)]
    for b in yaml_cat:
        rows.append(
            f"{b.id},{b.entrance},{b.bridge.span},{b.bridge.youngs_modulus},"
            f"{b.bridge.second_moment},{b.bridge.mass_per_length},"
        )
    path = tmp_path / "route.csv"
    path.write_text("\n".join(rows) + "\n")
    assert load_catalog(path) == yaml_cat


@pytest.mark.parametrize(
    ("entries", "words"),
    [
        ([], "no bridge"),
        ([{"id": "a", "entrance": 10.0}, {"id": "a", "entrance": 90.0}], "listed twice"),
        ([{"id": "a", "entrance": 10.0, "span": 20.0}, {"id": "b", "entrance": 25.0}], "overlap"),
        ([{"id": "a", "entrance": 10.0, "colour": "red"}], "unknown key(s) colour"),
        ([{"id": "a"}], "no 'entrance'"),
        ([{"id": "a b", "entrance": 1.0}], "must be 1-64 letters"),
        ([{"id": "a", "entrance": 1.0, "span": -3.0}], "bridge.span"),
        ([{"id": "a", "entrance": 1.0, "latitude": 91.0}], "latitude must be in"),
    ],
)
def test_a_wrong_catalog_is_refused_naming_what_is_wrong(
    entries: list[dict[str, object]], words: str
) -> None:
    with pytest.raises(ConfigError, match=words.replace("(", r"\(").replace(")", r"\)")):
        BridgeCatalog.from_entries(entries)


def test_a_missing_catalog_file_fails_the_configuration_at_start_up(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read bridge catalog"):
        PipelineConfig(bridge_catalog=str(tmp_path / "none.yaml"))
    cfg = dataclasses.replace(PipelineConfig(), bridge_catalog="")
    assert cfg.catalog() is None


def test_a_flush_between_two_bridges_leaves_the_next_bridges_approach_open() -> None:
    drives, entrances, _ = _drives()
    cat = parse_catalog(_catalog_yaml(entrances))
    cfg = PipelineConfig.from_params({"speed": SPEED})
    asm = RouteAssembler(
        {b.id: cfg._assembler(b.entrance, b.bridge.span) for b in cat}  # as route_assembler() builds it
    )
    north, south = drives
    asm.add_serialized(north.front, north.rear, north.odom)
    cut = int(0.4 * south.stamps_ns.size)  # the vehicle ~22 m before the south bridge
    odom_cut = int(np.searchsorted(south.odom_index, cut))
    asm.add_serialized(south.front[:cut], south.rear[:cut], south.odom[:odom_cut])
    flushed, missing = asm.flush()  # ~/flush: closes what is done, not the bridge ahead
    assert [c.bridge_id for c in flushed] == ["north_18m"]
    assert missing == ""
    asm.add_serialized(south.front[cut:], south.rear[cut:], south.odom[odom_cut:])
    (last,) = asm.poll() + asm.finish()
    assert last.bridge_id == "south_27m"
    assert last.complete, last.problems
    assert last.record is not None
    assert last.record.position[0] < -cfg.record_approach + 1.0  # its whole approach road

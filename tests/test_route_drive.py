"""The simulator's drive over a catalogued route (issue 26): every catalogued bridge in the
order of the entrances, each its own model and truth, the odometry and the clock running on
across the joins, so that the identifier's route assembler cuts each bridge at its entrance."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vbi_core.errors import ConfigError
from vbi_core.io.messages import decode_odometry
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.route_drive import route_drive, route_segments

SPEED = 24.0
FS = 4096.0
CATALOG = """bridges:
  - {id: far_21m, entrance: 80.0, span: 21.0, second_moment: 1.1, mass_per_length: 23e3, damping_ratio: 0.031}
  - {id: near_17m, entrance: 20.0, span: 17.0, second_moment: 0.7, mass_per_length: 26e3, damping_ratio: .022}
"""


def _cfg(tmp_path: Path, catalog: str = CATALOG, **extra: object) -> PipelineConfig:
    (tmp_path / "route.yaml").write_text(catalog)
    return PipelineConfig.from_params(
        {
            "bridge_catalog": str(tmp_path / "route.yaml"),
            "approach": 20.0,
            "speed": SPEED,
            "sampling_rate": FS,
            "snr": 20.0,
            "calibrate": False,  # no 45 m of approach road kept: the test's drive is short
            **extra,
        }
    )


def test_the_route_drive_passes_every_bridge_in_order_with_the_odometry_running_on(tmp_path: Path) -> None:
    cfg = _cfg(tmp_path)
    t0 = 1_800_000_000_000_000_000
    drive = route_drive(cfg, 1, t0_ns=t0)
    segs = drive.segments
    assert [s.bridge_id for s in segs] == ["near_17m", "far_21m"]  # by entrance, not file order
    assert [s.scenario.bridge.span for s in segs] == [17.0, 21.0]
    assert [s.scenario.bridge.damping_ratio for s in segs] == [0.022, 0.031]  # the catalog's truth
    # pass 1 of 2 bridges: segments 2 and 3 of scenario_for (their own road and noise seeds)
    assert [s.scenario.noise_seed for s in segs] == [cfg.scenario_for(k).noise_seed for k in (2, 3)]
    assert segs[0].scenario.road.seed != segs[1].scenario.road.seed
    m = drive.messages
    dt = np.diff(m.stamps_ns)
    assert m.stamps_ns[0] == t0
    assert dt.max() - dt.min() <= 1  # one sample period throughout, the joins too [ns]
    _, x, _ = decode_odometry(m.odom)
    t_odom = m.stamps_ns[m.odom_index]
    step = np.diff(x) / (np.diff(t_odom) * 1e-9)
    # no jump at the join (its stamp is rounded to the ns: 0.4 ns of a 244 us period)
    np.testing.assert_allclose(step, SPEED, rtol=1e-5)
    assert x[0] == pytest.approx(0.0, abs=1e-9)
    # the front axle reaches each entrance at the catalog's odometry x
    for k, seg in zip(drive.entrances, segs, strict=True):
        xk = np.interp(m.stamps_ns[k], t_odom, x)
        assert xk == pytest.approx(seg.entrance, abs=SPEED / FS + 1e-9)
    # the identifier's route assembler cuts both bridges, each whole
    asm = cfg.route_assembler()
    asm.add_serialized(m.front, m.rear, m.odom)
    crossings = asm.poll() + asm.finish()
    assert [c.bridge_id for c in crossings] == ["near_17m", "far_21m"]
    assert all(c.complete for c in crossings), [c.problems for c in crossings]


def test_a_bridge_too_close_behind_the_one_before_is_refused_naming_it(tmp_path: Path) -> None:
    close = CATALOG.replace("entrance: 80.0", "entrance: 60.0")  # 17 m + 3 m + 4 m run-out: 16 m left
    with pytest.raises(ConfigError, match=r"far_21m \(entrance 60 m\) leaves 15\.99\d m of approach road"):
        route_segments(_cfg(tmp_path, close), 0)
    first = r"near_17m \(entrance 20 m\) leaves 20\.000 m of approach road \(from 0 m\)"
    with pytest.raises(ConfigError, match=first):
        route_segments(_cfg(tmp_path, approach=25.0), 0)


def test_without_a_catalog_the_drive_is_the_configured_bridge_at_approach() -> None:
    cfg = PipelineConfig.from_params({"approach": 30.0, "speed": SPEED})
    (seg,) = route_segments(cfg, 3)
    assert seg.bridge_id == ""
    assert seg.entrance == cfg.bridge_start == 30.0
    assert seg.scenario == cfg.scenario_for(3)

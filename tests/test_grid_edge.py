"""A damping above the paper's grid is identified by the default chain (issue 22).

The likelihood searches 0.2-10 % (its own grid); the paper's grid (0.5-6 %) only shows the curve.
The grid-edge check compared the likelihood's estimate with the paper's grid, so a true ξ of
7.3 % was found (7.3000 %) but flagged ``low_confidence``, "minimum at the grid edge (7.30 %)".
A grid configured with other ends still bounds the estimate
(``test_identify.py::test_grid_that_misses_the_truth_gives_low_confidence_at_the_edge``).
"""

from __future__ import annotations

import pytest

from vbi_core import AxleRecord, Bridge, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import IdentificationOptions, identify_calibrated


def test_a_damping_above_the_paper_grid_is_identified_ok() -> None:
    # a bridge of no preset (26 m, f1 ≈ 3.4 Hz), noise-free, 18 m/s
    xi = 0.073
    bridge = Bridge(
        span=26.0, youngs_modulus=3.5e10, second_moment=1.9, mass_per_length=24000.0, damping_ratio=xi
    )
    sc = Scenario(bridge=bridge, road=RoadSpec(road_class="A", seed=41), speed=18.0, approach=50.0)
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
    est = identify_calibrated(rec, sc.vehicle, sc.bridge, options=IdentificationOptions())
    assert est.status == "ok", est.reason
    assert est.damping_refined == pytest.approx(xi, rel=1e-3)
    lo, hi = est.interval
    assert lo <= xi <= hi

"""The bridge-position search finds the configured entrance whatever the true damping (issue 22,
item 2).

The search scanned the offset δ with ξ held at 3 % and then polished (ξ, δ): far from 3 % the
scan's smallest mismatch was at a wrong δ (and the polish was bounded to the paper's grid,
0.5-6 %). A 35 m bridge at ξ 1.3 %, 12.4 m/s, SNR 20 was located 1.48 m off with ξ 46 % off,
``model_mismatch``. Now ξ is minimised at every scanned δ, over the likelihood's 0.2-10 %.
"""

from __future__ import annotations

import pytest

from vbi_core import AxleRecord, Bridge, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import IdentificationOptions, identify_calibrated


def _bridge(span: float, damping: float) -> Bridge:
    """Bridges of their own (no preset): E 35 GPa, J and μ such that f1 is 3.2-3.6 Hz."""
    j, mu = {26.0: (1.9, 24000.0), 33.0: (3.0, 20000.0)}[span]
    return Bridge(
        span=span, youngs_modulus=3.5e10, second_moment=j, mass_per_length=mu, damping_ratio=damping
    )


CASES = {
    # name: (bridge, speed [m/s], SNR (0: noise-free), seed of road and noise, tolerance on ξ)
    "35m_xi1.3_snr20": (Bridge.preset("35m", damping_ratio=0.013), 12.4, 20.0, 1, 0.05),
    "33m_xi0.5_snr20": (_bridge(33.0, 0.005), 16.6, 20.0, 5980, 0.1),
    "33m_xi5_snr50": (_bridge(33.0, 0.05), 20.3, 50.0, 2870, 0.05),
    "26m_xi8_noise_free": (_bridge(26.0, 0.08), 20.2, 0.0, 668, 0.001),
    "26m_xi8_snr20": (_bridge(26.0, 0.08), 13.0, 20.0, 7868, 0.1),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_bridge_is_located_where_configured_for_a_damping_far_from_3_percent(case: str) -> None:
    bridge, speed, snr, seed, tol = CASES[case]
    sc = Scenario(
        bridge=bridge,
        road=RoadSpec(road_class="A", seed=seed),
        speed=speed,
        approach=50.0,
        snr=snr,
        noise_seed=seed,
    )
    # the record the pipeline keeps: 45 m before the entrance, 3.5 m after the rear axle leaves
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
    est = identify_calibrated(rec, sc.vehicle, sc.bridge, options=IdentificationOptions(lowpass=100.0))
    assert abs(est.calibration.position_offset) < 0.1
    assert est.status != "model_mismatch", est.reason
    assert est.damping_refined == pytest.approx(bridge.damping_ratio, rel=tol)

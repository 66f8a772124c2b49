"""A long-running identifier's memory: an identified crossing leaves no reference cycle behind.

Objects in a cycle are freed only by the cyclic garbage collector, whose full collections are
rare; a cycle that holds a crossing's bridge responses (tens of MB of modal histories) made the
identifier's resident memory grow crossing after crossing (issue 23: 214 → 665 MB over 40
crossings of the 35 m bridge at 10-12.5 m/s; flat at 214-238 MB without the cycle).
"""

from __future__ import annotations

import dataclasses
import gc

import numpy as np
import pytest

from vbi_core import AxleRecord, Bridge, IdentificationOptions, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import identify_calibrated


@pytest.mark.parametrize("snr", [0.0, 20.0])
def test_an_identified_crossing_leaves_no_reference_cycle_of_its_objects(snr: float) -> None:
    road = RoadSpec(road_class="A", seed=3)
    sc = Scenario(bridge=Bridge.preset("15m"), road=road, approach=50.0, speed=25.0)
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
    if snr > 0:
        rng = np.random.default_rng(7)
        noise = rng.standard_normal(rec.acceleration.shape) * np.std(rec.acceleration, axis=0) / snr
        rec = dataclasses.replace(rec, acceleration=rec.acceleration + noise)
    opts = IdentificationOptions(lowpass=100.0 if snr > 0 else 0.0)
    gc.collect()
    gc.disable()
    gc.set_debug(gc.DEBUG_SAVEALL)  # what a collection finds unreachable stays in gc.garbage
    try:
        est = identify_calibrated(rec, sc.vehicle, sc.bridge, options=opts)
        assert np.isfinite(est.damping)
        del est
        gc.collect()
        ours = sorted({type(o).__qualname__ for o in gc.garbage if type(o).__module__.startswith("vbi_core")})
    finally:
        gc.set_debug(0)
        gc.garbage.clear()
        gc.enable()
    assert ours == [], f"objects freed only by the cyclic collector: {ours}"

"""The calibrated chain's fast paths give the same numbers, bit for bit, as the general ones
(issue 25, item 6: the slow crossings' CPU time cut without changing a result).

The bridge-position search resamples the vehicle-derived signals for every trial offset; with
the paper's linear correction (steady speed, no free vibration) only the bridge section is
resampled, not the whole record; the 4-point interpolation's value is computed without its
derivative, from slices where the indices are consecutive; the drift basis and the record's
times are computed once.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy

from vbi_core import AxleRecord, Bridge, RoadSpec, Scenario, simulate_crossing
from vbi_core.identification import IdentificationOptions
from vbi_core.identification.calibration.projection import cubic_at, cubic_value, drift_basis
from vbi_core.identification.calibration.shifted import ShiftedCrossing
from vbi_core.identification.inversion import ProfileInversion
from vbi_core.identification.response import BridgeResponse, wheel_loads


def _shifted(acceleration: float) -> ShiftedCrossing:
    bridge = Bridge(span=13.0, second_moment=0.3, mass_per_length=21000.0, damping_ratio=0.021)
    sc = Scenario(
        bridge=bridge,
        road=RoadSpec(road_class="B", seed=41),
        speed=17.0,
        acceleration=acceleration,
        approach=20.0,
        sampling_rate=2048.0,
        snr=30.0,
        noise_seed=41,
    )
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=15.0, run_out=3.5)
    opts = IdentificationOptions(lowpass=0.0)
    inv = ProfileInversion(rec, sc.vehicle, bridge.span, None, opts)
    return ShiftedCrossing(inv, BridgeResponse(inv, bridge, opts), 3.0)


def _reference_difference(sc: ShiftedCrossing, xi: float, delta: float) -> np.ndarray:
    """``ShiftedCrossing.difference`` as it was computed before (issue 25): the whole record
    resampled with :func:`cubic_at`, ``ProfileInversion.linear_correction``, ``wheel_loads`` and
    ``RError.compared`` on every sample."""
    inv, n = sc.inv, sc.k.size
    idx = np.clip(sc.k - delta / sc.dxdk, 1.0, n - 3.0 - 1e-9)
    sig = cubic_at(sc.signals, idx)[0]
    mf, wsh = wheel_loads(sig[sc.lo : sc.hi, 2:] * sc.on, sc.phi_dyn, sc.g)
    wc = inv.linear_correction(sig[:, :2])
    dv = wc[sc.front, 0] - cubic_at(wc[:, 1], sc.s_rear)[0]
    static = sc.base.compared(wsh, sc.lo)
    num, den = sc.response.wilson.sdof_filters(sc.om, xi * sc.unit_xi)
    q = np.stack([scipy.signal.lfilter(num[j, 0], den[j], mf[j]) for j in range(sc.om.size)])
    return np.asarray(dv - (sc.base.bridge_term(q) + static))


@pytest.mark.parametrize("acceleration", [0.0, 0.4])
def test_the_shifted_mismatch_equals_the_whole_record_computation_bit_for_bit(acceleration: float) -> None:
    shifted = _shifted(acceleration)
    # steady speed: the paper's correction, the bridge section alone; else the whole record
    assert (shifted._window is None) == (acceleration != 0.0)
    lo, hi = shifted.limits
    for delta in (lo, -1.234567, -0.01, 0.0, 0.3217, 2.5, hi):
        for xi in (0.004, 0.0213, 0.09):
            assert np.array_equal(shifted.difference(xi, delta), _reference_difference(shifted, xi, delta))


def test_the_modal_histories_cut_short_are_the_first_samples_of_the_whole() -> None:
    response = _shifted(0.0).response
    xis = np.array([0.007, 0.03])
    whole = response.modal_histories(xis)
    assert np.array_equal(response.modal_histories(xis, 1234), whole[..., :1234])


@pytest.mark.parametrize("columns", [0, 4])
@pytest.mark.parametrize("consecutive", [True, False])
def test_the_interpolated_value_alone_equals_cubic_at_s_bit_for_bit(columns: int, consecutive: bool) -> None:
    rng = np.random.default_rng(3)
    y = rng.standard_normal((500, columns) if columns else 500)
    # a constant shift (consecutive indices), or any
    s = np.arange(20, 420, dtype=float) - 7.318 if consecutive else np.sort(rng.uniform(1.0, 496.0, 300))
    value, _ = cubic_at(y, s)
    assert np.array_equal(cubic_value(y, s), value)
    # the samples from 10 on only, the indices still of the whole array
    assert np.array_equal(cubic_value(y[10:], s[s >= 11.0], 10), value[s >= 11.0])


def test_the_drift_basis_kept_is_the_one_computed_and_read_only() -> None:
    t = np.arange(3000) / 1024.0 + 0.37
    first = drift_basis(t, 2.0)
    again = drift_basis(t.copy(), 2.0)
    assert again is first
    assert not first.flags.writeable
    other = drift_basis(t, 1.0)
    assert other.shape[1] < first.shape[1]
    np.testing.assert_allclose(first.T @ first, np.eye(first.shape[1]), atol=1e-12)


def test_the_record_s_times_are_computed_once_and_read_only() -> None:
    rec = AxleRecord(np.zeros((100, 2)), np.linspace(-5.0, 5.0, 100), 50.0, 1.8e9)
    t = rec.elapsed
    assert rec.elapsed is t
    assert not t.flags.writeable
    assert np.array_equal(t, np.arange(100) / 50.0)

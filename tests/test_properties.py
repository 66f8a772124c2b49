"""Property-based tests (hypothesis): decoding and the identification's entry points never fail
other than with the package's own errors, and encoding round-trips exactly."""

from __future__ import annotations

import contextlib
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from vbi_core import AxleRecord, Bridge, ConfigError, DataError, HalfCar, identify_damping
from vbi_core.io.messages import (
    decode_imu,
    decode_imu_lenient,
    decode_odometry,
    decode_odometry_lenient,
    encode_imu,
    encode_odometry,
)
from vbi_core.pipeline.config import PipelineConfig

SETTINGS = settings(
    max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
stamps_ns = st.integers(min_value=0, max_value=2**31 * 1_000_000_000 - 1)
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@SETTINGS
@given(st.lists(st.binary(max_size=400), max_size=8))
def test_decoding_arbitrary_bytes_raises_only_data_error(messages: list[bytes]) -> None:
    try:
        s, a = decode_imu(messages)
    except DataError:
        pass
    else:
        assert s.shape == (len(messages),)
        assert a.shape == (len(messages), 3)
    with contextlib.suppress(DataError):
        decode_odometry(messages)


@SETTINGS
@given(st.lists(st.binary(max_size=400), max_size=8))
def test_lenient_decoding_never_raises_and_counts_what_it_skips(messages: list[bytes]) -> None:
    s, a, bad = decode_imu_lenient(messages)
    assert s.size + bad == len(messages)
    assert a.shape == (s.size, 3)
    s2, x, v, bad2 = decode_odometry_lenient(messages)
    assert s2.size + bad2 == len(messages)
    assert np.all(np.isfinite(x))
    assert np.all(np.isfinite(v))


@SETTINGS
@given(
    st.lists(st.tuples(stamps_ns, st.floats(width=64)), min_size=1, max_size=20),
    st.sampled_from(["axle_front", "axle_rear", "", "a" * 13]),
)
def test_imu_encoding_round_trips_every_stamp_and_value(samples: list[tuple[int, float]], frame: str) -> None:
    stamps = np.array([t for t, _ in samples], dtype=np.int64)
    values = np.array([v for _, v in samples])
    msgs = encode_imu(stamps, values, frame)
    s, a, bad = decode_imu_lenient(msgs)
    assert bad == 0
    np.testing.assert_array_equal(s, stamps)
    np.testing.assert_array_equal(a[:, 2], values)  # NaN and inf included, bit for bit
    if np.all(np.isfinite(values)):
        np.testing.assert_array_equal(decode_imu(msgs)[1][:, 2], values)
    else:
        with pytest.raises(DataError, match="non-finite"):
            decode_imu(msgs)


@SETTINGS
@given(stamps_ns, finite, finite)
def test_odometry_round_trips(stamp: int, x: float, v: float) -> None:
    s, xs, vs = decode_odometry([encode_odometry(stamp, x, v)])
    assert (int(s[0]), float(xs[0]), float(vs[0])) == (stamp, x, v)


_KEYS: dict[str, Any] = {
    "speed": st.one_of(st.floats(width=64), st.text(max_size=5), st.integers()),
    "approach": st.one_of(st.floats(width=64), st.none()),
    "bridge.preset": st.one_of(st.sampled_from(["15m", "25m", "35m"]), st.text(max_size=4)),
    "bridge.damping_ratio": st.floats(width=64),
    "bridge.n_elements": st.one_of(st.integers(min_value=-5, max_value=5000), st.floats(width=64)),
    "road.road_class": st.one_of(st.sampled_from(list("ABCH")), st.text(max_size=2)),
    "sampling_rate": st.floats(width=64),
    "crossings": st.one_of(st.integers(min_value=-3, max_value=10**6), st.booleans()),
    "real_time_factor": st.floats(width=64),
    "storage": st.text(max_size=8),
    "namespace": st.text(max_size=8),
}


@SETTINGS
@given(st.fixed_dictionaries({}, optional=_KEYS))
def test_any_parameter_values_give_a_valid_config_or_a_config_error(params: dict[str, Any]) -> None:
    message = ""
    try:
        cfg = PipelineConfig.from_file(None, params)
    except ConfigError as err:
        message = str(err)
    if message:
        assert any(k.split(".")[-1] in message for k in params) or "parameter" in message
    else:
        assert 0.0 < cfg.scenario.bridge.damping_ratio < 1.0
        assert cfg.scenario.speed > 0.0
        assert cfg.crossings >= 1


@settings(max_examples=200, deadline=None, derandomize=True)
@given(
    n=st.integers(min_value=0, max_value=60),
    cols=st.integers(min_value=1, max_value=3),
    fs=st.floats(width=64),
    poison=st.sampled_from([None, np.nan, np.inf, -np.inf]),
    data=st.data(),
)
def test_identification_entry_rejects_malformed_records_with_its_own_errors(
    n: int, cols: int, fs: float, poison: float | None, data: st.DataObject
) -> None:
    acc = data.draw(hnp.arrays(np.float64, (n, cols), elements=st.floats(-50, 50, width=64)))
    pos = np.linspace(-30.0, 40.0, n)
    if poison is not None and n:
        acc.flat[data.draw(st.integers(0, acc.size - 1))] = poison
    message = "no error"
    try:
        rec = AxleRecord(acceleration=acc, position=pos, sampling_rate=fs)
        identify_damping(rec, HalfCar.paper(), Bridge.preset("15m"))
    except (DataError, ConfigError) as err:
        message = str(err)
    assert message  # an error always says what is wrong

"""Property-based tests (hypothesis): decoding and the identification's entry points never fail
other than with the package's own errors, and encoding round-trips exactly."""

from __future__ import annotations

import contextlib
from functools import cache
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from vbi_core import AxleRecord, Bridge, ConfigError, DataError, HalfCar, identify_damping, simulate_crossing
from vbi_core.io.drive import drive_messages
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


def _or_string(numbers: Any) -> Any:
    """A number, or the same number as a string (YAML ``"0.03"``)."""
    return st.one_of(numbers, numbers.map(str))


_KEYS: dict[str, Any] = {
    "speed": st.one_of(st.floats(width=64), st.text(max_size=5), st.integers(), st.floats(1, 50).map(str)),
    "snr": _or_string(st.floats(0, 100)),
    "lowpass": _or_string(st.floats(0, 200)),
    "vehicle.k1": _or_string(st.floats(1e5, 1e7)),
    "run_out": _or_string(st.floats(0, 10)),
    "approach": st.one_of(st.floats(width=64), st.none()),
    "bridge.preset": st.one_of(st.sampled_from(["15m", "25m", "35m"]), st.text(max_size=4)),
    "bridge.damping_ratio": _or_string(st.floats(width=64)),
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
    numeric = ("speed", "snr", "lowpass", "vehicle.k1", "run_out", "bridge.damping_ratio")
    if any(isinstance(params.get(k), str) for k in numeric):
        assert message, "a number given as a string must be rejected"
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

    # ≤ 60 samples can never be a whole crossing: always an error of the package, saying what
    def identify() -> None:
        rec = AxleRecord(acceleration=acc, position=pos, sampling_rate=fs)
        identify_damping(rec, HalfCar.paper(), Bridge.preset("15m"))

    with pytest.raises((DataError, ConfigError), match=r"\w"):
        identify()


@cache
def _drive() -> tuple[PipelineConfig, Any, Any, Any, Any, Any]:
    cfg = PipelineConfig.from_file(None, {"approach": 15.0, "bridge.preset": "25m", "speed": 25.0})
    d = drive_messages(simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start)
    sf, af = decode_imu(d.front)
    _, ar = decode_imu(d.rear)
    st_, x, v = decode_odometry(d.odom)
    return cfg, sf, af, ar, (st_, x), v


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    x_jitter=st.floats(0.0, 0.3),
    t_jitter_ms=st.floats(0.0, 8.0),
    seed=st.integers(0, 2**16),
    batch=st.sampled_from([410, 4096, 100_000]),
)
def test_odometry_with_jitter_gives_one_crossing_complete_or_rejected_for_its_odometry(
    x_jitter: float, t_jitter_ms: float, seed: int, batch: int
) -> None:
    """Jittered odometry positions and stamps never make the assembler raise; the crossing is
    complete while both still increase (steps of 0.25 m and 10 ms), else rejected naming the
    odometry."""
    cfg, sf, af, ar, (ot, ox), ov = _drive()
    rng = np.random.default_rng(seed)
    x = ox + rng.uniform(-x_jitter, x_jitter, ox.size)
    t = ot + np.round(rng.uniform(-1, 1, ot.size) * t_jitter_ms * 1e6).astype(np.int64)
    asm = cfg.assembler()
    out = []
    for a in range(0, sf.size, batch):
        asm.add_imu(0, sf[a : a + batch], af[a : a + batch])
        asm.add_imu(1, sf[a : a + batch], ar[a : a + batch])
        sel = (ot >= sf[a]) & (ot < sf[min(a + batch, sf.size - 1)])
        asm.add_odometry(t[sel], x[sel], ov[sel])
        out += asm.poll()
    out += asm.finish()
    assert len(out) == 1
    (c,) = out
    monotone = np.all(np.diff(x) > 0) and np.all(np.diff(t) > 0)
    if monotone:
        assert c.complete, c.problems
    elif not c.complete:
        assert any("odometry" in p for p in c.problems), c.problems

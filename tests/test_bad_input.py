"""The bad-input corpus (tests/corpus): every case gets a clear error or a rejection with its reason.

Configuration files live in ``tests/corpus/configs`` (first line ``# expect: <text of the error>``);
bad bags are built by ``tests/corpus/bags.py`` from a good drive, followed by an intact drive that
must still be identified.
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from corpus.bags import BAD_DRIVES, ODD_DRIVES, corpus_bag, odd_bag, shifted, write_bag

from vbi_core import ConfigError, DataError
from vbi_core.cli import main as vbi
from vbi_core.io.bag_writer import BagRecorder
from vbi_core.io.drive import DriveMessages
from vbi_core.io.messages import TOPICS, decode_imu, decode_odometry
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_bag

CONFIGS = sorted((Path(__file__).parent / "corpus" / "configs").glob("*.yaml"))


def _expected(path: Path) -> str:
    first = path.read_bytes().decode("utf-8", "replace").splitlines()[0]
    assert first.startswith("# expect: "), f"{path.name} must start with '# expect: <text>'"
    return first.removeprefix("# expect: ")


@pytest.fixture(scope="module")
def good_bag(tmp_path_factory: pytest.TempPathFactory, cfg: PipelineConfig, drive: DriveMessages) -> Path:
    return write_bag(tmp_path_factory.mktemp("good") / "bag", [drive], cfg)


def test_the_config_corpus_is_not_empty() -> None:
    assert len(CONFIGS) >= 15


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_bad_configuration_file_is_a_clear_error(path: Path) -> None:
    with pytest.raises(ConfigError) as err:
        PipelineConfig.from_file(path)
    assert _expected(path) in str(err.value)
    assert not Path("/tmp/vbi_pwned").exists()  # the python tag was not executed


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_cli_exits_2_naming_the_bad_configuration(path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert vbi(["simulate", "--config", str(path), "--out", "/dev/null"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vbi simulate: error: ")
    assert _expected(path) in err


def _list_config(path: Path, n: int) -> Path:
    """A parameter file whose ``speed`` is a list of ``n`` numbers (7 bytes each)."""
    with path.open("w") as f:
        f.write("/**:\n  ros__parameters:\n    speed: [")
        f.write("0.125, " * (n - 1) + "0.125]\n")
    return path


def test_a_huge_config_file_is_rejected_by_its_size_before_it_is_parsed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """14 MB, a two-million-element list: once composed node by node for 73 s and 1.6 GB before
    the alias-bomb bound rejected it."""
    path = _list_config(tmp_path / "huge.yaml", 2_000_000)
    size = path.stat().st_size
    assert size > 14_000_000
    with pytest.raises(ConfigError) as err:
        PipelineConfig.from_file(path)
    assert f"config file {str(path)!r} is too large: {size} bytes, more than the 1048576 bytes" in str(
        err.value
    )
    assert vbi(["simulate", "--config", str(path), "--out", "/dev/null"]) == 2
    assert "is too large" in capsys.readouterr().err


def test_a_config_file_of_more_nodes_than_the_bound_is_rejected_while_it_is_composed(tmp_path: Path) -> None:
    """30000 list items in 210 kB, under the size bound and without an alias: rejected by the node
    bound as it is composed (once composed whole, 1.7 s, and then rejected for the list)."""
    path = _list_config(tmp_path / "long.yaml", 30_000)
    assert path.stat().st_size < 1_048_576
    with pytest.raises(ConfigError) as err:
        PipelineConfig.from_file(path)
    assert f"config file {str(path)!r} is too large: more than 10000 YAML nodes" in str(err.value)


@pytest.mark.parametrize("case", sorted(BAD_DRIVES))
def test_damaged_crossing_is_rejected_with_its_reason_and_the_next_is_identified(
    case: str, tmp_path: Path, cfg: PipelineConfig, drive: DriveMessages
) -> None:
    bag = corpus_bag(tmp_path / case, case, drive, cfg)
    results = identify_bag(bag, cfg)
    assert len(results) == 2, [c.problems for c, _ in results]
    (bad, bad_est), (good, good_est) = results
    assert bad_est.status == "rejected"  # the rejection itself, then its reason
    assert not bad.complete
    assert np.isnan(bad_est.damping)
    reason = "; ".join(bad.problems)
    assert BAD_DRIVES[case][1] in reason
    assert BAD_DRIVES[case][1] in bad_est.reason
    assert good.complete
    assert good_est.status == "ok"
    assert good_est.damping_refined == pytest.approx(0.03, abs=3e-4)


@pytest.mark.parametrize("case", sorted(ODD_DRIVES))
def test_odd_but_valid_data_are_identified(
    case: str, tmp_path: Path, cfg: PipelineConfig, drive: DriveMessages
) -> None:
    """Issue 14: an inverted sensor (both, or the front alone: issue 22), data in g, a frame id
    changing length, a second publisher in the approach, a clock restart, a stop before the
    bridge, centimetre odometry noise: every crossing is identified, and what was corrected is
    said in the reason."""
    bag, n = odd_bag(tmp_path / case, case, drive, cfg)
    results = identify_bag(bag, cfg)
    assert [e.status for _, e in results] == ["ok"] * n, [c.problems for c, _ in results]
    # centimetre odometry noise on this 15 m approach: 8 noise seeds scatter by 1.4 % rms (1.6 %
    # when the record kept 0.9 m after the bridge instead of 3.5 m); seed 3 is 1.3 % off
    tol = 6e-4 if case == "centimetre_odometry_noise" else 3e-4
    for _, est in results:
        assert est.damping_refined == pytest.approx(0.03, abs=tol)
    assert ODD_DRIVES[case][1] in results[0][1].reason
    if not ODD_DRIVES[case][1]:
        assert results[0][1].reason == ""


def _truncated(tmp_path: Path, drive: DriveMessages, storage: str) -> tuple[Path, PipelineConfig]:
    cfg = PipelineConfig.from_file(
        None, {"approach": 15.0, "bridge.preset": "25m", "speed": 25.0, "storage": storage}
    )
    bag = write_bag(tmp_path / "bag", [drive, shifted(drive, 10**10)], cfg)
    (f,) = [p for p in bag.iterdir() if p.suffix in (".mcap", ".db3")]
    data = f.read_bytes()
    f.write_bytes(data[: int(0.75 * len(data))])
    return bag, cfg


def test_truncated_mcap_bag_is_read_up_to_the_damage(tmp_path: Path, drive: DriveMessages) -> None:
    bag, cfg = _truncated(tmp_path, drive, "mcap")
    intact = identify_bag(write_bag(tmp_path / "intact", [drive], cfg), cfg)
    results = identify_bag(bag, cfg)
    assert [e.status for _, e in results] == ["ok", "rejected", "rejected"]
    assert results[0][1].damping_refined == intact[0][1].damping_refined  # the same data, bit for bit
    assert "the pass ended before the rear axle left the bridge" in results[1][1].reason
    assert "was not closed (its recorder was killed?)" in results[2][1].reason


def test_truncated_sqlite3_bag_is_a_clear_error(tmp_path: Path, drive: DriveMessages) -> None:
    bag, cfg = _truncated(tmp_path, drive, "sqlite3")
    with pytest.raises(DataError, match=r"cannot open bag .* \(the file is truncated or corrupt"):
        identify_bag(bag, cfg)


def test_corrupt_bag_is_a_clear_error(tmp_path: Path, good_bag: Path, cfg: PipelineConfig) -> None:
    bag = tmp_path / "bag"
    shutil.copytree(good_bag, bag)
    (mcap,) = bag.glob("*.mcap")
    rng = np.random.default_rng(7)
    mcap.write_bytes(rng.integers(0, 256, 50_000, dtype=np.uint8).tobytes())
    with pytest.raises(DataError, match=r"cannot open bag|truncated or corrupt"):
        identify_bag(bag, cfg)


def test_bag_without_metadata_or_not_a_bag_is_a_clear_error(tmp_path: Path, cfg: PipelineConfig) -> None:
    (tmp_path / "nothing").mkdir()
    with pytest.raises(DataError, match="cannot open bag"):
        identify_bag(tmp_path / "nothing", cfg)
    with pytest.raises(DataError, match="cannot open bag"):
        identify_bag(tmp_path / "does-not-exist", cfg)


def test_empty_bag_has_no_crossings_and_the_cli_says_why(
    tmp_path: Path, cfg: PipelineConfig, capsys: pytest.CaptureFixture[str]
) -> None:
    rec = BagRecorder(tmp_path / "empty")
    for name in ("axle_front/imu", "axle_rear/imu", "odom"):
        rec.add_topic(cfg.topic(name), TOPICS[name])
    rec.close()
    assert identify_bag(tmp_path / "empty", cfg) == []
    assert vbi(["identify", str(tmp_path / "empty")]) == 0
    assert "no crossing found: the odometry never passed the bridge entrance at x = 100 m" in (
        capsys.readouterr().out
    )


def test_bag_missing_a_topic_names_it(tmp_path: Path, cfg: PipelineConfig, drive: DriveMessages) -> None:
    rec = BagRecorder(tmp_path / "no_odom")
    for name in ("axle_front/imu", "axle_rear/imu"):
        rec.add_topic(cfg.topic(name), TOPICS[name])
    for i in range(100):
        rec.write(cfg.topic("axle_front/imu"), int(drive.stamps_ns[i]), drive.front[i])
    rec.close()
    with pytest.raises(DataError, match=r"has no topic /vbi/odom \(nav_msgs/msg/Odometry\)"):
        identify_bag(tmp_path / "no_odom", cfg)


def test_wrong_message_type_on_a_topic_is_named(tmp_path: Path, cfg: PipelineConfig) -> None:
    rec = BagRecorder(tmp_path / "wrong")
    rec.add_topic(cfg.topic("axle_front/imu"), TOPICS["axle_front/imu"])
    rec.add_topic(cfg.topic("axle_rear/imu"), TOPICS["axle_rear/imu"])
    rec.add_topic(cfg.topic("odom"), "std_msgs/msg/Float64")
    rec.close()
    with pytest.raises(
        DataError, match=r"topic /vbi/odom holds std_msgs/msg/Float64, expected nav_msgs/msg/Odometry"
    ):
        identify_bag(tmp_path / "wrong", cfg)


#: Imu topics whose MCAP schema carries another definition under the name sensor_msgs/msg/Imu:
#: (definition, what the error must say).
OTHER_IMU_DEFINITIONS = {
    "lacking-a-field": (
        "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
        "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
        "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n",
        "no field orientation_covariance (float64[9])",
    ),
    "another-message": (  # geometry_msgs/Vector3Stamped's fields
        "std_msgs/Header header\ngeometry_msgs/Vector3 vector\n",
        "sensor_msgs/msg/Imu has the fields std_msgs/msg/Header header, geometry_msgs/msg/Vector3 vector;"
        " expected std_msgs/msg/Header header, geometry_msgs/msg/Quaternion orientation, float64[9]",
    ),
}


@pytest.mark.parametrize("both", [False, True], ids=["front-only", "both-axles"])
@pytest.mark.parametrize("case", sorted(OTHER_IMU_DEFINITIONS))
def test_an_imu_topic_carrying_another_message_definition_is_named(
    case: str, both: bool, tmp_path: Path, cfg: PipelineConfig, drive: DriveMessages
) -> None:
    """Once rejected only as 'no front-axle samples in the crossing' (its messages undecodable).
    Front only: two definitions of one type name, which rosbags' AnyReader refuses to open (the
    MCAP is read record by record); both axles: AnyReader opens it."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from vbi_core.io.messages import IMU_TYPE, typestore

    definition, message = OTHER_IMU_DEFINITIONS[case]
    ours = typestore()
    other = get_typestore(Stores.EMPTY)
    other.register({k: v for k, v in ours.fielddefs.items() if k != IMU_TYPE})
    other.register(get_types_from_msg(definition, IMU_TYPE))
    msgdef, _ = other.generate_msgdef(IMU_TYPE, ros_version=2)
    names = [name for name, _ in other.fielddefs[IMU_TYPE][1]]

    def rewritten(raw: bytes) -> bytes:
        m: Any = ours.deserialize_cdr(raw, IMU_TYPE)
        fields: dict[str, Any] = {n: getattr(m, n, m.linear_acceleration) for n in names}
        return bytes(other.serialize_cdr(other.types[IMU_TYPE](**fields), IMU_TYPE))

    bag = tmp_path / "bag"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        front = w.add_connection(
            cfg.topic("axle_front/imu"), IMU_TYPE, msgdef=msgdef, rihs01=other.hash_rihs01(IMU_TYPE)
        )
        rear = (
            w.add_connection(
                cfg.topic("axle_rear/imu"), IMU_TYPE, msgdef=msgdef, rihs01=other.hash_rihs01(IMU_TYPE)
            )
            if both
            else w.add_connection(cfg.topic("axle_rear/imu"), IMU_TYPE, typestore=ours)
        )
        odom = w.add_connection(cfg.topic("odom"), TOPICS["odom"], typestore=ours)
        j = 0
        for i in range(drive.stamps_ns.size):
            s = int(drive.stamps_ns[i])
            w.write(front, s, rewritten(drive.front[i]))
            w.write(rear, s, rewritten(drive.rear[i]) if both else drive.rear[i])
            if j < drive.odom_index.size and drive.odom_index[j] == i:
                w.write(odom, s, drive.odom[j])
                j += 1
    with pytest.raises(DataError) as err:
        identify_bag(bag, cfg)
    assert (
        f"bag {str(bag)!r}: topic /vbi/axle_front/imu carries a sensor_msgs/msg/Imu definition other than"
        " ROS 2's" in str(err.value)
    )
    assert message in str(err.value)


def test_imu_without_odometry_is_buffered_for_ten_seconds_only(
    cfg: PipelineConfig, drive: DriveMessages
) -> None:
    asm = cfg.assembler()
    sf, af = decode_imu(drive.front)
    for k in range(20):  # 20 × 2.4 s of Imu, no odometry at all
        asm.add_imu(0, sf + k * 3_000_000_000, af)
        asm.add_imu(1, sf + k * 3_000_000_000, af)
        assert asm.poll() == []
    assert asm.held() <= 2 * 10.0 * cfg.scenario.sampling_rate + 2
    assert asm.discarded > 0


def test_fifty_crossings_keep_the_assembler_buffers_bounded(
    cfg: PipelineConfig, drive: DriveMessages
) -> None:
    asm = cfg.assembler()
    sf, af = decode_imu(drive.front)
    st, x, v = decode_odometry(drive.odom)
    period = int(sf[-1] - sf[0]) + 500_000_000
    peak = 0
    n_ok = 0
    for k in range(50):
        off = k * period
        for a in range(0, sf.size, 4096):
            asm.add_imu(0, sf[a : a + 4096] + off, af[a : a + 4096])
            asm.add_imu(1, sf[a : a + 4096] + off, af[a : a + 4096])
            sel = (st >= sf[a]) & (st <= sf[min(a + 4095, sf.size - 1)])
            asm.add_odometry(st[sel] + off, x[sel], v[sel])
            n_ok += sum(c.complete for c in asm.poll())
            peak = max(peak, asm.held() // 2)
    n_ok += sum(c.complete for c in asm.finish())
    assert n_ok == 50
    # never more than about one crossing's samples held, whatever the number of crossings
    assert peak <= 1.2 * sf.size


@pytest.mark.parametrize(("rate", "sigma"), [(1000.0, 0.005), (200.0, 0.005)])
def test_millimetres_of_odometry_noise_are_noise_at_any_odometry_rate(
    rate: float, sigma: float, tmp_path: Path, cfg: PipelineConfig
) -> None:
    """A hostile tester's bags (issue 22): N(0, 5 mm) odometry at 1 kHz went backwards at 22 of
    1807 steps and was rejected as noisy, the same noise at 200 Hz (whose steps are five times
    longer) was identified. Both are now smoothed, the backward steps said in the reason."""
    from vbi_core import simulate_crossing
    from vbi_core.io.drive import drive_messages
    from vbi_core.io.messages import encode_odometry

    d = drive_messages(simulate_crossing(cfg.scenario), bridge_start=cfg.bridge_start, odom_rate=rate)
    st, x, v = decode_odometry(d.odom)
    x = x + np.random.default_rng(11).normal(0.0, sigma, x.size)
    odom = [encode_odometry(int(t), float(xx), float(vv)) for t, xx, vv in zip(st, x, v, strict=True)]
    bag = write_bag(tmp_path / "bag", [dataclasses.replace(d, odom=odom)], cfg)
    ((crossing, est),) = identify_bag(bag, cfg)
    assert crossing.complete, crossing.problems
    assert est.status == "ok", est.reason
    assert est.damping_refined == pytest.approx(0.03, abs=6e-4)
    backwards = bool(np.any(np.diff(x) < 0))
    assert backwards is (rate == 1000.0)  # 5 mm against 5 mm steps at 18 m/s; 25 mm steps at 200 Hz
    assert ("odometry x is noisy (σ ≈" in est.reason) is backwards

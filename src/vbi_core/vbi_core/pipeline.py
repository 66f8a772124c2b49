"""The pipeline's shared configuration and its ROS-free steps: crossings → estimates, bags.

The nodes, ``vbi identify BAG`` and the tests use these same functions, so a live estimate and
the offline estimate of the same data are computed by the same code.

Road frame of the pipeline: odometry ``x`` is the front axle's distance from the start of the
drive, so the bridge entrance support is at ``x = approach``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer

from ._validate import in_closed_interval, non_negative, one_of, positive_int
from .assembler import AssembledCrossing, CrossingAssembler
from .errors import ConfigError, DataError, VbiError
from .identify import DampingEstimate, IdentificationOptions, identify_damping
from .mcap_salvage import MAGIC as MCAP_MAGIC
from .mcap_salvage import McapSalvage
from .messages import (
    ESTIMATE_TYPE,
    IMU_TYPE,
    ODOM_TYPE,
    TOPICS,
    decode_imu_lenient,
    decode_odometry_lenient,
    encode_imu,
    encode_odometry,
    typestore,
)
from .scenario import PIPELINE_KEYS, Scenario, default_config_path, load_parameters

__all__ = [
    "ESTIMATE_TYPE",
    "BagRecorder",
    "DriveMessages",
    "PipelineConfig",
    "drive_messages",
    "identify_bag",
    "identify_crossing",
    "pipeline_topics",
    "read_bag_crossings",
    "rejected",
    "write_drive_bag",
]


@dataclass(frozen=True)
class PipelineConfig:
    """Everything the nodes share: the scenario (models and simulated drive) and pipeline options.

    Parameters
    ----------
    scenario : Scenario
    namespace : str
        Topic namespace (``/vbi``).
    pre_roll : float
        Seconds of data analysed before the front axle enters [s].
    lowpass : float
        Low-pass of the accelerations before identification [Hz]; 0 disables it.
    crossings : int
        Crossings the simulator drives.
    real_time_factor : float
        Simulator pace: 1 = real time, 2 = twice as fast, 0 = as fast as possible.
    storage : {"mcap", "sqlite3"}
        Bag storage plugin.
    seed_step : int
        Road and noise seeds advance by this much per crossing.
    """

    scenario: Scenario = field(default_factory=Scenario)
    namespace: str = "/vbi"
    pre_roll: float = 0.25
    lowpass: float = 100.0
    crossings: int = 1
    real_time_factor: float = 1.0
    storage: str = "mcap"
    seed_step: int = 1

    def __post_init__(self) -> None:
        if not self.namespace.startswith("/"):
            raise ConfigError(f"namespace must start with '/' (got {self.namespace!r})")
        in_closed_interval("pre_roll", self.pre_roll, 0.05, 5.0)
        non_negative("lowpass", self.lowpass)
        positive_int("crossings", self.crossings, maximum=100000)
        in_closed_interval("real_time_factor", self.real_time_factor, 0.0, 1000.0)
        one_of("storage", self.storage, ("mcap", "sqlite3"))
        positive_int("seed_step", self.seed_step, minimum=0)

    @property
    def bridge_start(self) -> float:
        """Road distance of the entrance support in the odometry frame [m]."""
        return self.scenario.approach

    def topic(self, name: str) -> str:
        """Full topic name, e.g. ``/vbi/axle_front/imu``."""
        return f"{self.namespace.rstrip('/')}/{name}"

    def scenario_for(self, crossing: int) -> Scenario:
        """The drive of crossing number ``crossing`` (seeds advanced by ``seed_step``)."""
        sc = self.scenario
        step = crossing * self.seed_step
        road = dataclasses.replace(sc.road, seed=sc.road.seed + step)
        return sc.replace(road=road, noise_seed=sc.noise_seed + step)

    def identification_options(self) -> IdentificationOptions:
        return IdentificationOptions(lowpass=self.lowpass, gravity=self.scenario.gravity)

    def assembler(self) -> CrossingAssembler:
        sc = self.scenario
        return CrossingAssembler(
            bridge_start=self.bridge_start,
            span=sc.bridge.span,
            wheelbase=sc.vehicle.wheelbase,
            sampling_rate=sc.sampling_rate,
            gravity=sc.gravity,
            pre_roll=self.pre_roll,
        )

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> PipelineConfig:
        """From flat (dotted) parameters: pipeline keys plus any :class:`Scenario` key."""
        flat = dict(params)
        own = {k: flat.pop(k) for k in PIPELINE_KEYS if k in flat}
        try:
            return cls(scenario=Scenario.from_dict(flat), **own)
        except TypeError as err:
            raise ConfigError(str(err)) from err

    @classmethod
    def from_file(cls, path: str | Path | None, overrides: Mapping[str, Any] | None = None) -> PipelineConfig:
        """From a ROS 2 parameter file (``None``: the built-in default), then ``overrides``."""
        params = load_parameters(default_config_path())
        if path is not None:
            params.update(load_parameters(path))
        params.update(overrides or {})
        return cls.from_params(params)


def rejected(reason: str, crossing: AssembledCrossing | None = None) -> DampingEstimate:
    """An estimate with status ``rejected`` (NaN damping) carrying ``reason``."""
    nan = math.nan
    t0 = crossing.start_ns * 1e-9 if crossing else nan
    t1 = crossing.end_ns * 1e-9 if crossing else nan
    empty = np.empty(0)
    return DampingEstimate(nan, nan, empty, empty, nan, nan, nan, "rejected", reason, nan, t0, t1)


def identify_crossing(crossing: AssembledCrossing, cfg: PipelineConfig) -> DampingEstimate:
    """Identify one assembled crossing; incomplete or unusable data give a ``rejected`` estimate."""
    if not crossing.complete or crossing.record is None:
        return rejected("; ".join(crossing.problems) or "no data", crossing)
    sc = cfg.scenario
    try:
        return identify_damping(crossing.record, sc.vehicle, sc.bridge, options=cfg.identification_options())
    except VbiError as err:
        return rejected(str(err), crossing)


def read_bag_crossings(path: str | Path, cfg: PipelineConfig) -> Iterator[AssembledCrossing]:
    """Crossings in a bag, in order, cut by the same :class:`CrossingAssembler` as the live node.

    An MCAP bag that was never closed (its recorder killed) is read up to the damage with
    :class:`~vbi_core.mcap_salvage.McapSalvage`; a last, rejected entry says so.
    """
    wanted = {
        cfg.topic("axle_front/imu"): IMU_TYPE,
        cfg.topic("axle_rear/imu"): IMU_TYPE,
        cfg.topic("odom"): ODOM_TYPE,
    }
    try:
        reader = AnyReader([Path(path)], default_typestore=typestore())
        reader.open()
    except Exception as err:  # rosbags raises its own error types for corrupt files
        mcaps = sorted(Path(path).glob("*.mcap")) if Path(path).is_dir() else []
        if len(mcaps) == 1 and _starts_with(mcaps[0], MCAP_MAGIC):
            # never closed: no footer, maybe no metadata.yaml; read up to the damage
            yield from _salvaged(path, mcaps[0], wanted, cfg)
            return
        hint = ""
        if "magic" in str(err) or "malformed" in str(err):
            hint = " (the file is truncated or corrupt, e.g. its recorder was killed before closing it)"
        raise DataError(f"cannot open bag {str(path)!r}: {err}{hint}") from err
    try:
        conns = [c for c in reader.connections if c.topic in wanted]
        found = {c.topic: c.msgtype for c in conns}
        for topic, want in wanted.items():
            if topic not in found:
                raise DataError(f"bag {str(path)!r} has no topic {topic} ({want})")
            _check_type(path, topic, found[topic], want)
        source = ((c.topic, bytes(raw)) for c, _, raw in reader.messages(connections=conns))
        yield from _assemble(source, cfg, path, cfg.assembler())
    finally:
        reader.close()


def _starts_with(path: Path, magic: bytes) -> bool:
    with path.open("rb") as fh:
        return fh.read(len(magic)) == magic


def _check_type(path: str | Path, topic: str, got: str, want: str) -> None:
    if got != want:
        raise DataError(f"bag {str(path)!r}: topic {topic} holds {got}, expected {want}")


def _salvaged(
    path: str | Path, mcap: Path, wanted: dict[str, str], cfg: PipelineConfig
) -> Iterator[AssembledCrossing]:
    salvage = McapSalvage(mcap)

    def source() -> Iterator[tuple[str, bytes]]:
        for topic, msgtype, _, data in salvage.messages():
            if topic in wanted:
                _check_type(path, topic, msgtype, wanted[topic])
                yield topic, data

    asm = cfg.assembler()
    yield from _assemble(source(), cfg, path, asm)
    if salvage.truncated:
        yield asm.problem(
            f"bag {str(path)!r} was not closed (its recorder was killed?): "
            f"{salvage.messages_read} messages read up to the damage"
        )


def _assemble(
    source: Iterator[tuple[str, bytes]], cfg: PipelineConfig, path: str | Path, asm: CrossingAssembler
) -> Iterator[AssembledCrossing]:
    """Feed ``(topic, serialised message)`` pairs to ``asm`` in batches."""
    topics = {cfg.topic("axle_front/imu"): 0, cfg.topic("axle_rear/imu"): 1}
    odom_topic = cfg.topic("odom")
    batch: dict[str, list[bytes]] = {t: [] for t in (*topics, odom_topic)}

    def flush() -> Iterator[AssembledCrossing]:
        for topic, axle in topics.items():
            if batch[topic]:
                # malformed messages are skipped: the crossing shows the gap and is rejected
                s, a, _ = decode_imu_lenient(batch[topic])
                asm.add_imu(axle, s, a)
                batch[topic] = []
        if batch[odom_topic]:
            st, x, v, _ = decode_odometry_lenient(batch[odom_topic])
            asm.add_odometry(st, x, v)
            batch[odom_topic] = []
        yield from asm.poll()

    n_read = 0
    try:
        for topic, raw in source:
            batch[topic].append(raw)
            n_read += 1
            if n_read % 8192 == 0:
                yield from flush()
    except Exception as err:  # a truncated or corrupt bag: what was read, then the damage
        if isinstance(err, DataError):
            raise
        yield from flush()
        yield from asm.finish()
        yield asm.problem(f"bag {str(path)!r} is truncated or corrupt after {n_read} messages: {err}")
        return
    yield from flush()
    yield from asm.finish()


def identify_bag(path: str | Path, cfg: PipelineConfig) -> list[tuple[AssembledCrossing, DampingEstimate]]:
    """Identify every crossing of a bag offline (no ROS graph)."""
    return [(c, identify_crossing(c, cfg)) for c in read_bag_crossings(path, cfg)]


class BagRecorder:
    """rosbag2 writer for serialised messages (no re-serialisation), MCAP or sqlite3.

    Parameters
    ----------
    path : path
        Bag directory to create (must not exist).
    storage : {"mcap", "sqlite3"}
    """

    def __init__(self, path: str | Path, *, storage: Literal["mcap", "sqlite3"] | str = "mcap") -> None:
        one_of("storage", storage, ("mcap", "sqlite3"))
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        self.path = Path(path)
        self._writer = Writer(self.path, version=9, storage_plugin=plugin)
        self._writer.open()
        self._conns: dict[str, Any] = {}
        self.counts: dict[str, int] = {}

    def add_topic(self, topic: str, msgtype: str) -> None:
        """Register a topic with its type; the message definition goes into the bag."""
        if topic not in self._conns:
            self._conns[topic] = self._writer.add_connection(topic, msgtype, typestore=typestore())
            self.counts[topic] = 0

    def write(self, topic: str, stamp_ns: int, data: bytes | memoryview) -> None:
        """Append one serialised message received at ``stamp_ns``."""
        self._writer.write(self._conns[topic], int(stamp_ns), data)
        self.counts[topic] += 1

    def close(self) -> None:
        """Finish the bag (metadata.yaml); safe to call twice."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None  # type: ignore[assignment]


def pipeline_topics(cfg: PipelineConfig) -> dict[str, str]:
    """Full topic name → type of every pipeline topic."""
    return {cfg.topic(k): v for k, v in TOPICS.items()}


@dataclass(frozen=True, eq=False)
class DriveMessages:
    """A simulated drive as serialised messages, ready to publish or record.

    Attributes
    ----------
    stamps_ns : (n,) sample times [ns]
    front, rear : n serialised Imu messages each
    odom_index : (m,) sample indices at which odometry (and truth, clock) is published
    odom : m serialised Odometry messages
    midspan : m serialised Vector3Stamped (z = midspan displacement [m], positive up)
    true_damping : float
    """

    stamps_ns: Any
    front: list[bytes]
    rear: list[bytes]
    odom_index: Any
    odom: list[bytes]
    midspan: list[bytes]
    true_damping: float


def drive_messages(
    crossing: Any, cfg: PipelineConfig, *, t0_ns: int = 0, odom_rate: float = 100.0
) -> DriveMessages:
    """Serialise a simulated :class:`~vbi_core.crossing.Crossing` for the topic contract.

    Stamps start at ``t0_ns``; odometry x is the distance from the start of the drive.
    """
    sc = crossing.scenario
    fs = sc.sampling_rate
    stamps = t0_ns + np.round(crossing.time * 1e9).astype(np.int64)
    g = sc.gravity
    var = crossing.noise_sigma**2
    acc = crossing.measured_acceleration
    front = encode_imu(stamps, g + acc[:, 0], "axle_front", variance=float(var[0]))
    rear = encode_imu(stamps, g + acc[:, 1], "axle_rear", variance=float(var[1]))
    step = max(1, round(fs / odom_rate))
    idx = np.arange(0, stamps.size, step)
    if idx[-1] != stamps.size - 1:
        idx = np.r_[idx, stamps.size - 1]
    x_road = crossing.position + cfg.bridge_start
    odom = [encode_odometry(int(stamps[i]), float(x_road[i]), sc.speed) for i in idx]
    ts = typestore()
    t = ts.types
    mids = []
    for i in idx:
        sec, nsec = divmod(int(stamps[i]), 1_000_000_000)
        msg = t["geometry_msgs/msg/Vector3Stamped"](
            header=t["std_msgs/msg/Header"](
                stamp=t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id="bridge"
            ),
            vector=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=float(crossing.midspan_displacement[i])),
        )
        mids.append(bytes(ts.serialize_cdr(msg, "geometry_msgs/msg/Vector3Stamped")))
    return DriveMessages(stamps, front, rear, idx, odom, mids, sc.bridge.damping_ratio)


def write_drive_bag(path: str | Path, drives: list[DriveMessages], cfg: PipelineConfig) -> BagRecorder:
    """Record drives straight into a bag, as the recorder would (for tests and examples)."""
    rec = BagRecorder(path, storage=cfg.storage)
    for name in ("axle_front/imu", "axle_rear/imu", "odom", "truth/midspan_displacement"):
        rec.add_topic(cfg.topic(name), TOPICS[name])
    for d in drives:
        j = 0
        for i in range(d.stamps_ns.size):
            s = int(d.stamps_ns[i])
            rec.write(cfg.topic("axle_front/imu"), s, d.front[i])
            rec.write(cfg.topic("axle_rear/imu"), s, d.rear[i])
            if j < d.odom_index.size and d.odom_index[j] == i:
                rec.write(cfg.topic("odom"), s, d.odom[j])
                rec.write(cfg.topic("truth/midspan_displacement"), s, d.midspan[j])
                j += 1
    rec.close()
    return rec

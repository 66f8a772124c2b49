"""The pipeline parameters of every node, declared from the core's table, and the configuration
they give.

Precedence, always: a value given at start-up (``-p key:=value``, ``--params-file``, a launch
file's ``parameters``, ``parameter_overrides=``) beats the ``config_file``, which beats the built-in
default. Each parameter is declared *typed but without a default*, so rclpy initialises it only
from a start-up value; that is how a start-up value equal to the built-in default is still told
apart from no value. The others are then set to their effective value (from the file or the
built-in default; a preset's values are the preset's), so ``ros2 param get`` shows the
configuration the node runs.

Parameters a node applies at run time (``runtime=``: the identifier's ``lowpass``, ``ok_width``
and ``mismatch_threshold``, the simulator's ``real_time_factor``; each marked ``runtime`` in the
core's table) are range-checked by their descriptors, validated against the whole configuration
(refused with the reason) and take effect; every other one is ``read_only`` (set at start-up
only), so ``ros2 param set`` is refused with rclpy's reason. ``namespace`` always shows the
node's namespace (``__ns``, a launch file's ``namespace=``; ``/vbi`` by default), the one its
relative topic names resolve in.
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

from vbi_core.config.files import flatten_parameters
from vbi_core.errors import ConfigError, VbiError
from vbi_core.pipeline.config import PIPELINE_KEYS, PipelineConfig, file_parameters
from vbi_core.pipeline.parameters import ParameterSpec, parameter_specs

__all__ = [
    "DEFAULT_NAMESPACE",
    "declare_pipeline_parameters",
    "descriptor",
    "effective_values",
    "startup_values",
]

CONFIG_FILE = "config_file"


#: The namespace of a node when neither ``__ns`` nor a launch file's ``namespace=`` gives one.
DEFAULT_NAMESPACE = "/vbi"


def descriptor(spec: ParameterSpec, *, read_only: bool = False) -> ParameterDescriptor:
    """ROS 2 descriptor of a :class:`ParameterSpec` (description, unit, range, read-only)."""
    d = ParameterDescriptor(
        description=spec.description + (f" [{spec.unit}]" if spec.unit else ""), read_only=read_only
    )
    if spec.minimum is not None and spec.maximum is not None and not isinstance(spec.default, bool):
        if isinstance(spec.default, int):
            d.integer_range = [IntegerRange(from_value=int(spec.minimum), to_value=int(spec.maximum), step=0)]
        elif isinstance(spec.default, float):
            d.floating_point_range = [
                FloatingPointRange(from_value=spec.minimum, to_value=spec.maximum, step=0.0)
            ]
    return d


def startup_values(node: Node, specs: dict[str, ParameterSpec]) -> dict[str, Any]:
    """The parameters of ``specs`` given a value at start-up (declared by
    :func:`declare_pipeline_parameters` and not set since)."""
    out = {}
    for name in specs:
        try:
            out[name] = node.get_parameter(name).value
        except ParameterUninitializedException:
            continue
    return out


def effective_values(cfg: PipelineConfig, params: dict[str, Any]) -> dict[str, Any]:
    """Flat parameter values of ``cfg`` (the scenario's and the pipeline keys); the presets, which
    the configuration resolves, as given in ``params``."""
    out: dict[str, Any] = {k: v for k, v in params.items() if k.endswith(".preset")}
    out.update(flatten_parameters(cfg.scenario.to_dict()))
    out.update({key: getattr(cfg, key) for key in PIPELINE_KEYS})
    return out


def _as_declared(spec: ParameterSpec, value: Any) -> Any:
    if value is None:
        return spec.default
    # a YAML file may write a float parameter as an integer (speed: 20)
    if isinstance(spec.default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def declare_pipeline_parameters(
    node: Node,
    *,
    runtime: Collection[str] = (),
    apply: Callable[[PipelineConfig], None] | None = None,
) -> PipelineConfig:
    """Declare every pipeline parameter (``vbi_core.pipeline.parameter_specs()``) with its
    descriptor and return the configuration: start-up values, then ``config_file``, then the
    built-in defaults, in the node's namespace. Afterwards every parameter holds the value the
    node runs with; those named in ``runtime`` may be set later (validated, then ``apply(cfg)``
    with the new configuration), the others are read-only.

    Raises :class:`~vbi_core.errors.ConfigError` (or rclpy's parameter exceptions for a start-up
    value of the wrong type or out of range) for a configuration the node cannot run.
    """
    specs = {s.name: s for s in parameter_specs()}
    startup_only = sorted(n for n in runtime if n not in specs or not specs[n].runtime)
    if startup_only:
        raise ValueError(f"not run-time parameters in vbi_core.parameters: {', '.join(startup_only)}")
    path = str(
        node.declare_parameter(CONFIG_FILE, "", descriptor(specs.pop(CONFIG_FILE), read_only=True)).value
    )
    for spec in specs.values():
        node.declare_parameter(spec.name, Parameter.Type.from_parameter_value(spec.default), descriptor(spec))
    given = startup_values(node, specs)
    params: dict[str, Any] = file_parameters(path) if path else {}  # a relative catalog: the file's
    params.update(given)
    namespace = node.get_namespace()
    asked = params.get("namespace")
    if asked is not None and asked != namespace:
        node.get_logger().warning(
            f"namespace {asked!r} (parameter) ignored: this node runs in {namespace!r}; set the "
            "namespace with --ros-args -r __ns:=/name or a launch file's namespace="
        )
    params["namespace"] = namespace
    cfg = PipelineConfig.from_file(None, params)
    effective = effective_values(cfg, params)
    for name, spec in specs.items():
        value = given[name] if name in given else _as_declared(spec, effective.get(name, spec.default))
        node.undeclare_parameter(name)
        try:
            node.declare_parameter(name, value, descriptor(spec, read_only=name not in runtime))
        except Exception as err:
            where = f"config file {path!r}" if name in params else "built-in default"
            raise ConfigError(f"{where}: parameter {name}: {err}") from err
    if runtime:
        _watch_runtime(node, params, set(runtime), apply)
    return cfg


def _watch_runtime(
    node: Node,
    params: dict[str, Any],
    runtime: set[str],
    apply: Callable[[PipelineConfig], None] | None,
) -> None:
    """Validate a run-time change against the whole configuration (refused with the reason when
    it makes it invalid), then ``apply`` the new configuration."""
    current = dict(params)
    pending: list[tuple[dict[str, Any], PipelineConfig]] = []

    def validate(changed: list[Parameter]) -> SetParametersResult:
        changes = {p.name: p.value for p in changed if p.name in runtime}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            new = PipelineConfig.from_file(None, {**current, **changes})
        except VbiError as err:
            return SetParametersResult(successful=False, reason=str(err))
        pending.append(({**current, **changes}, new))
        return SetParametersResult(successful=True)

    def post(changed: list[Parameter]) -> None:
        while pending:
            values, new = pending.pop(0)
            current.clear()
            current.update(values)
            if apply is not None:
                apply(new)

    node.add_on_set_parameters_callback(validate)
    node.add_post_set_parameters_callback(post)

"""Configuration files in the ROS 2 parameter-file format, shared by the nodes and the CLI.

Parsed with :func:`yaml.safe_load`, which executes nothing::

    /**:
      ros__parameters:
        bridge:
          preset: "15m"
        speed: 20.0

Nested mappings and dotted keys (``bridge.damping_ratio``) are equivalent.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from ..errors import ConfigError

__all__ = ["default_config_path", "flatten_parameters", "load_parameters", "parse_yaml", "read_yaml"]


def default_config_path() -> Path:
    """The built-in default scenario file (ROS 2 parameter-file format)."""
    return Path(str(resources.files("vbi_core") / "data" / "default_scenario.yaml"))


def flatten_parameters(params: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mappings to dotted keys: ``{"a": {"b": 1}}`` → ``{"a.b": 1}``."""
    out: dict[str, Any] = {}
    for key, val in params.items():
        name = f"{prefix}{key}"
        if isinstance(val, Mapping):
            out.update(flatten_parameters(val, name + "."))
        else:
            out[name] = val
    return out


#: Largest YAML document accepted: its size (bytes of a file, characters of a text), its nodes
#: (counted while it is composed, and again after expanding aliases) and its nesting depth. A
#: parameter or study file has a few dozen nodes in a few kB; a 10-line alias bomb expands to
#: billions, and pure-Python YAML composes some 20k nodes a second: the bounds reject a
#: two-million-element list at once instead of after a minute and 1.6 GB.
MAX_BYTES = 1_048_576
MAX_NODES = 10_000
MAX_DEPTH = 64


class _TooManyNodesError(Exception):
    """Raised while composing, when the document has more than :data:`MAX_NODES` nodes."""


class _Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` reading numbers as ROS 2 does: ``1e7`` and ``1.5e6`` are floats
    (YAML 1.1 wants a dot and a signed exponent, and would read them as strings); quoted
    scalars stay strings. It stops composing after :data:`MAX_NODES` nodes."""

    composed = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self.composed += 1
        if self.composed > MAX_NODES:
            raise _TooManyNodesError
        return super().compose_node(parent, index)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def _check_size(root: yaml.Node, what: str) -> None:
    count = 0
    stack: list[tuple[yaml.Node, int]] = [(root, 1)]
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise ConfigError(f"{what} expands to more than {MAX_NODES} YAML nodes (an alias bomb?)")
        if depth > MAX_DEPTH:
            raise ConfigError(f"{what} is nested more than {MAX_DEPTH} levels deep")
        if isinstance(node, yaml.SequenceNode):
            stack.extend((child, depth + 1) for child in node.value)
        elif isinstance(node, yaml.MappingNode):
            for key, val in node.value:
                stack.extend(((key, depth + 1), (val, depth + 1)))


def parse_yaml(text: str, what: str) -> Any:
    """Parse YAML text safely (executes nothing; bounded size, node count and depth; ``1e7`` is a
    float).

    Raises
    ------
    ConfigError
        Not valid YAML, longer than :data:`MAX_BYTES` characters, more than :data:`MAX_NODES`
        nodes (as written, or once aliases are expanded), or nested too deeply.
    """
    if len(text) > MAX_BYTES:
        raise ConfigError(
            f"{what} is too large: {len(text)} characters, more than the {MAX_BYTES} a YAML document"
            " may have (a parameter file has a few kB)"
        )
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_size(node, what)
        return loader.construct_document(node)
    except _TooManyNodesError as err:
        raise ConfigError(
            f"{what} is too large: more than {MAX_NODES} YAML nodes (list items, keys and values),"
            " the most a YAML document may have (a parameter file has a few dozen)"
        ) from err
    except yaml.YAMLError as err:
        raise ConfigError(f"{what} is not valid YAML: {err}") from err
    except RecursionError as err:
        raise ConfigError(f"{what} is nested too deeply to read") from err
    finally:
        loader.dispose()


def read_yaml(path: str | Path, what: str) -> Any:
    """Parse a YAML file with :func:`parse_yaml` (executes nothing); clear errors naming ``what``."""
    p = Path(path)
    try:
        with p.open("rb") as f:
            data = f.read(MAX_BYTES + 1)  # bounded: a device or a huge file is not read whole
        if len(data) > MAX_BYTES:
            size = p.stat().st_size
            raise ConfigError(
                f"{what} {str(p)!r} is too large: "
                + (f"{size} bytes, " if size > MAX_BYTES else "")
                + f"more than the {MAX_BYTES} bytes a YAML file may have (a parameter file has a few kB)"
            )
        text = data.decode("utf-8")
    except OSError as err:
        raise ConfigError(f"cannot read {what} {str(p)!r}: {err.strerror}") from err
    except UnicodeDecodeError as err:
        raise ConfigError(f"{what} {str(p)!r} is not UTF-8 text ({err.reason} at byte {err.start})") from err
    return parse_yaml(text, f"{what} {str(p)!r}")


def load_parameters(path: str | Path, node: str | None = None) -> dict[str, Any]:
    """Read a ROS 2 parameter file and return the flattened ``ros__parameters`` of one node.

    The entry for ``node`` (e.g. ``/vbi/vbi_sim_node``) is taken when given and present, else the
    wildcard ``/**``; a file with a single entry is taken as it is. Parsed with
    :func:`yaml.safe_load`, which executes nothing.
    """
    p = Path(path)
    doc = read_yaml(p, "config file")
    if not isinstance(doc, Mapping) or not doc:
        raise ConfigError(f"config file {str(p)!r} must map node names to ros__parameters")
    entries = {str(k): v for k, v in doc.items()}
    merged: dict[str, Any] = {}
    chosen = [k for k in ("/**", node) if k and k in entries] or (list(entries) if len(entries) == 1 else [])
    if not chosen:
        raise ConfigError(
            f"config file {str(p)!r} has no entry for {node or '/**'} (entries: {', '.join(entries)})"
        )
    for key in chosen:
        body = entries[key]
        if not isinstance(body, Mapping) or "ros__parameters" not in body:
            raise ConfigError(f"config file {str(p)!r}: entry {key!r} must hold 'ros__parameters'")
        params = body["ros__parameters"]
        if not isinstance(params, Mapping):
            raise ConfigError(f"config file {str(p)!r}: {key}.ros__parameters must be a mapping")
        merged.update(flatten_parameters(params))
    return merged

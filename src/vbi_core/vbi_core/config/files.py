"""Configuration files in the ROS 2 parameter-file format, shared by the nodes and the CLI.

Parsed with a :class:`yaml.SafeLoader` (nothing is executed; ``1e6`` is a float as in YAML 1.2)::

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


class _Loader(yaml.SafeLoader):
    """:class:`yaml.SafeLoader` that also reads ``1e6`` and ``3.4e10`` as floats, as YAML 1.2 and
    ROS 2's own parameter-file parser do (YAML 1.1 wants ``1.0e+6``)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def parse_yaml(text: str) -> Any:
    """Parse YAML text safely (nothing is executed; exponent floats as in YAML 1.2)."""
    return yaml.load(text, Loader=_Loader)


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


def read_yaml(path: str | Path, what: str) -> Any:
    """Parse a YAML file with :func:`yaml.safe_load` (executes nothing); clear errors naming ``what``."""
    p = Path(path)
    try:
        return parse_yaml(p.read_text())
    except OSError as err:
        raise ConfigError(f"cannot read {what} {str(p)!r}: {err.strerror}") from err
    except yaml.YAMLError as err:
        raise ConfigError(f"{what} {str(p)!r} is not valid YAML: {err}") from err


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

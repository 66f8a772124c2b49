"""Helpers shared by the ``vbi`` subcommands: ``--set`` parsing, help texts from the parameter
table, JSON output, output paths."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..config.files import parse_yaml
from ..errors import ConfigError
from ..parameters import PARAMETERS


def _parse_set(items: Sequence[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--set expects KEY=VALUE (got {item!r})")
        out[key.strip()] = parse_yaml(raw, f"--set {item!r}")
    return out


def _help(key: str) -> str:
    """CLI help of a parameter, from the one parameter table."""
    p = PARAMETERS[key]
    unit = f" [{p.unit}]" if p.unit else ""
    allowed = f"; {p.range_text}" if p.range_text else ""
    return f"{p.description}{unit}{allowed} (= --set {key}=VALUE)".replace("%", "%%")


def _json(doc: Any) -> str:
    """JSON text with NaN and infinities as ``null`` (``json.dumps`` writes ``NaN``, not JSON)."""

    def clean(v: Any) -> Any:
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v

    return json.dumps(clean(doc), allow_nan=False)


def _grid(values: Sequence[float], name: str) -> tuple[float, ...]:
    lo, hi, step = values
    if not (step > 0 and hi > lo):
        raise ConfigError(f"{name} needs MIN < MAX and STEP > 0 (got {lo:g} {hi:g} {step:g})")
    return tuple(float(v) for v in np.round(np.arange(lo, hi + step / 2, step), 10))


def _check_out(out: Path) -> None:
    """Refuse, before simulating, an output that cannot be written."""
    if out.is_dir():
        raise ConfigError(f"--out {str(out)!r} is a directory; give a file name (e.g. crossing.npz)")
    if not out.parent.is_dir():
        raise ConfigError(f"--out {str(out)!r}: directory {str(out.parent)!r} does not exist")

"""Steps 1-3 computed once per call of the calibrated chain.

The chain (:func:`~.calibration.chain.identify_calibrated`) builds a
:class:`~.inversion.ProfileInversion` of the same record for each offset of the wheels it tries,
and a likelihood with its bootstrap for the located offset and again after the position's
Newton step. Steps 1-3 do not depend on where the wheels are: the wheel motion of the record
and of the bootstrap's seeded noise draws are the same each time. With the 4-DOF
``half_car_axles``, whose bootstrap runs over the whole record (its free vibration is fitted on the
approach road), the repeats cost a sixth of the chain (measured, session 36).

Inside :func:`shared_steps` (a context, so threads and nested calls never share), :func:`shared`
returns the value computed first for a key; outside it, it computes every time. Values are
only shared within the ``with`` block: the arrays the chain reads are not changed during it.
"""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Callable, Hashable, Iterator
from typing import TypeVar

__all__ = ["shared", "shared_steps"]

T = TypeVar("T")

_STORE: contextvars.ContextVar[dict[Hashable, object] | None] = contextvars.ContextVar(
    "vbi_shared_steps", default=None
)


@contextlib.contextmanager
def shared_steps() -> Iterator[None]:
    """Share :func:`shared` values until the block ends.

    Examples
    --------
    >>> calls = []
    >>> with shared_steps():
    ...     a = shared(("k",), lambda: calls.append(1) or 2)
    ...     b = shared(("k",), lambda: calls.append(1) or 3)
    >>> (a, b, len(calls))
    (2, 2, 1)
    """
    token = _STORE.set({})
    try:
        yield
    finally:
        _STORE.reset(token)


def shared(key: Hashable, compute: Callable[[], T]) -> T:
    """``compute()``, or inside :func:`shared_steps` the value first computed for ``key``
    (whose parts must identify every input of ``compute``; a key that cannot be hashed, e.g. of a
    vehicle model that is not, is never shared)."""
    store = _STORE.get()
    if store is None:
        return compute()
    try:
        hash(key)
    except TypeError:
        return compute()
    if key not in store:
        store[key] = compute()
    return store[key]  # type: ignore[return-value]

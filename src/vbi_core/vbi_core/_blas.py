"""One BLAS thread for the duration of a computation (threadpoolctl, when installed).

The pipeline's dense algebra is small (2 × 2 to a few hundred squared): BLAS threads only cost
there, and OpenBLAS's idle threads spin on the other core after each call, which on a 2-core
vehicle computer takes it from the other processes (measured: 3× slower identification under
load; the simulator's worker threads 20 % of its CPU time).
"""

from __future__ import annotations

import contextlib
from contextlib import AbstractContextManager
from typing import Any

__all__ = ["one_blas_thread", "one_blas_thread_for_the_process"]

_controller: Any = None


def one_blas_thread() -> AbstractContextManager[object]:
    """A context in which BLAS runs on one thread (a no-op without threadpoolctl).

    The libraries are inspected once, at the first call (``threadpool_limits`` does it at every
    call: 2 ms).

    Examples
    --------
    >>> import numpy as np
    >>> with one_blas_thread():
    ...     float(np.ones((3, 3)) @ np.ones(3) @ np.ones(3))
    9.0
    """
    global _controller
    if _controller is None:
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:  # optional: without it BLAS keeps its own threads
            return contextlib.nullcontext()
        _controller = ThreadpoolController()
    return _controller.limit(limits=1, user_api="blas")


def one_blas_thread_for_the_process() -> Any:
    """BLAS on one thread from now on, for the whole process (a node's: its algebra is small,
    and idle OpenBLAS threads — numpy's and scipy's each have a pool — spin on the other core
    after each call: 4 % of the identifier's CPU and 1.6 % of the simulator's in ``perf``).
    scipy's OpenBLAS is loaded first (``scipy.linalg``; threadpoolctl sees only loaded
    libraries, and scipy's would otherwise keep its threads), and :func:`one_blas_thread` uses
    the same libraries from then on. Returns the limiter (``restore_original_limits()`` undoes
    it), or ``None`` without threadpoolctl."""
    global _controller
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:
        return None
    import scipy.linalg  # noqa: F401  (loads scipy's OpenBLAS)

    _controller = ThreadpoolController()
    return _controller.limit(limits=1, user_api="blas")

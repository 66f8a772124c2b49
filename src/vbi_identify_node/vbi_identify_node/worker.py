"""The identification process: what the identifier node runs outside its own interpreter.

The node receives 16384 messages/s; its reception is Python work holding the GIL. A thread
identifying in the same process would share that GIL (and did: its latency was up to twice its
CPU time on an otherwise idle 2-core machine). The identification runs in one worker process
instead (``multiprocessing``'s ``spawn``: a fresh interpreter, no DDS threads copied by a fork),
which imports only :mod:`vbi_core`; the node's reception never pauses for it.

:class:`IdentificationProcess` is the node's handle on that process; :func:`identify` and
:func:`road_profiles` are what it runs there. They take and return picklable core objects only
(no rclpy).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from vbi_core import VbiError
from vbi_core.identification import DampingEstimate
from vbi_core.identification.profiles import ProfileEstimate, estimated_profiles
from vbi_core.io.assembler import AssembledCrossing
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.pipeline.offline import identify_crossing, rejected, warm_up

__all__ = ["IdentificationProcess", "identify", "initialize", "road_profiles", "start"]

#: Seconds between the worker's checks that the node that started it is still alive.
PARENT_CHECK_S = 1.0


def initialize() -> None:
    """The worker process's initializer: SIGINT ignored (Ctrl-C reaches the whole process group;
    the node stops its worker itself), and an exit when the node is gone (killed: nothing else
    would end a worker waiting for its next job)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_CHECK_S)
        os._exit(0)

    threading.Thread(target=watch, name="vbi_identify_parent_watch", daemon=True).start()


def start(cfg: PipelineConfig, nice: int) -> tuple[int | None, str]:
    """The worker's first job: take nice value ``nice`` and identify one simulated crossing
    (:func:`~vbi_core.pipeline.offline.warm_up`), so that the first real one is not slower.

    Returns ``(the nice value applied or None, what went wrong or "")``; nice below 0 needs
    CAP_SYS_NICE or root.
    """
    applied: int | None = None
    problems = []
    try:
        os.setpriority(os.PRIO_PROCESS, 0, nice)
        applied = os.getpriority(os.PRIO_PROCESS, 0)
    except (OSError, AttributeError) as err:  # EACCES without CAP_SYS_NICE; no setpriority
        problems.append(f"could not take nice {nice} ({err})")
    try:
        warm_up(cfg)
    except Exception as err:  # the first crossing pays instead; say why
        problems.append(f"warm-up failed: {err!r}")
    return applied, "; ".join(problems)


def identify(crossing: AssembledCrossing, cfg: PipelineConfig) -> tuple[DampingEstimate, float]:
    """Identify one crossing: ``(estimate, CPU time [s])``; an error becomes a rejected estimate."""
    cpu0 = time.thread_time()
    try:
        est = identify_crossing(crossing, cfg)
    except VbiError as err:  # identify_crossing maps these already; belt and braces
        est = rejected(str(err), crossing)
    except Exception as err:  # a bug must not take the process down
        est = rejected(f"internal error: {err!r}", crossing)
    return est, time.thread_time() - cpu0


def road_profiles(crossing: AssembledCrossing, est: DampingEstimate, cfg: PipelineConfig) -> ProfileEstimate:
    """The road profiles under both wheels at the identified damping (paper Figs. 7-8)."""
    assert crossing.record is not None
    sc = cfg.scenario
    return estimated_profiles(
        crossing.record, sc.vehicle, sc.bridge, est.damping_refined, options=cfg.identification_options()
    )


class IdentificationProcess:
    """The node's identification process: one ``spawn``-started worker
    (:class:`concurrent.futures.ProcessPoolExecutor`), started by :meth:`start` (nice ``nice``,
    warm-up for ``cfg``) and restarted once when it has died under a job.

    ``warn`` and ``error`` report (the node's logger); :attr:`nice` is the nice value the worker
    took (None: refused, or not started yet).
    """

    def __init__(
        self, nice: int, cfg: PipelineConfig, *, warn: Callable[[str], Any], error: Callable[[str], Any]
    ) -> None:
        self.want, self.cfg, self.warn, self.error = nice, cfg, warn, error
        self.nice: int | None = None
        self._pool: ProcessPoolExecutor | None = None

    def start(self) -> ProcessPoolExecutor:
        """Start the worker and wait for its nice value and warm-up."""
        ctx = multiprocessing.get_context("spawn")  # a fork would copy the node's DDS threads' locks
        self._pool = pool = ProcessPoolExecutor(max_workers=1, mp_context=ctx, initializer=initialize)
        self.nice, problem = pool.submit(start, self.cfg, self.want).result()
        if problem:
            grant = "" if self.nice is not None else " (grant CAP_SYS_NICE, or set identification_nice 0)"
            self.warn(f"identification process: {problem}{grant}")
        return pool

    def call(self, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(*args)`` in the worker (started if need be); a worker that died under it is
        restarted and ``fn`` run once more (a second death raises
        :class:`~concurrent.futures.process.BrokenProcessPool`)."""
        pool = self._pool or self.start()
        try:
            return pool.submit(fn, *args).result()
        except BrokenProcessPool:
            self.error("the identification process died: restarting it")
            pool.shutdown(wait=False)
            self._pool = None
            return self.start().submit(fn, *args).result()

    def shutdown(self) -> None:
        """Stop the worker (after its running job)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)

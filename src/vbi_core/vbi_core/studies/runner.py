"""Running many study jobs: a result cache keyed by parameters, and three backends.

Each job (:class:`~vbi_core.study.Case` or :class:`~vbi_core.study.SurfaceCase`) is deterministic,
so its result depends only on its parameters and the code version: the cache stores one JSON
file per job under the SHA-256 of both, written atomically, so an interrupted study resumes where
it stopped. Backends: ``serial`` (this process), ``local`` (a process pool on all local cores) and
``dask`` (a Dask distributed scheduler at an address); all three give identical results.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Literal, TextIO

from ..errors import ConfigError
from .cases import Job, Result, run_job

__all__ = ["Backend", "ProgressBar", "ResultCache", "RunSummary", "execute", "job_key"]

#: Bump when a change of the physics or identification changes results (invalidates caches).
RESULTS_VERSION = 6

Backend = Literal["serial", "local", "dask"]


def job_key(job: Job) -> str:
    """SHA-256 (hex) of the job's kind, its parameters and :data:`RESULTS_VERSION`."""
    blob = json.dumps({"kind": type(job).__name__, "params": asdict(job)}, sort_keys=True)
    return hashlib.sha256(f"{blob}|{RESULTS_VERSION}".encode()).hexdigest()


class ResultCache:
    """One JSON file per finished job under ``directory`` (created when missing).

    Parameters
    ----------
    directory : path-like
    """

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory)
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise ConfigError(f"cannot create the result cache {self.directory}: {err}") from err

    def _path(self, job: Job) -> Path:
        return self.directory / f"{job_key(job)}.json"

    def get(self, job: Job) -> Result | None:
        """The cached result, or None (also for an unreadable or foreign file)."""
        path = self._path(job)
        try:
            data = json.loads(path.read_text())
            result = job.load_result(data)
        except (OSError, ValueError, KeyError, TypeError):
            return None
        return result if result.case == job else None

    def put(self, result: Result) -> None:
        """Store atomically (a temporary file renamed over the key)."""
        path = self._path(result.case)
        fd, tmp = tempfile.mkstemp(dir=self.directory, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            json.dump(result.to_dict(), fh)
        os.replace(tmp, path)


class ProgressBar:
    """A one-line text progress bar with rate and time left, redrawn at most 4 times a second.

    Parameters
    ----------
    total : int
    label : str
    stream : text file, default ``sys.stderr``
    """

    def __init__(self, total: int, label: str = "", stream: TextIO | None = None) -> None:
        self.total = total
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0
        self.cached = 0
        self._t0 = time.monotonic()
        self._last = 0.0
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def update(self, n: int = 1, *, cached: bool = False) -> None:
        self.done += n
        if cached:
            self.cached += n
        now = time.monotonic()
        if self.done >= self.total or now - self._last >= 0.25:
            self._last = now
            self._draw(now)

    def _draw(self, now: float) -> None:
        frac = self.done / self.total if self.total else 1.0
        width = 30
        bar = "#" * int(width * frac) + "-" * (width - int(width * frac))
        ran = self.done - self.cached
        elapsed = now - self._t0
        rate = ran / elapsed if elapsed > 0 and ran else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        eta = f"{left:5.0f} s left" if left == left else "        "
        line = (
            f"{self.label} [{bar}] {self.done}/{self.total} ({self.cached} cached) {rate:5.2f} runs/s {eta}"
        )
        if self._tty:
            self.stream.write("\r" + line)
            if self.done >= self.total:
                self.stream.write("\n")
        elif self.done >= self.total or int(10 * frac) != int(10 * (self.done - 1) / max(self.total, 1)):
            self.stream.write(line + "\n")
        self.stream.flush()


@dataclass(frozen=True)
class RunSummary:
    """How a batch of jobs was executed.

    Attributes
    ----------
    results : tuple
        One result per job, in the jobs' order.
    computed, cached : int
        Jobs run now and taken from the cache.
    wall : float
        Wall time [s].
    """

    results: tuple[Result, ...]
    computed: int
    cached: int
    wall: float


def execute(
    jobs: Sequence[Job],
    *,
    backend: Backend = "local",
    workers: int | None = None,
    dask_address: str | None = None,
    cache: ResultCache | None = None,
    progress: ProgressBar | None = None,
) -> RunSummary:
    """Run ``jobs`` (cached ones are read, not run); results in the jobs' order.

    Parameters
    ----------
    jobs : sequence of Case or SurfaceCase
    backend : {"serial", "local", "dask"}
        ``local`` runs on ``workers`` processes (default: all cores); ``dask`` submits to the
        scheduler at ``dask_address`` (e.g. ``tcp://10.0.0.2:8786``, or a ``LocalCluster``'s
        ``scheduler_address``).
    cache : ResultCache, optional
        Read before running and written as each job finishes.
    progress : ProgressBar, optional
    """
    if backend not in ("serial", "local", "dask"):
        raise ConfigError(f"backend must be one of serial, local, dask (got {backend!r})")
    if backend == "dask" and not dask_address:
        raise ConfigError("the dask backend needs a scheduler address (--dask ADDRESS)")
    t0 = time.monotonic()
    out: list[Result | None] = [None] * len(jobs)
    todo: list[int] = []
    for i, job in enumerate(jobs):
        hit = cache.get(job) if cache else None
        if hit is None:
            todo.append(i)
        else:
            out[i] = hit
            if progress is not None:
                progress.update(cached=True)

    def finish(i: int, res: Result) -> None:
        out[i] = res
        if cache:
            cache.put(res)
        if progress is not None:
            progress.update()

    if todo:
        n = workers or os.cpu_count() or 1
        if backend == "serial" or (backend == "local" and (n <= 1 or len(todo) == 1)):
            for i in todo:
                finish(i, run_job(jobs[i]))
        elif backend == "local":
            with ProcessPoolExecutor(max_workers=min(n, len(todo))) as pool:
                futures = {pool.submit(run_job, jobs[i]): i for i in todo}
                for fut in as_completed(futures):
                    finish(futures[fut], fut.result())
        else:
            _run_dask(jobs, todo, str(dask_address), finish)
    results = tuple(r for r in out if r is not None)
    return RunSummary(results, len(todo), len(jobs) - len(todo), time.monotonic() - t0)


def _run_dask(
    jobs: Sequence[Job], todo: list[int], address: str, finish: Callable[[int, Result], None]
) -> None:
    try:
        from distributed import Client
        from distributed import as_completed as dask_as_completed
    except ImportError as err:  # pragma: no cover - distributed is a pinned dependency
        raise ConfigError("the dask backend needs the 'distributed' package") from err
    try:
        client = Client(address, timeout=30)
    except (OSError, TimeoutError) as err:
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {err}") from err
    with client:
        futures = client.map(run_job, [jobs[i] for i in todo], pure=False)
        index = {f.key: i for f, i in zip(futures, todo, strict=True)}
        for fut, res in dask_as_completed(futures, with_results=True):
            finish(index[fut.key], res)

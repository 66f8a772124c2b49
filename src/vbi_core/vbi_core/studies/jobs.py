"""What the runner needs of a study's runs: the :class:`Job` and :class:`Result` protocols, and
:func:`run_job` (single-threaded BLAS, so every process gives the same bits)."""

from __future__ import annotations

from typing import Any, ClassVar, Protocol

__all__ = ["Job", "Result", "run_job"]


class Result(Protocol):
    """What the runner, the cache and the tables need of a run's result."""

    @property
    def case(self) -> Any:
        """The job that produced it."""
        ...

    def to_dict(self) -> dict[str, Any]: ...

    def row(self) -> dict[str, object]:
        """One row of the study's ``results.csv``."""
        ...


class Job(Protocol):
    """One run of a study: a frozen, picklable dataclass (its fields are the cache key)."""

    __dataclass_fields__: ClassVar[dict[str, Any]]

    def run(self) -> Result: ...

    @staticmethod
    def load_result(data: dict[str, Any]) -> Result:
        """Inverse of the result's ``to_dict`` (the runner's cache)."""
        ...


def run_job(job: Job) -> Result:
    """Run a job (a :class:`Case`, a :class:`SurfaceCase`, ...) with single-threaded BLAS.

    One BLAS thread makes every reduction's rounding, hence the result, the same bit for bit in
    any process (Dask workers default to one thread; a free-threaded BLAS would not), and avoids
    oversubscribing the cores when the runs themselves are parallel.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return job.run()

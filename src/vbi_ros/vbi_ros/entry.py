"""The entry point of every vbi node and the loops that spin it.

:func:`run_node` follows the ros2/demos template with signal handling of its own: ``rclpy.init``
without rclpy's signal handlers, make the node, spin it on an
:class:`~rclpy.experimental.EventsExecutor` until SIGINT/SIGTERM (or the node is done), then
the node's ``shutdown_gracefully(executor)`` (the recorder drains what its readers already hold
and closes the bag), ``destroy_node`` and ``rclpy.shutdown``: no publish on a context that is
already shut down, no traceback. A second SIGINT stops at once. A bad configuration or parameter
at start-up prints ``name: error: …`` and exits 2.

Discovery follows ROS 2's defaults and the environment (``ROS_AUTOMATIC_DISCOVERY_RANGE``,
``ROS_STATIC_PEERS``, ``ROS_DOMAIN_ID``); :func:`localhost_by_default` is for the demo and the
tests, which keep everything on this machine.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from types import FrameType
from typing import Any, Protocol, TypeVar

import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from vbi_core import VbiError
from vbi_core._blas import one_blas_thread_for_the_process

from .shm import remove_dead_files

__all__ = [
    "STARTUP_ERRORS",
    "Yielding",
    "install_stop_handlers",
    "localhost_by_default",
    "request_stop",
    "run_node",
    "spin_in_slices",
    "spin_once_until",
    "startup_failed",
    "stop_requested",
]

#: Errors that stop a node before it runs (bad configuration or parameter): a message, exit code 2.
STARTUP_ERRORS = (VbiError, InvalidParameterValueException, InvalidParameterTypeException)

N = TypeVar("N", bound=Node)

_STOP = threading.Event()


def stop_requested() -> bool:
    """True once SIGINT or SIGTERM arrived (or :func:`request_stop` was called)."""
    return _STOP.is_set()


def request_stop() -> None:
    """Ask the spin loops and the nodes' threads to end (what SIGINT/SIGTERM do)."""
    _STOP.set()


def install_stop_handlers() -> None:
    """SIGINT/SIGTERM set the stop flag (the spin loop ends, the node shuts down gracefully); a
    second one raises :class:`KeyboardInterrupt` (stop now)."""

    def handler(signum: int, frame: FrameType | None) -> None:
        if _STOP.is_set():
            raise KeyboardInterrupt
        _STOP.set()

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)


def localhost_by_default() -> None:
    """Keep discovery on this machine unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` says otherwise
    (the demo and the tests; the nodes themselves follow ROS 2's defaults)."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def startup_failed(name: str, err: Exception) -> SystemExit:
    """Print ``name: error: …`` and return the exit to raise (code 2)."""
    print(f"{name}: error: {err}", file=sys.stderr)
    return SystemExit(2)


def run_node(
    name: str, make: Callable[[], N], spin: Callable[[Any, N], None], args: list[str] | None = None
) -> None:
    """Entry point of every vbi node: init (own signal handling), make the node, spin it with
    ``spin(executor, node)`` until SIGINT/SIGTERM or the node is done, then
    ``node.shutdown_gracefully(executor)`` when the node has it, ``destroy_node`` and shutdown.
    A bad configuration or parameter at start-up prints ``name: error: …`` and exits 2.
    Before the participant is created, the shared-memory files that dead processes left in
    ``/dev/shm`` are removed (:func:`vbi_ros.shm.remove_dead_files`; logged when there were any).
    A node's ``exit_code`` attribute, when non-zero after it stopped, is the process's exit code.
    BLAS runs on one thread in the whole process (:func:`vbi_core._blas.one_blas_thread_for_the_process`)."""
    one_blas_thread_for_the_process()  # idle BLAS threads would spin on the other core
    install_stop_handlers()
    removed = remove_dead_files()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = make()
        if removed.files:
            node.get_logger().info(f"removed the shared memory of dead processes: {removed}")
        executor = EventsExecutor()
        executor.add_node(node)
        spin(executor, node)
        finish = getattr(node, "shutdown_gracefully", None)
        if finish is not None and rclpy.ok():
            finish(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except STARTUP_ERRORS as err:
        if node is None:
            raise startup_failed(name, err) from err
        raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    code = getattr(node, "exit_code", 0)
    if code:  # the node ran but failed at its job (the recorder on a full disk): say so to its supervisor
        raise SystemExit(code)


class Yielding(Protocol):
    """A node whose worker thread may ask the executor to stand back (:func:`spin_in_slices`)."""

    def wake_future(self) -> Future:
        """A future the node completes when its worker starts work that should have priority."""
        ...

    def priority_left(self) -> float:
        """Seconds the executor should still stay off the GIL (0: spin)."""
        ...


def spin_in_slices(
    executor: Any,
    slice_s: float = 0.2,
    done: Callable[[], bool] | None = None,
    *,
    yielding: Yielding | None = None,
) -> None:
    """Spin until shutdown, a stop request or ``done()``, without a thread of this process
    needing the GIL meanwhile.

    EventsExecutor.spin() would not return on a signal; spinning towards a future that never
    completes, ``slice_s`` at a time, keeps its C++ event loop (twice the throughput of
    spin_once) and checks for a stop in between. With ``yielding``, the spin returns when the
    node's wake future completes, and sleeps (taking no messages; they wait in the
    subscriptions' queues) while ``yielding.priority_left()`` is positive.
    """
    never = Future()
    while rclpy.ok() and not _STOP.is_set() and not (done is not None and done()):
        if yielding is None:
            executor.spin_until_future_complete(never, timeout_sec=slice_s)
            continue
        left = yielding.priority_left()
        if left > 0.0:
            time.sleep(min(left, 0.01))
            continue
        executor.spin_until_future_complete(yielding.wake_future(), timeout_sec=slice_s)


def spin_once_until(executor: Any, done: Callable[[], bool] | None = None, slice_s: float = 0.1) -> None:
    """``spin_once`` in a loop until shutdown, a stop request or ``done()``: for nodes with a
    publishing thread of their own, which EventsExecutor.spin() (holding the GIL) would starve."""
    while rclpy.ok() and not _STOP.is_set() and not (done is not None and done()):
        executor.spin_once(timeout_sec=slice_s)

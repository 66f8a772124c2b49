"""The entry point of every vbi node and the loops that spin it.

:func:`run_node` follows the ros2/demos template: localhost discovery by default, ``rclpy.init``,
make the node, spin it on an :class:`~rclpy.experimental.EventsExecutor`; SIGINT/SIGTERM end it
quietly, a bad configuration or parameter at start-up prints ``name: error: …`` and exits 2.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from typing import Any, TypeVar

import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.task import Future

from vbi_core import VbiError

__all__ = [
    "STARTUP_ERRORS",
    "localhost_by_default",
    "run_node",
    "spin_in_slices",
    "spin_once_until",
    "startup_failed",
]

#: Errors that stop a node before it runs (bad configuration or parameter): a message, exit code 2.
STARTUP_ERRORS = (VbiError, InvalidParameterValueException, InvalidParameterTypeException)

N = TypeVar("N", bound=Node)


def localhost_by_default() -> None:
    """Keep discovery on this machine unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` says otherwise."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def startup_failed(name: str, err: Exception) -> SystemExit:
    """Print ``name: error: …`` and return the exit to raise (code 2)."""
    print(f"{name}: error: {err}", file=sys.stderr)
    return SystemExit(2)


def run_node(
    name: str, make: Callable[[], N], spin: Callable[[Any, N], None], args: list[str] | None = None
) -> None:
    """Entry point of every vbi node (ros2/demos template): localhost discovery by default, init,
    make the node, spin it with ``spin(executor, node)`` on an EventsExecutor; SIGINT/SIGTERM end
    it quietly, a bad configuration or parameter at start-up prints ``name: error: …`` and exits 2;
    ``destroy_node`` releases what the node holds."""
    localhost_by_default()
    rclpy.init(args=args)
    node = None
    try:
        node = make()
        executor = EventsExecutor()
        executor.add_node(node)
        spin(executor, node)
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


def spin_in_slices(executor: Any, slice_s: float = 0.2) -> None:
    """Spin until shutdown without a thread of this process needing the GIL meanwhile.

    EventsExecutor.spin() would not return on SIGINT/SIGTERM; spinning towards a future that
    never completes, ``slice_s`` at a time, keeps its C++ event loop (twice the throughput of
    spin_once) and checks for shutdown in between.
    """
    never = Future()
    while rclpy.ok():
        executor.spin_until_future_complete(never, timeout_sec=slice_s)


def spin_once_until(executor: Any, done: Callable[[], bool] | None = None, slice_s: float = 0.1) -> None:
    """``spin_once`` in a loop until shutdown or ``done()``: for nodes with a publishing thread of
    their own, which EventsExecutor.spin() (holding the GIL) would starve, with the signal
    handlers."""
    while rclpy.ok() and not (done is not None and done()):
        executor.spin_once(timeout_sec=slice_s)

"""The base of the nodes that publish from a thread of their own (the simulator, the player).

Such a node's executor only serves its timers and services; the messages go out from one
publishing thread, which must stop before the context goes (no publish on an invalid context).
:class:`PublishingNode` holds that thread and its stop: ``stop()`` (also on SIGINT/SIGTERM,
:func:`~vbi_ros.entry.stop_requested`), ``shutdown_gracefully`` for
:func:`~vbi_ros.entry.run_node`, ``destroy_node``; ``done`` is set when the thread has ended.
"""

from __future__ import annotations

import threading
from typing import Any

from rclpy.node import Node

from .entry import stop_requested

__all__ = ["PublishingNode"]

#: Seconds ``stop()`` waits for the publishing thread.
JOIN_TIMEOUT = 5.0


class PublishingNode(Node):
    """A node publishing from one thread: subclasses implement :meth:`publish_loop` (checking
    :meth:`stopping` often) and call :meth:`start_publishing` at the end of their ``__init__``."""

    def __init__(self, node_name: str, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        #: Set once the publishing thread has ended (done, stopped or failed).
        self.done = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def publish_loop(self) -> None:
        """What the publishing thread runs."""
        raise NotImplementedError

    def start_publishing(self, name: str) -> None:
        """Start the publishing thread (daemon, named ``name``)."""
        self._thread = threading.Thread(target=self._publishing, name=name, daemon=True)
        self._thread.start()

    def _publishing(self) -> None:
        try:
            self.publish_loop()
        finally:
            self.done.set()

    def stopping(self) -> bool:
        """Whether the publishing thread should end: :meth:`stop`, SIGINT or SIGTERM."""
        return self._stop.is_set() or stop_requested()

    def stop(self) -> None:
        """Stop the publishing thread and wait for it (before the context is shut down)."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=JOIN_TIMEOUT)

    def shutdown_gracefully(self, executor: Any) -> None:
        """For :func:`~vbi_ros.entry.run_node`: stop publishing."""
        self.stop()

    def destroy_node(self) -> None:
        self.stop()
        super().destroy_node()

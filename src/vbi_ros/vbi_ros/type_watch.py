"""Names the publishers of another message type on the topics a node subscribes to."""

from __future__ import annotations

from rclpy.node import Node

__all__ = ["TypeWatch"]


class TypeWatch:
    """Warn about publishers of another message type on the topics a node subscribes to.

    DDS never matches them, so their messages would be silently ignored; this names them (once
    per topic and type). Checked every ``period`` seconds by a timer of ``node``.
    """

    def __init__(self, node: Node, topics: dict[str, str], period: float = 2.0) -> None:
        self.node = node
        self.topics = dict(topics)
        self.conflicts: list[str] = []
        self._seen: set[tuple[str, str]] = set()
        node.create_timer(period, self.check)

    def check(self) -> None:
        for topic, want in self.topics.items():
            for info in self.node.get_publishers_info_by_topic(topic):
                got = info.topic_type
                if got != want and (topic, got) not in self._seen:
                    self._seen.add((topic, got))
                    text = (
                        f"topic {topic} has a publisher of {got} (node {info.node_name}), expected {want}: "
                        "its messages are not received"
                    )
                    self.conflicts.append(text)
                    self.node.get_logger().error(text)

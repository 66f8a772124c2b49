"""Messages and bags without rclpy: CDR encoding of the topic contract (SPEC §4), rosbag2
reading (with salvage of never-closed MCAP files) and writing, and the assembly of the streams
into crossings shared by the live identifier and the offline path."""

from __future__ import annotations

from .assembler import AssembledCrossing, CrossingAssembler
from .bag_reader import read_bag_crossings
from .bag_writer import BagRecorder, write_drive_bag
from .drive import DriveMessages, drive_messages
from .messages import TOPICS, topic_name, typestore

__all__ = [
    "TOPICS",
    "AssembledCrossing",
    "BagRecorder",
    "CrossingAssembler",
    "DriveMessages",
    "drive_messages",
    "read_bag_crossings",
    "topic_name",
    "typestore",
    "write_drive_bag",
]

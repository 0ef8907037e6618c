"""rosbag2 recordings of plans in MCAP storage (hopper-plan --bag, planner_node record_dir).

The bag is written with `rosbags` (a maintained rosbag2 implementation): the topics' real type
names (``trajectory_msgs/msg/MultiDOFJointTrajectory``, ...), their message definitions from
the ROS 2 Jazzy type store (what Foxglove and ``ros2 bag info`` read), the messages as the CDR
bytes rclpy itself serialises, the publication time as the log time and, for latched topics,
a transient-local QoS so that ``ros2 bag play`` offers them as the node does.
"""
from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any, Optional

from rclpy.serialization import serialize_message

from hopper_planner.errors import HopperPlannerError

BAG_VERSION = 9  # rosbag2 metadata version written (Jazzy reads 9)
_ZERO = (0, 0)


def type_name(msg: Any) -> str:
    """The ROS 2 type name of an rclpy message, e.g. ``nav_msgs/msg/Path``."""
    package = type(msg).__module__.split(".")[0]
    return f"{package}/msg/{type(msg).__name__}"


def _qos(latched: bool, depth: int):
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)
    zero = QosTime(*_ZERO)
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE,
               QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


def new_bag_path(directory: str | Path, prefix: str) -> Path:
    """A bag folder inside `directory` that does not exist yet: <prefix>_<UTC time>[_n]."""
    base = Path(directory).expanduser()
    stem = f"{prefix}_{time.strftime('%Y%m%d_%H%M%S', time.gmtime())}"
    path, n = base / stem, 1
    while path.exists():
        path, n = base / f"{stem}_{n}", n + 1
    return path


class BagRecorder:
    """One rosbag2 bag (a folder: metadata.yaml + one .mcap file), written message by message
    from any thread; close() writes the metadata. `path` must not exist yet; its parent is
    created (an unwritable place is a HopperPlannerError, raised at once)."""

    def __init__(self, path: str | Path):
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.rosbag2.errors import WriterError
        from rosbags.typesys import Stores, get_typestore

        self.path = Path(path).expanduser()
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._writer = Writer(self.path, version=BAG_VERSION,
                                  storage_plugin=StoragePlugin.MCAP)
            self._writer.open()
        except (OSError, WriterError) as error:
            raise HopperPlannerError(f"cannot record a bag at {self.path}: {error}") from None
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        self._connections: dict[str, Any] = {}
        self._lock = threading.Lock()
        self._closed = False
        self.counts: dict[str, int] = {}

    def write(self, topic: str, msg: Any, time_ns: int, latched: bool = True,
              depth: int = 1) -> None:
        """Append `msg` on `topic` logged at `time_ns` (ns since the epoch)."""
        self.write_serialized(topic, type_name(msg), serialize_message(msg), time_ns, latched,
                              depth)

    def write_serialized(self, topic: str, msgtype: str, data: bytes, time_ns: int,
                         latched: bool = True, depth: int = 1) -> None:
        """Append already CDR-serialised bytes (a raw subscription's) of type `msgtype`."""
        with self._lock:
            if self._closed:
                return
            connection = self._connections.get(topic)
            if connection is None:
                connection = self._writer.add_connection(
                    topic, msgtype, typestore=self._typestore,
                    offered_qos_profiles=[_qos(latched, depth)])
                self._connections[topic] = connection
            self._writer.write(connection, int(time_ns), bytes(data))
            self.counts[topic] = self.counts.get(topic, 0) + 1

    def close(self) -> None:
        with self._lock:
            if not self._closed:
                self._closed = True
                self._writer.close()

    def __enter__(self) -> "BagRecorder":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def open_recorder(directory: str, prefix: str) -> Optional[BagRecorder]:
    """A recorder in a new bag under `directory`, or None when `directory` is empty."""
    return BagRecorder(new_bag_path(directory, prefix)) if directory else None

"""Write ROS messages as a ROS 1 bag or a ROS 2 bag (sqlite3 or mcap storage), with ``rosbags``.

This is the one bag writer of the kit: ``scripts.bag_writer`` (a recorded
run) and ``mapping_assignment.run_bag`` (what a mapping node publishes)
both build their messages with ``MessageBuilder`` and hand them to
``write_messages``. The bag is written beside the target under a hidden
temporary name and renamed into place only when complete, so a failure
never leaves half a bag.

``rosbags`` is imported inside the functions that need it, never when this
module is imported: the student kit ships this module but does not install
``rosbags``, and everything else of the runner works without it.
``rosbags_problem()`` says, without importing it, whether it is there.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Final, Literal, NamedTuple

import numpy as np

from mapkit.core.course_log import SCAN_VALUE_FIELDS

from .bag_errors import BagError, BagProblem

__all__ = [
    "LASER_SCAN",
    "OCCUPANCY_GRID",
    "OCCUPANCY_GRID_UPDATE",
    "ODOMETRY",
    "STORAGES",
    "TF_MESSAGE",
    "BagMessage",
    "BagTopic",
    "MessageBuilder",
    "Storage",
    "TypeStore",
    "check_bag_path",
    "check_stamp",
    "ros1_typestore",
    "ros2_typestore",
    "rosbags_problem",
    "write_messages",
]

Storage = Literal["rosbag1", "sqlite3", "mcap"]
STORAGES: tuple[Storage, ...] = ("rosbag1", "sqlite3", "mcap")
# A rosbags.typesys.store.Typestore; named loosely so that this module imports without rosbags.
TypeStore = Any

ODOMETRY = "nav_msgs/msg/Odometry"
LASER_SCAN = "sensor_msgs/msg/LaserScan"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
OCCUPANCY_GRID = "nav_msgs/msg/OccupancyGrid"
OCCUPANCY_GRID_UPDATE = "map_msgs/msg/OccupancyGridUpdate"

# rosbags' stores lack these; their definitions as ROS ships them (a ROS 1 Header has a seq, a ROS 2 one not,
# which each store's own std_msgs/Header supplies).
_TF_MESSAGE_DEFINITION = "geometry_msgs/TransformStamped[] transforms\n"
_OCCUPANCY_GRID_UPDATE_DEFINITION = (
    "std_msgs/Header header\nint32 x\nint32 y\nuint32 width\nuint32 height\nint8[] data\n"
)
# Bag format 8 is the oldest rosbags writes, so the one older ROS 2 tools are likeliest to read.
_ROS2_BAG_VERSION: Final = 8
_MAX_SECONDS = {"rosbag1": 2**32 - 1, "sqlite3": 2**31 - 1, "mcap": 2**31 - 1}


class BagTopic(NamedTuple):
    """A topic of the bag; a latched one is transient-local in ROS 2 (late subscribers get its last message)."""

    name: str
    msgtype: str
    latched: bool = False


class BagMessage(NamedTuple):
    """One message, stored at ``stamp_ns`` (the bag's log time)."""

    stamp_ns: int
    topic: str
    message: Any


def rosbags_problem() -> str:
    """Why a bag cannot be written here ("" when it can): ``rosbags`` is missing."""
    if importlib.util.find_spec("rosbags") is None:
        return "writing a bag needs the rosbags package, which is not installed; install it: pip install rosbags"
    return ""


def ros1_typestore() -> TypeStore:
    """Noetic's message types plus tf2_msgs/TFMessage and map_msgs/OccupancyGridUpdate (a new store each call)."""
    from rosbags.typesys import Stores, get_typestore

    return _with_missing_types(get_typestore(Stores.ROS1_NOETIC), ros1=True)


def ros2_typestore() -> TypeStore:
    """Humble's message types plus map_msgs/OccupancyGridUpdate (a new store each call)."""
    from rosbags.typesys import Stores, get_typestore

    return _with_missing_types(get_typestore(Stores.ROS2_HUMBLE), ros1=False)


def _with_missing_types(store: TypeStore, ros1: bool) -> TypeStore:
    from rosbags.typesys import get_types_from_msg

    missing = {OCCUPANCY_GRID_UPDATE: _OCCUPANCY_GRID_UPDATE_DEFINITION}
    if ros1:
        missing[TF_MESSAGE] = _TF_MESSAGE_DEFINITION
    for msgtype, definition in missing.items():
        if msgtype not in store.types:
            store.register(get_types_from_msg(definition, msgtype))
    return store


def check_bag_path(path: Path, storage: Storage, overwrite: bool) -> None:
    """Raise ``BagError`` unless a ``storage`` bag can be written at ``path``.

    ``BAD_NAME`` unless only a ROS 1 bag's name ends in ``.bag``, ``EXISTS``
    if ``path`` exists and ``overwrite`` is false, ``NOT_FOUND`` for a
    missing folder.
    """
    if storage not in STORAGES:
        raise ValueError(f"storage {storage!r} is not one of {', '.join(STORAGES)}")
    if (path.suffix == ".bag") != (storage == "rosbag1"):
        raise BagError(
            BagProblem.BAD_NAME,
            path,
            f"a {storage} bag's name must {'' if storage == 'rosbag1' else 'not '}end in .bag "
            "(readers tell ROS 1 and ROS 2 bags apart by it); rename the output",
        )
    if os.path.lexists(path) and not overwrite:
        raise BagError(BagProblem.EXISTS, path, "exists already; remove it or pass overwrite=True")
    if not path.parent.is_dir():
        raise BagError(BagProblem.NOT_FOUND, path, f"folder {path.parent} does not exist; create it first")


def check_stamp(path: Path, storage: Storage, stamp_ns: int, what: str) -> None:
    """Raise ``BagError`` (``BAD_RECORDING``) if ``stamp_ns`` does not fit a ``storage`` header."""
    limit = (_MAX_SECONDS[storage] + 1) * 10**9
    if not 0 <= stamp_ns < limit:
        raise BagError(
            BagProblem.BAD_RECORDING,
            path,
            f"stamp {stamp_ns} ns of {what} does not fit a {storage} header (0 to {limit - 1} ns); "
            "shift the recording's stamps",
        )


class MessageBuilder:
    """Message objects of one type store; ROS 1 headers get a seq, ROS 2 ones cannot."""

    def __init__(self, store: TypeStore, ros1: bool) -> None:
        self.types = store.types
        self.ros1 = ros1

    def time(self, stamp_ns: int) -> Any:
        sec, nanosec = divmod(stamp_ns, 10**9)
        return self.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)

    def header(self, seq: int, stamp_ns: int, frame: str) -> Any:
        if self.ros1:
            return self.types["std_msgs/msg/Header"](seq=seq, stamp=self.time(stamp_ns), frame_id=frame)
        return self.types["std_msgs/msg/Header"](stamp=self.time(stamp_ns), frame_id=frame)

    def vector3(self, values: Sequence[float]) -> Any:
        x, y, z = values
        return self.types["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def quaternion(self, values: Sequence[float]) -> Any:
        x, y, z, w = values
        return self.types["geometry_msgs/msg/Quaternion"](x=float(x), y=float(y), z=float(z), w=float(w))

    def pose(self, position: Sequence[float], orientation: Sequence[float]) -> Any:
        x, y, z = position
        point = self.types["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z))
        return self.types["geometry_msgs/msg/Pose"](position=point, orientation=self.quaternion(orientation))

    def odometry(
        self,
        seq: int,
        stamp_ns: int,
        frame: str,
        child_frame: str,
        position: Sequence[float],
        orientation: Sequence[float],
        linear: Sequence[float] = (0.0, 0.0, 0.0),
        angular: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> Any:
        t = self.types
        twist = t["geometry_msgs/msg/Twist"](linear=self.vector3(linear), angular=self.vector3(angular))
        return t[ODOMETRY](
            header=self.header(seq, stamp_ns, frame),
            child_frame_id=child_frame,
            pose=t["geometry_msgs/msg/PoseWithCovariance"](
                pose=self.pose(position, orientation), covariance=np.zeros(36)
            ),
            twist=t["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
        )

    def laser_scan(
        self, seq: int, stamp_ns: int, frame: str, values: Sequence[float], ranges: Any, intensities: Any
    ) -> Any:
        """A LaserScan; ``values`` are its seven numbers, angle_min to range_max (``SCAN_VALUE_FIELDS``)."""
        numbers = {name: float(value) for name, value in zip(SCAN_VALUE_FIELDS, values, strict=True)}
        return self.types[LASER_SCAN](
            header=self.header(seq, stamp_ns, frame),
            **numbers,
            ranges=np.asarray(ranges, dtype=np.float32),
            intensities=np.asarray(intensities, dtype=np.float32),
        )

    def transform(
        self,
        seq: int,
        stamp_ns: int,
        parent: str,
        child: str,
        translation: Sequence[float],
        rotation: Sequence[float],
    ) -> Any:
        t = self.types
        moved = t["geometry_msgs/msg/Transform"](
            translation=self.vector3(translation), rotation=self.quaternion(rotation)
        )
        return t["geometry_msgs/msg/TransformStamped"](
            header=self.header(seq, stamp_ns, parent), child_frame_id=child, transform=moved
        )

    def tf_message(self, transforms: list[Any]) -> Any:
        return self.types[TF_MESSAGE](transforms=transforms)

    def occupancy_grid(
        self,
        seq: int,
        stamp_ns: int,
        frame: str,
        resolution: float,
        origin: Any,
        cells: np.ndarray,
    ) -> Any:
        """An OccupancyGrid of ``cells`` (``[y, x]``, int8), loaded at ``stamp_ns``; ``origin`` is a Pose."""
        height, width = cells.shape
        info = self.types["nav_msgs/msg/MapMetaData"](
            map_load_time=self.time(stamp_ns),
            resolution=float(resolution),
            width=width,
            height=height,
            origin=origin,
        )
        data = np.ascontiguousarray(cells, dtype=np.int8).reshape(-1)
        return self.types[OCCUPANCY_GRID](header=self.header(seq, stamp_ns, frame), info=info, data=data)

    def occupancy_grid_update(
        self, seq: int, stamp_ns: int, frame: str, x: int, y: int, width: int, height: int, data: np.ndarray
    ) -> Any:
        return self.types[OCCUPANCY_GRID_UPDATE](
            header=self.header(seq, stamp_ns, frame),
            x=x,
            y=y,
            width=width,
            height=height,
            data=np.asarray(data, dtype=np.int8),
        )


def write_messages(
    path: Path,
    storage: Storage,
    store: TypeStore,
    topics: Sequence[BagTopic],
    messages: Sequence[BagMessage],
    overwrite: bool = False,
) -> None:
    """Write ``messages`` (already in bag order) on ``topics`` to ``path``, atomically.

    Call ``check_bag_path`` first; the messages are serialized as they are
    written, so one that cannot be fails with the half-written bag removed
    and an old ``path`` kept.
    """
    staging = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
    try:
        # Written under the final name so a ROS 2 bag's metadata names its storage file right.
        draft = staging / path.name
        if storage == "rosbag1":
            _write_ros1(draft, store, topics, messages)
        else:
            _write_ros2(draft, store, topics, messages, storage)
        _move_into_place(draft, path, staging, overwrite)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _write_ros1(draft: Path, store: TypeStore, topics: Sequence[BagTopic], messages: Sequence[BagMessage]) -> None:
    from rosbags.rosbag1 import Writer

    msgtypes = {topic.name: topic.msgtype for topic in topics}
    with Writer(draft) as writer:
        connections = {
            topic.name: writer.add_connection(topic.name, topic.msgtype, typestore=store, latching=int(topic.latched))
            for topic in topics
        }
        for message in messages:
            data = store.serialize_ros1(message.message, msgtypes[message.topic])
            writer.write(connections[message.topic], message.stamp_ns, data)


def _qos(latched: bool) -> Any:
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    infinite = QosTime(2147483647, 4294967295)  # how rosbag2 writes an "infinite" duration
    # Reliable publishers reach both reliable and best-effort subscribers; a
    # transient-local one hands its last message to late subscribers (static tf, a map).
    return Qos(
        QosHistory.KEEP_LAST,
        1 if latched else 10,
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
        infinite,
        infinite,
        QosLiveliness.AUTOMATIC,
        infinite,
        False,
    )


def _write_ros2(
    draft: Path, store: TypeStore, topics: Sequence[BagTopic], messages: Sequence[BagMessage], storage: Storage
) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer

    msgtypes = {topic.name: topic.msgtype for topic in topics}
    with Writer(draft, version=_ROS2_BAG_VERSION, storage_plugin=StoragePlugin[storage.upper()]) as writer:
        connections = {
            topic.name: writer.add_connection(
                topic.name, topic.msgtype, typestore=store, offered_qos_profiles=[_qos(topic.latched)]
            )
            for topic in topics
        }
        for message in messages:
            data = store.serialize_cdr(message.message, msgtypes[message.topic])
            writer.write(connections[message.topic], message.stamp_ns, data)


def _move_into_place(draft: Path, path: Path, staging: Path, overwrite: bool) -> None:
    """Rename the finished ``draft`` to ``path``; an old ``path`` ends up in ``staging`` to be deleted."""
    old_is_folder = path.is_dir() and not path.is_symlink()
    appeared = BagError(BagProblem.EXISTS, path, "appeared while the bag was written; remove it or pass overwrite=True")
    if not os.path.lexists(path):
        if draft.is_dir():
            os.rename(draft, path)  # fails rather than replace a non-empty folder made meanwhile
            return
        try:
            os.link(draft, path)  # fails rather than replace a file made meanwhile
        except FileExistsError:
            raise appeared from None
        except OSError:
            os.rename(draft, path)  # a file system without hard links
        return
    if not overwrite:
        raise appeared
    if not old_is_folder and not draft.is_dir():
        os.replace(draft, path)
        return
    # A folder cannot be swapped in one step: move the old one aside, then put it back if the new one fails.
    aside = staging / "previous"
    os.rename(path, aside)
    try:
        os.rename(draft, path)
    except BaseException:
        os.rename(aside, path)
        raise

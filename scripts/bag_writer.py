"""Write a ``Recording`` as a ROS 1 bag or a ROS 2 bag (sqlite3 or mcap storage).

The bag holds what a TurtleBot run holds, so it plays back in rviz or
Foxglove and reads back with ``scripts.bag2txt``: ``/odom``
(nav_msgs/Odometry), ``/scan`` (sensor_msgs/LaserScan), ``/tf`` (the
odometry pose as odom → base frame, one per odometry message) and
``/tf_static`` (base frame → each scan frame, latched). Every message is
stored at its header stamp.

The bag is written beside the target under a hidden temporary name and
renamed into place only when complete, so a failure never leaves half a bag.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag1 import Writer as Ros1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Ros2Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from mapping_assignment.course_log import SCAN_VALUE_FIELDS
from scripts.bag_errors import BagError, BagProblem
from scripts.recording import OdomSample, Recording, ScanSample

__all__ = [
    "IDENTITY_MOUNT",
    "LASER_SCAN",
    "ODOMETRY",
    "STORAGES",
    "TF_MESSAGE",
    "SensorMount",
    "Storage",
    "ros1_typestore",
    "ros2_typestore",
    "write_bag",
]

Storage = Literal["rosbag1", "sqlite3", "mcap"]
STORAGES: tuple[Storage, ...] = ("rosbag1", "sqlite3", "mcap")

ODOMETRY = "nav_msgs/msg/Odometry"
LASER_SCAN = "sensor_msgs/msg/LaserScan"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"

# Noetic's store in rosbags lacks tf2_msgs; this is the message's ROS 1 definition.
_TF_MESSAGE_ROS1_DEFINITION = "geometry_msgs/TransformStamped[] transforms\n"
# A ROS 2 bag stores a profile per topic; rosbag2 writes "infinite" durations this way.
_INFINITE = QosTime(2147483647, 4294967295)
# Bag format 8 is the oldest rosbags writes, so the one older ROS 2 tools are likeliest to read.
_ROS2_BAG_VERSION = 8
_MAX_SECONDS = {"rosbag1": 2**32 - 1, "sqlite3": 2**31 - 1, "mcap": 2**31 - 1}


class SensorMount(NamedTuple):
    """Where the laser sits on the robot: the base frame → scan frame transform."""

    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)  # x, y, z, w


IDENTITY_MOUNT = SensorMount()


class _Message(NamedTuple):
    stamp_ns: int
    topic: str
    message: Any


def ros1_typestore() -> Typestore:
    """Noetic's message types plus ``tf2_msgs/msg/TFMessage`` (a new store each call)."""
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg(_TF_MESSAGE_ROS1_DEFINITION, TF_MESSAGE))
    return store


def ros2_typestore() -> Typestore:
    """Humble's message types (a new store each call)."""
    return get_typestore(Stores.ROS2_HUMBLE)


def write_bag(
    path: str | os.PathLike[str],
    recording: Recording,
    storage: Storage,
    *,
    base_frame: str = "base_footprint",
    scan_mount: SensorMount = IDENTITY_MOUNT,
    odom_topic: str = "/odom",
    scan_topic: str = "/scan",
    overwrite: bool = False,
) -> None:
    """Write ``recording`` to ``path``: a ``.bag`` file for ``rosbag1``, a directory for the ROS 2 storages.

    ROS 1 headers carry the samples' seq; ROS 2 headers have none. ``/tf``
    links each odometry sample's frame to ``base_frame``; ``/tf_static``
    links ``base_frame`` to every scan frame through ``scan_mount``.
    Raises ``BagError``: ``EXISTS`` if ``path`` exists and ``overwrite`` is
    false, ``BAD_NAME`` unless only a ROS 1 bag's name ends in ``.bag``,
    ``BAD_RECORDING`` for a stamp the format cannot hold.
    """
    path = Path(path)
    if storage not in STORAGES:
        raise ValueError(f"storage {storage!r} is not one of {', '.join(STORAGES)}")
    if len({odom_topic, scan_topic, "/tf", "/tf_static"}) != 4:
        raise ValueError(
            f"odom_topic {odom_topic!r} and scan_topic {scan_topic!r} must differ from each other and tf's"
        )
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
    _check_stamps(path, recording, storage)
    ros1 = storage == "rosbag1"
    store = ros1_typestore() if ros1 else ros2_typestore()
    messages = _messages(store, recording, ros1, base_frame, scan_mount, odom_topic, scan_topic)
    topics = {odom_topic: ODOMETRY, scan_topic: LASER_SCAN, "/tf": TF_MESSAGE, "/tf_static": TF_MESSAGE}
    staging = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
    try:
        # Written under the final name so a ROS 2 bag's metadata names its storage file right.
        draft = staging / path.name
        if ros1:
            _write_ros1(draft, store, topics, messages)
        else:
            _write_ros2(draft, store, topics, messages, StoragePlugin[storage.upper()])
        _move_into_place(draft, path, staging, overwrite)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _check_stamps(path: Path, recording: Recording, storage: Storage) -> None:
    samples: list[OdomSample | ScanSample] = [*recording.odometry, *recording.scans]
    limit = (_MAX_SECONDS[storage] + 1) * 10**9
    for sample in samples:
        if not 0 <= sample.stamp_ns < limit:
            raise BagError(
                BagProblem.BAD_RECORDING,
                path,
                f"stamp {sample.stamp_ns} ns of {type(sample).__name__} seq {sample.seq} does not fit a "
                f"{storage} header (0 to {limit - 1} ns); shift the recording's stamps",
            )


def _messages(
    store: Typestore,
    recording: Recording,
    ros1: bool,
    base_frame: str,
    scan_mount: SensorMount,
    odom_topic: str,
    scan_topic: str,
) -> list[_Message]:
    """Every message of the bag in stamp order (on a tie: odometry, its tf, then the scan)."""
    build = _MessageBuilder(store, ros1)
    messages: list[_Message] = []
    for index, odom in enumerate(recording.odometry):
        messages.append(_Message(odom.stamp_ns, odom_topic, build.odometry(odom)))
        transform = build.transform(index, odom.stamp_ns, odom.frame, base_frame, odom.position, odom.orientation)
        messages.append(_Message(odom.stamp_ns, "/tf", build.tf_message([transform])))
    messages.extend(_Message(scan.stamp_ns, scan_topic, build.laser_scan(scan)) for scan in recording.scans)
    scan_frames = list(dict.fromkeys(scan.frame for scan in recording.scans))
    if scan_frames:
        first = min(message.stamp_ns for message in messages)
        mounts = [build.transform(0, first, base_frame, frame, *scan_mount) for frame in scan_frames]
        messages.insert(0, _Message(first, "/tf_static", build.tf_message(mounts)))
    return sorted(messages, key=lambda message: message.stamp_ns)


class _MessageBuilder:
    """Message objects of one type store; ROS 1 headers get a seq, ROS 2 ones cannot."""

    def __init__(self, store: Typestore, ros1: bool) -> None:
        self.types = store.types
        self.ros1 = ros1

    def header(self, seq: int, stamp_ns: int, frame: str) -> Any:
        sec, nanosec = divmod(stamp_ns, 10**9)
        stamp = self.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
        if self.ros1:
            return self.types["std_msgs/msg/Header"](seq=seq, stamp=stamp, frame_id=frame)
        return self.types["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    def vector3(self, values: Sequence[float]) -> Any:
        x, y, z = values
        return self.types["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def quaternion(self, values: Sequence[float]) -> Any:
        x, y, z, w = values
        return self.types["geometry_msgs/msg/Quaternion"](x=float(x), y=float(y), z=float(z), w=float(w))

    def odometry(self, odom: OdomSample) -> Any:
        t = self.types
        x, y, z = odom.position
        point = t["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z))
        pose = t["geometry_msgs/msg/Pose"](position=point, orientation=self.quaternion(odom.orientation))
        twist = t["geometry_msgs/msg/Twist"](linear=self.vector3(odom.linear), angular=self.vector3(odom.angular))
        return t[ODOMETRY](
            header=self.header(odom.seq, odom.stamp_ns, odom.frame),
            child_frame_id=odom.child_frame,
            pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
            twist=t["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
        )

    def laser_scan(self, scan: ScanSample) -> Any:
        return self.types[LASER_SCAN](
            header=self.header(scan.seq, scan.stamp_ns, scan.frame),
            **{name: float(getattr(scan, name)) for name in SCAN_VALUE_FIELDS},
            ranges=np.asarray(scan.ranges, dtype=np.float32),
            intensities=np.asarray(scan.intensities, dtype=np.float32),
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


def _write_ros1(draft: Path, store: Typestore, topics: dict[str, str], messages: list[_Message]) -> None:
    with Ros1Writer(draft) as writer:
        connections = {
            topic: writer.add_connection(topic, msgtype, typestore=store, latching=int(topic == "/tf_static"))
            for topic, msgtype in topics.items()
        }
        for message in messages:
            data = store.serialize_ros1(message.message, topics[message.topic])
            writer.write(connections[message.topic], message.stamp_ns, data)


def _qos(latched: bool) -> Qos:
    # Reliable publishers reach both reliable and best-effort subscribers; a
    # transient-local one hands its last message to late subscribers (static tf).
    return Qos(
        QosHistory.KEEP_LAST,
        1 if latched else 10,
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
        _INFINITE,
        _INFINITE,
        QosLiveliness.AUTOMATIC,
        _INFINITE,
        False,
    )


def _write_ros2(
    draft: Path, store: Typestore, topics: dict[str, str], messages: list[_Message], plugin: StoragePlugin
) -> None:
    with Ros2Writer(draft, version=_ROS2_BAG_VERSION, storage_plugin=plugin) as writer:
        connections = {
            topic: writer.add_connection(
                topic, msgtype, typestore=store, offered_qos_profiles=[_qos(latched=topic == "/tf_static")]
            )
            for topic, msgtype in topics.items()
        }
        for message in messages:
            data = store.serialize_cdr(message.message, topics[message.topic])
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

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
from pathlib import Path
from typing import NamedTuple

from mapkit.core.course_log import SCAN_VALUE_FIELDS
from mapping_assignment.ros_bag import (
    LASER_SCAN,
    ODOMETRY,
    STORAGES,
    TF_MESSAGE,
    BagMessage,
    BagTopic,
    MessageBuilder,
    Storage,
    TypeStore,
    check_bag_path,
    check_stamp,
    ros1_typestore,
    ros2_typestore,
    write_messages,
)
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


class SensorMount(NamedTuple):
    """Where the laser sits on the robot: the base frame → scan frame transform."""

    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)  # x, y, z, w


IDENTITY_MOUNT = SensorMount()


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
    if len({odom_topic, scan_topic, "/tf", "/tf_static"}) != 4:
        raise ValueError(
            f"odom_topic {odom_topic!r} and scan_topic {scan_topic!r} must differ from each other and tf's"
        )
    check_bag_path(path, storage, overwrite)
    samples: list[OdomSample | ScanSample] = [*recording.odometry, *recording.scans]
    for sample in samples:
        check_stamp(path, storage, sample.stamp_ns, f"{type(sample).__name__} seq {sample.seq}")
    ros1 = storage == "rosbag1"
    store = ros1_typestore() if ros1 else ros2_typestore()
    messages = _messages(store, recording, ros1, base_frame, scan_mount, odom_topic, scan_topic)
    topics = [
        BagTopic(odom_topic, ODOMETRY),
        BagTopic(scan_topic, LASER_SCAN),
        BagTopic("/tf", TF_MESSAGE),
        BagTopic("/tf_static", TF_MESSAGE, latched=True),
    ]
    write_messages(path, storage, store, topics, messages, overwrite)


def _messages(
    store: TypeStore,
    recording: Recording,
    ros1: bool,
    base_frame: str,
    scan_mount: SensorMount,
    odom_topic: str,
    scan_topic: str,
) -> list[BagMessage]:
    """Every message of the bag in stamp order (on a tie: odometry, its tf, then the scan)."""
    build = MessageBuilder(store, ros1)
    messages: list[BagMessage] = []
    for index, odom in enumerate(recording.odometry):
        odometry = build.odometry(
            odom.seq,
            odom.stamp_ns,
            odom.frame,
            odom.child_frame,
            odom.position,
            odom.orientation,
            odom.linear,
            odom.angular,
        )
        messages.append(BagMessage(odom.stamp_ns, odom_topic, odometry))
        transform = build.transform(index, odom.stamp_ns, odom.frame, base_frame, odom.position, odom.orientation)
        messages.append(BagMessage(odom.stamp_ns, "/tf", build.tf_message([transform])))
    for scan in recording.scans:
        values = [getattr(scan, name) for name in SCAN_VALUE_FIELDS]
        laser_scan = build.laser_scan(scan.seq, scan.stamp_ns, scan.frame, values, scan.ranges, scan.intensities)
        messages.append(BagMessage(scan.stamp_ns, scan_topic, laser_scan))
    scan_frames = list(dict.fromkeys(scan.frame for scan in recording.scans))
    if scan_frames:
        first = min(message.stamp_ns for message in messages)
        mounts = [build.transform(0, first, base_frame, frame, *scan_mount) for frame in scan_frames]
        messages.insert(0, BagMessage(first, "/tf_static", build.tf_message(mounts)))
    return sorted(messages, key=lambda message: message.stamp_ns)

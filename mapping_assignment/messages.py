"""Build the ROS messages a submission receives from one line of a log."""

from __future__ import annotations

from mapkit.core.course_log import ScanRecord

from .local.geometry_msgs import Point, Pose, PoseStamped, Quaternion
from .local.sensor_msgs import LaserScan
from .local.std_msgs import Header, Time

__all__ = ["pose_message", "scan_message"]


def pose_message(record: ScanRecord) -> PoseStamped:
    """The robot's odometry pose for ``record`` as a ``PoseStamped``."""
    header = Header(record.odom_seq, Time.from_nsec(record.odom_stamp_ns), record.odom_frame)
    return PoseStamped(header, Pose(Point(*record.position), Quaternion(*record.orientation)))


def scan_message(record: ScanRecord) -> LaserScan:
    """The laser scan for ``record``; ranges and intensities are lists of floats."""
    header = Header(record.scan_seq, Time.from_nsec(record.scan_stamp_ns), record.scan_frame)
    return LaserScan(header, *record.scan_values(), record.ranges.tolist(), record.intensities.tolist())

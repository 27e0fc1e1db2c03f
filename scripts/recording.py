"""A recorded run as its two message streams, and the course's pairing of them.

A bag holds odometry (about 30 Hz) and laser scans (about 10 Hz) as
separate topics; a course log holds one line per scan with the odometry
pose nearest to it in time. ``pair_scans`` turns the first into the second
with the course's rule: each scan takes the odometry message whose header
stamp is nearest its own, and is kept only if they are at most 10 ms apart.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from mapkit.core.course_log import ScanRecord

__all__ = ["MAX_PAIRING_GAP_NS", "OdomSample", "Recording", "ScanSample", "ScanValues", "pair_scans"]

MAX_PAIRING_GAP_NS = 10_000_000


class OdomSample(NamedTuple):
    """One ``nav_msgs/Odometry`` message (ROS 2 bags have no seq: use the index)."""

    seq: int
    stamp_ns: int
    frame: str  # header.frame_id, e.g. "odom"
    child_frame: str  # e.g. "base_footprint"
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]  # x, y, z, w
    linear: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angular: tuple[float, float, float] = (0.0, 0.0, 0.0)


class ScanSample(NamedTuple):
    """One sensor_msgs/LaserScan: the scan half of a ScanRecord, named as in the message.

    Every float is float32 in the message, and so are the arrays (the
    intensities are often empty). Its seven numbers are ScanRecord's, in
    its order (``SCAN_VALUE_FIELDS``), and so are ``ScanValues``':

    >>> from mapkit.core.course_log import SCAN_VALUE_FIELDS
    >>> ScanSample._fields[3:10] == ScanValues._fields == SCAN_VALUE_FIELDS
    True
    """

    seq: int
    stamp_ns: int
    frame: str  # e.g. "base_scan"
    angle_min: float
    angle_max: float
    angle_increment: float
    time_increment: float
    scan_time: float
    range_min: float
    range_max: float
    ranges: np.ndarray
    intensities: np.ndarray


class ScanValues(NamedTuple):
    """The seven numbers alone, angle_min to range_max: those every simulated scan carries, say."""

    angle_min: float
    angle_max: float
    angle_increment: float
    time_increment: float
    scan_time: float
    range_min: float
    range_max: float


class Recording(NamedTuple):
    odometry: Sequence[OdomSample]
    scans: Sequence[ScanSample]


def pair_scans(recording: Recording, max_gap_ns: int = MAX_PAIRING_GAP_NS) -> list[ScanRecord]:
    """The course log lines of ``recording``: scans in their order, each with its nearest odometry.

    On equal distance the earlier odometry message wins.

    >>> pose = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    >>> odom = [OdomSample(i, t, "odom", "base", *pose) for i, t in enumerate([0, 30, 60])]
    >>> scan = lambda t: ScanSample(0, t, "laser", 0, 1, 1, 0, 0, 0.1, 3, np.ones(2), np.empty(0))
    >>> scans = [scan(14), scan(15), scan(50), scan(99)]
    >>> [(r.scan_stamp_ns, r.odom_seq) for r in pair_scans(Recording(odom, scans), max_gap_ns=20)]
    [(14, 0), (15, 0), (50, 2)]
    """
    if not recording.odometry:
        return []
    stamps = np.array([sample.stamp_ns for sample in recording.odometry], dtype=np.int64)
    order = np.argsort(stamps, kind="stable")
    sorted_stamps = stamps[order]
    records: list[ScanRecord] = []
    for scan in recording.scans:
        after = int(np.searchsorted(sorted_stamps, scan.stamp_ns, side="left"))
        candidates = [i for i in (after - 1, after) if 0 <= i < len(sorted_stamps)]
        best = min(candidates, key=lambda i: (abs(int(sorted_stamps[i]) - scan.stamp_ns), i))
        if abs(int(sorted_stamps[best]) - scan.stamp_ns) > max_gap_ns:
            continue
        odom = recording.odometry[int(order[best])]
        records.append(
            ScanRecord(
                len(records) + 1,
                odom.seq,
                odom.stamp_ns,
                odom.frame,
                odom.position,
                odom.orientation,
                scan.seq,
                scan.stamp_ns,
                scan.frame,
                float(scan.angle_min),
                float(scan.angle_max),
                float(scan.angle_increment),
                float(scan.time_increment),
                float(scan.scan_time),
                float(scan.range_min),
                float(scan.range_max),
                np.asarray(scan.ranges, dtype=np.float64),
                np.asarray(scan.intensities, dtype=np.float64),
            )
        )
    return records

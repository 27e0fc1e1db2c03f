"""Write a simulated recording as the course's text log or as a bag."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Literal

from mapkit.core.course_log import format_record, write_log
from scripts.recording import Recording, pair_scans

from .errors import SimulatorError
from .scan_model import Mount

__all__ = ["BagStorage", "BagWriteError", "log_text", "write_recording_bag", "write_text_log"]

BagStorage = Literal["rosbag1", "sqlite3", "mcap"]


class BagWriteError(SimulatorError):
    """The bag writer refused or failed; the message starts with the bag's path and says what to do."""


def log_text(recording: Recording) -> str:
    """The course log of ``recording``: one line per paired scan."""
    return "".join(format_record(record) + "\n" for record in pair_scans(recording))


def write_text_log(path: str | os.PathLike[str], recording: Recording) -> int:
    """Write the course log atomically; returns the number of lines."""
    records = pair_scans(recording)
    write_log(Path(path), records)
    return len(records)


def write_recording_bag(
    path: str | os.PathLike[str], recording: Recording, storage: BagStorage, mount: Mount | None = None
) -> None:
    """Write ``recording`` as a ROS 1 bag (``"rosbag1"``, a ``.bag`` file) or a ROS 2 bag directory.

    ``mount`` is the laser's place on the robot (default: on the base), published on ``/tf_static``.
    Raises ``BagWriteError``, or ``ModuleNotFoundError`` when the kit's bag
    writer (or rosbags, which it needs) is not installed.
    """
    # Imported here so that the simulator and its text output work without the bag tools.
    from mapping_assignment.bag_errors import BagError
    from scripts.bag_writer import SensorMount, write_bag

    base_frame = recording.odometry[0].child_frame if recording.odometry else "base_footprint"
    mount = mount if mount is not None else Mount()
    half = mount.yaw / 2
    scan_mount = SensorMount((mount.x, mount.y, 0.0), (0.0, 0.0, math.sin(half), math.cos(half)))
    try:
        write_bag(Path(path), recording, storage, base_frame=base_frame, scan_mount=scan_mount)
    except BagError as error:
        raise BagWriteError(str(error)) from None

"""The course's cell values in ROS's conventions, as rviz2, Foxglove and nav2 read an OccupancyGrid.

The course stores unknown -1, free 0, occupied -2 and C-space -128. A ROS
map holds an occupancy probability in percent: free 0, occupied 100,
unknown -1. C-space becomes 99, costmap_2d's "inscribed" cost next to 100
"lethal": an obstacle to a planner, yet told apart from the walls in a
costmap colour scheme. Any other value a submission wrote is kept as it is.

>>> import numpy as np
>>> to_ros_values(np.array([[-1, 0, -2, -128, 7]], dtype=np.int8)).tolist()
[[-1, 0, 100, 99, 7]]
"""

from __future__ import annotations

from typing import Literal, get_args

import numpy as np

from mapkit.core.cells import C_SPACE, FREE, OCCUPIED, UNKNOWN

__all__ = [
    "CELL_VALUES",
    "ROS_C_SPACE",
    "ROS_FREE",
    "ROS_OCCUPIED",
    "ROS_UNKNOWN",
    "CellValues",
    "cells_in",
    "to_ros_values",
]

ROS_UNKNOWN, ROS_FREE, ROS_OCCUPIED, ROS_C_SPACE = -1, 0, 100, 99

# "ros": the conventions above; "course": the raw values, as the KTH node publishes them.
CellValues = Literal["ros", "course"]
CELL_VALUES: tuple[CellValues, ...] = get_args(CellValues)

_COURSE_TO_ROS = {UNKNOWN: ROS_UNKNOWN, FREE: ROS_FREE, OCCUPIED: ROS_OCCUPIED, C_SPACE: ROS_C_SPACE}


def _lookup_table() -> np.ndarray:
    """Indexed by an int8 value + 128: every value maps to itself but the course's four."""
    table = np.arange(-128, 128, dtype=np.int16)
    for course, ros in _COURSE_TO_ROS.items():
        table[course + 128] = ros
    return table.astype(np.int8)


_TABLE = _lookup_table()


def to_ros_values(cells: np.ndarray) -> np.ndarray:
    """``cells`` (int8, any shape) with the course's values replaced by ROS's, as a new array."""
    return _TABLE[np.asarray(cells, dtype=np.int8).astype(np.int16) + 128]


def cells_in(cells: np.ndarray, values: CellValues) -> np.ndarray:
    """``cells`` as ``values`` say: ROS's conventions (a new array) or the course's (``cells`` as int8)."""
    return to_ros_values(cells) if values == "ros" else np.asarray(cells, dtype=np.int8)

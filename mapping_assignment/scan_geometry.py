"""Where the robot and its beams are on the map, scan by scan, in cells: for drawing and for explaining.

Positions are in cell units from the map's corner, along the map's axes:
cell (x, y) covers ``x <= u < x + 1`` and ``y <= v < y + 1``. A beam runs
from the robot along ``bearing`` for ``reach`` cells (its range over the
map's resolution); ``used`` says whether the course's mapping uses it
(``range_min < range < range_max``, so never inf or nan). The floats are
numpy's, not the reference's exact sequence of operations: a beam ending
within a rounding error of a cell's edge may be placed in its neighbour.

>>> from mapkit.core import case, course_log
>>> pose = "3, 9, odom, 2.0, 1.0, 0, 0, 0, 0, 1"
>>> beams = "4, 11, laser, 0, 6.28, 1.5707963, 0, 0, 0.1, 3.5, [2.0 nan 0.05 0.5]"
>>> records = course_log.parse_log_text(f"{pose}; {beams}")
>>> geometry = scan_geometry(records, case.MapParams("odom", 0.5, 12, 8, 0.0, 0.0, 0.0, 1))
>>> float(geometry.robot_x[0]), float(geometry.robot_y[0]), geometry.reach.tolist(), geometry.used.tolist()
(4.0, 2.0, [4.0, nan, 0.1, 1.0], [True, False, False, True])
>>> beam_at_cell(geometry, 0, 8, 2), beam_at_cell(geometry, 0, 6, 2)
(BeamAtCell(beam=0, ends=True, used=True, distance=2.0), BeamAtCell(beam=0, ends=False, used=True, distance=2.0))
>>> beam_at_cell(geometry, 0, 1, 2) is None
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from mapkit.core.case import MapParams
from mapkit.core.course_log import ScanRecord

__all__ = ["NEAR_CELLS", "BeamAtCell", "ScanGeometry", "beam_at_cell", "scan_geometry"]

# A beam's line passes through a cell when it comes this close to the cell's
# corner point, in cells: the walk from cell to cell follows the line through
# the robot's and the end's cell numbers, within half a cell on either axis.
NEAR_CELLS = 0.75


class ScanGeometry(NamedTuple):
    robot_x: np.ndarray  # float64 [scans]
    robot_y: np.ndarray
    heading: np.ndarray  # [scans] the robot's heading along the map's axes, radians
    range_min: np.ndarray  # [scans] metres, as the log gives them
    range_max: np.ndarray
    max_reach: np.ndarray  # [scans] range_max in cells
    beam_starts: np.ndarray  # int64 [scans + 1]: scan s has beams beam_starts[s]:beam_starts[s + 1], in log order
    bearing: np.ndarray  # float64 [beams] along the map's axes
    distance: np.ndarray  # [beams] the reading in metres, as the log gives it
    reach: np.ndarray  # [beams] cells; nan when the reading is not finite
    used: np.ndarray  # bool [beams]


class BeamAtCell(NamedTuple):
    """The beam of a scan that ends in a cell, or passes closest through it."""

    beam: int  # its index in the scan's ranges
    ends: bool  # it ends in the cell (else it passes through)
    used: bool  # the course's mapping uses it
    distance: float  # its reading in metres


def _yaw(orientation: tuple[float, float, float, float]) -> float:
    x, y, z, w = orientation
    sine, cosine = 2 * (w * z + x * y), 1 - 2 * (y * y + z * z)
    return math.atan2(sine, cosine)


def scan_geometry(records: Sequence[ScanRecord], params: MapParams) -> ScanGeometry:
    """The robot and every beam of ``records`` on the map ``params`` describes."""
    turn = -params.origin_yaw
    cos_turn, sin_turn = math.cos(turn), math.sin(turn)
    dx = np.array([record.position[0] - params.origin_x for record in records], dtype=np.float64)
    dy = np.array([record.position[1] - params.origin_y for record in records], dtype=np.float64)
    robot_x = (dx * cos_turn - dy * sin_turn) / params.resolution
    robot_y = (dx * sin_turn + dy * cos_turn) / params.resolution
    heading = np.array([_yaw(record.orientation) + turn for record in records], dtype=np.float64)
    counts = np.fromiter((len(record.ranges) for record in records), dtype=np.int64, count=len(records))
    beam_starts = np.zeros(len(records) + 1, dtype=np.int64)
    beam_starts[1:] = np.cumsum(counts)
    scan_of_beam = np.repeat(np.arange(len(records)), counts)
    index = np.arange(int(beam_starts[-1])) - beam_starts[scan_of_beam]
    first = np.array([record.angle_min for record in records], dtype=np.float64)
    step = np.array([record.angle_increment for record in records], dtype=np.float64)
    bearing = heading[scan_of_beam] + first[scan_of_beam] + index * step[scan_of_beam]
    parts = [np.asarray(record.ranges, dtype=np.float64).reshape(-1) for record in records]
    distance = np.concatenate(parts) if parts else np.empty(0)
    range_min = np.array([record.range_min for record in records], dtype=np.float64)
    range_max = np.array([record.range_max for record in records], dtype=np.float64)
    with np.errstate(invalid="ignore"):
        used = (range_min[scan_of_beam] < distance) & (distance < range_max[scan_of_beam])
    reach = np.where(np.isfinite(distance), distance / params.resolution, np.nan)
    max_reach = range_max / params.resolution
    return ScanGeometry(
        robot_x, robot_y, heading, range_min, range_max, max_reach, beam_starts, bearing, distance, reach, used
    )


def beam_at_cell(geometry: ScanGeometry, scan: int, x: int, y: int) -> BeamAtCell | None:
    """The beam of ``scan`` that ends in cell (x, y), or whose line passes closest through it; ``None`` if none.

    Beams the course's mapping uses come first; among beams ending in the
    cell the first one, among those passing through it the closest. A cell
    is passed through when a beam's line from the robot's cell to its end
    cell comes within ``NEAR_CELLS`` of the cell's corner point.
    """
    beams = slice(int(geometry.beam_starts[scan]), int(geometry.beam_starts[scan + 1]))
    reach, bearing, used = geometry.reach[beams], geometry.bearing[beams], geometry.used[beams]
    known = np.isfinite(reach)
    if not known.any():
        return None
    start_x, start_y = math.trunc(geometry.robot_x[scan]), math.trunc(geometry.robot_y[scan])
    safe = np.where(known, reach, 0.0)
    end_x = np.trunc(geometry.robot_x[scan] + safe * np.cos(bearing))
    end_y = np.trunc(geometry.robot_y[scan] + safe * np.sin(bearing))
    ends = known & (end_x == x) & (end_y == y)
    # Distance from the cell's corner point to each segment from the robot's cell to the end cell.
    along_x, along_y = end_x - start_x, end_y - start_y
    length = along_x * along_x + along_y * along_y
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.clip(((x - start_x) * along_x + (y - start_y) * along_y) / length, 0.0, 1.0)
    share = np.where(length > 0, share, 0.0)
    gap = np.hypot(start_x + share * along_x - x, start_y + share * along_y - y)
    near = known & ~ends & (gap <= NEAR_CELLS)
    for wanted, closest in ((ends & used, False), (near & used, True), (ends, False), (near, True)):
        candidates = np.flatnonzero(wanted)
        if candidates.size:
            beam = int(candidates[np.argmin(gap[candidates])]) if closest else int(candidates[0])
            return BeamAtCell(beam, bool(ends[beam]), bool(used[beam]), float(geometry.distance[beams][beam]))
    return None

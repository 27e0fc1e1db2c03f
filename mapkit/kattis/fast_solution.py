"""The reference solution, vectorized, behind the course's API: the package's quick model answer.

``class Mapping`` here does what ``mapkit/reference/mapping.py`` does, scan by
scan, with ``mapkit.reference.fast``'s numpy primitives: the same cells in
the same order, so the same maps and the same update rectangles, some
twenty times faster. The builder uses it to write the answer files (its
report on every case) and ships it as ``submissions/accepted/fast_reference``
(with a copy of ``mapkit/reference/fast.py``), and its E-level copy, which
only marks the end cells, as ``submissions/partially_accepted/e_level``.

It is staff code, not an example for students: to stay quick it writes the
GridMap's cells array directly where it can, instead of ``grid_map[x, y]``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mapkit.core.case import MapParams
from mapkit.core.cells import FREE, OCCUPIED
from mapkit.core.course_log import ScanRecord
from mapkit.reference.fast import beam_end_cells, inflate, trace_beams
from mapping_assignment.local.map_msgs import OccupancyGridUpdate

__all__ = ["SOLVED_LEVEL", "Mapping"]

# "C": free cells, occupied cells and updates; "E": occupied cells only. The
# builder writes the E-level copy by changing this line.
SOLVED_LEVEL = "C"
_CELLS_ATTRIBUTE = "_GridMap__cells"  # GridMap's private array, as name mangling spells it


def _scan_record(pose: Any, scan: Any) -> ScanRecord:
    """The one log line the messages came from, as far as the mapping needs it."""
    position, orientation = pose.pose.position, pose.pose.orientation
    return ScanRecord(
        line=0,
        odom_seq=pose.header.seq,
        odom_stamp_ns=0,
        odom_frame=pose.header.frame_id,
        position=(position.x, position.y, position.z),
        orientation=(orientation.x, orientation.y, orientation.z, orientation.w),
        scan_seq=scan.header.seq,
        scan_stamp_ns=0,
        scan_frame=scan.header.frame_id,
        angle_min=scan.angle_min,
        angle_max=scan.angle_max,
        angle_increment=scan.angle_increment,
        time_increment=scan.time_increment,
        scan_time=scan.scan_time,
        range_min=scan.range_min,
        range_max=scan.range_max,
        ranges=np.asarray(scan.ranges, dtype=np.float64),
        intensities=np.empty(0),
    )


def _write(grid_map: Any, xs: np.ndarray, ys: np.ndarray, value: int) -> None:
    cells = getattr(grid_map, _CELLS_ATTRIBUTE, None)
    if isinstance(cells, np.ndarray):
        cells[ys, xs] = value
        return
    for x, y in zip(xs.tolist(), ys.tolist(), strict=True):
        grid_map[x, y] = value


class Mapping:
    """The course's ``Mapping`` API; see ``mapkit/reference/mapping.py`` for what each method does."""

    def __init__(
        self,
        unknown_space: Any,
        free_space: Any,
        c_space: Any,
        occupied_space: Any,
        radius: int,
        optional: Any = None,
    ) -> None:
        if (int(free_space), int(occupied_space)) != (FREE, OCCUPIED):
            raise ValueError(f"expected the kit's cell values, got free {free_space}, occupied {occupied_space}")
        self.unknown_space = unknown_space
        self.free_space = free_space
        self.c_space = c_space
        self.occupied_space = occupied_space
        self.radius = radius
        self.optional = optional

    def _params(self, grid_map: Any) -> MapParams:
        origin = grid_map.get_origin().position
        return MapParams(
            grid_map.get_frame_id(),
            grid_map.get_resolution(),
            grid_map.get_width(),
            grid_map.get_height(),
            origin.x,
            origin.y,
            grid_map.get_origin_yaw(),
            self.radius,
        )

    def update_map(self, grid_map: Any, pose: Any, scan: Any) -> tuple[Any, OccupancyGridUpdate]:
        params = self._params(grid_map)
        width, height = params.width, params.height
        ends = beam_end_cells([_scan_record(pose, scan)], params)
        end_inside = (ends.end_x >= 0) & (ends.end_x < width) & (ends.end_y >= 0) & (ends.end_y < height)
        written_x, written_y = [ends.end_x[end_inside]], [ends.end_y[end_inside]]
        if SOLVED_LEVEL == "C":
            beams = ends.end_x.size
            walk = trace_beams(np.repeat(ends.robot_x, beams), np.repeat(ends.robot_y, beams), ends.end_x, ends.end_y)
            free = walk.recorded & (walk.x >= 0) & (walk.x < width) & (walk.y >= 0) & (walk.y < height)
            free_x, free_y = walk.x[free].astype(np.int64), walk.y[free].astype(np.int64)
            # Every free cell first, then the end cells: a beam never clears a wall another beam just found.
            _write(grid_map, free_x, free_y, FREE)
            written_x.append(free_x)
            written_y.append(free_y)
        _write(grid_map, written_x[0], written_y[0], OCCUPIED)

        update = OccupancyGridUpdate()
        update.header.frame_id = grid_map.get_frame_id()
        all_x, all_y = np.concatenate(written_x), np.concatenate(written_y)
        if all_x.size:
            min_x, max_x, min_y, max_y = int(all_x.min()), int(all_x.max()), int(all_y.min()), int(all_y.max())
            update.x, update.y = min_x, min_y
            update.width, update.height = max_x - min_x + 1, max_y - min_y + 1
            update.data = grid_map.cells()[min_y : max_y + 1, min_x : max_x + 1].reshape(-1)
        return grid_map, update

    def inflate_map(self, grid_map: Any) -> Any:
        inflated = inflate(grid_map.cells(), self.radius)
        cells = getattr(grid_map, _CELLS_ATTRIBUTE, None)
        if isinstance(cells, np.ndarray):
            cells[...] = inflated
            return grid_map
        changed_y, changed_x = np.nonzero(inflated != grid_map.cells())
        for x, y in zip(changed_x.tolist(), changed_y.tolist(), strict=True):
            grid_map[x, y] = inflated[y, x]
        return grid_map

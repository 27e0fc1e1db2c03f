"""A course-API ``mapping.py`` vectorized with numpy: the model student of the bench and of the mistake catalogue.

Never imported: ``bench.class_fixture`` and ``mapkit.reference.catalogue`` read this
file as text, change one exact snippet of it (a typical bug, or a mistake of
the catalogue) and hand the copies to the grader, which loads them like any
submission (hence the course's import names below). Each step a student gets
wrong is written on lines of its own, so a mistake is one replacement.

It keeps its own numpy copy of the map, computes each scan's cells with array
operations and writes to the ``GridMap`` only the cells whose value changes,
through ``grid_map[x, y]`` as the course's API allows. The course's raytrace is
a walk of ``dx + dy`` unit moves; move ``i`` along x comes before move ``j``
along y exactly when ``(2i + 1)·dy < (2j + 1)·dx``, so the cell each move
starts from is known in closed form, and a tie is where the walk records an
extra cell one step ahead in x. The floats are computed with the reference's
operations in its order (``math.cos``, truncation by ``int()``), so the maps
are the reference's bit for bit.
"""

from math import atan2, cos, sin

import numpy as np
from local.map_msgs import OccupancyGridUpdate


def as_cells(offsets):
    """``int()`` of every offset (in cells): truncation toward zero, and int()'s error on nan or inf."""
    finite = np.isfinite(offsets)
    if not finite.all():
        int(offsets[~finite][0])  # raises as the course's int() does: ValueError for nan, OverflowError for inf
    return np.trunc(offsets).astype(np.int64)


class Mapping:
    def __init__(self, unknown_space, free_space, c_space, occupied_space, radius, optional=None):
        self.unknown_space = unknown_space
        self.free_space = free_space
        self.c_space = c_space
        self.occupied_space = occupied_space
        self.radius = radius
        self.optional = optional
        self.grid_map = None  # the map the cells below mirror
        self.cells = None  # int8 [y, x]

    def get_yaw(self, q):
        return atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))

    def mirror(self, grid_map):
        # The runner hands back the map update_map returned; anything else is read afresh.
        if grid_map is not self.grid_map:
            self.grid_map = grid_map
            self.cells = grid_map.cells()
        return self.cells

    def world_to_cell(self, grid_map, x, y):
        origin = grid_map.get_origin()
        origin_yaw = self.get_yaw(origin.orientation)
        resolution = grid_map.get_resolution()
        dx = x - origin.position.x
        dy = y - origin.position.y
        map_x = dx * cos(-origin_yaw) - dy * sin(-origin_yaw)
        map_y = dx * sin(-origin_yaw) + dy * cos(-origin_yaw)
        return as_cells(map_x / resolution), as_cells(map_y / resolution)

    def beam_ends(self, grid_map, pose, scan):
        """The robot's cell, and the end cell of every beam that hit something, in beam order."""
        robot_x = pose.pose.position.x
        robot_y = pose.pose.position.y
        robot_yaw = self.get_yaw(pose.pose.orientation)
        ranges = np.asarray(scan.ranges, dtype=np.float64)
        beams = np.arange(ranges.size)
        used = (scan.range_min < ranges) & (ranges < scan.range_max)
        beams, ranges = beams[used], ranges[used]
        bearings = (robot_yaw + scan.angle_min + beams.astype(np.float64) * scan.angle_increment).tolist()
        # math, not numpy: numpy's cos and sin may differ in the last bit, which can move a cell.
        cos_b = np.array([cos(b) for b in bearings], dtype=np.float64)
        sin_b = np.array([sin(b) for b in bearings], dtype=np.float64)
        hit_x = robot_x + ranges * cos_b
        hit_y = robot_y + ranges * sin_b
        robot = self.world_to_cell(grid_map, np.array([robot_x]), np.array([robot_y]))
        end_x, end_y = self.world_to_cell(grid_map, hit_x, hit_y)
        return int(robot[0][0]), int(robot[1][0]), end_x, end_y

    def traversed(self, start_x, start_y, end_x, end_y):
        """Every cell the course's raytrace records on the beams from the start to each end, and its beam."""
        dx = np.abs(end_x - start_x)
        dy = np.abs(end_y - start_y)
        step_x = np.where(end_x > start_x, 1, -1)
        step_y = np.where(end_y > start_y, 1, -1)
        beams = np.arange(dx.size)
        # The cell each x-move starts from: y has made every move whose turn came no later.
        of_x = np.repeat(beams, dx)
        i = np.arange(of_x.size) - np.repeat(np.cumsum(dx) - dx, dx)
        dx_i, dy_i = dx[of_x], dy[of_x]
        j_before = ((2 * i + 1) * dy_i + dx_i) // (2 * dx_i)
        x_cells = [start_x + step_x[of_x] * i, start_y + step_y[of_x] * j_before]
        # The cell each y-move starts from: x has made every move whose turn came strictly earlier.
        of_y = np.repeat(beams, dy)
        j = np.arange(of_y.size) - np.repeat(np.cumsum(dy) - dy, dy)
        dx_j, dy_j = dx[of_y], dy[of_y]
        i_before = ((2 * j + 1) * dx_j + dy_j - 1) // (2 * dy_j)
        y_cells = [start_x + step_x[of_y] * i_before, start_y + step_y[of_y] * j]
        # An exact tie: the walk also records the cell one x-move ahead.
        tie = (2 * i_before + 1) * dy_j == (2 * j + 1) * dx_j
        tie_cells = [y_cells[0][tie] + step_x[of_y][tie], y_cells[1][tie]]
        cells_x = np.concatenate((x_cells[0], y_cells[0], tie_cells[0]))
        cells_y = np.concatenate((x_cells[1], y_cells[1], tie_cells[1]))
        return cells_x, cells_y, np.concatenate((of_x, of_y, of_y[tie]))

    def is_in_bounds(self, grid_map, x, y):
        return (0 <= x) & (x < grid_map.get_width()) & (0 <= y) & (y < grid_map.get_height())

    def update_map(self, grid_map, pose, scan):
        cells = self.mirror(grid_map)
        robot_x, robot_y, end_x, end_y = self.beam_ends(grid_map, pose, scan)
        end_beam = np.arange(end_x.size)
        free_x, free_y, free_beam = self.traversed(robot_x, robot_y, end_x, end_y)
        inside = self.is_in_bounds(grid_map, free_x, free_y)
        free_x, free_y, free_beam = free_x[inside], free_y[inside], free_beam[inside]
        inside = self.is_in_bounds(grid_map, end_x, end_y)
        end_x, end_y, end_beam = end_x[inside], end_y[inside], end_beam[inside]

        update = OccupancyGridUpdate()
        update.header.frame_id = grid_map.get_frame_id()
        written_x = np.concatenate((free_x, end_x))
        written_y = np.concatenate((free_y, end_y))
        if written_x.size == 0:
            return grid_map, update
        before = cells[written_y, written_x]
        cells[free_y, free_x] = self.free_space
        cells[end_y, end_x] = self.occupied_space
        # Only cells this scan wrote can have changed; one written twice is copied twice, harmlessly.
        changed = np.flatnonzero(cells[written_y, written_x] != before)
        self.write_cells(grid_map, written_x[changed], written_y[changed], cells)
        min_x, max_x = int(written_x.min()), int(written_x.max())
        min_y, max_y = int(written_y.min()), int(written_y.max())
        update.x = min_x
        update.y = min_y
        update.width = max_x - min_x + 1
        update.height = max_y - min_y + 1
        update.data = cells[min_y : max_y + 1, min_x : max_x + 1].reshape(-1).copy()
        return grid_map, update

    def write_cells(self, grid_map, xs, ys, cells):
        """Copy the cells (xs, ys) of the array ``cells`` to the GridMap."""
        values = cells[ys, xs].tolist()
        for x, y, value in zip(xs.tolist(), ys.tolist(), values, strict=True):
            grid_map[x, y] = value

    def inflate_map(self, grid_map):
        cells = grid_map.cells()
        height, width = grid_map.get_height(), grid_map.get_width()
        obstacles = cells == self.occupied_space
        near = np.zeros_like(obstacles)
        radius = self.radius
        for dy in range(-radius, radius + 1):
            for dx in range(-radius, radius + 1):
                if dx * dx + dy * dy > radius * radius:
                    continue
                # near[y + dy, x + dx] |= obstacles[y, x], cut to the map.
                near[max(dy, 0) : height + min(dy, 0), max(dx, 0) : width + min(dx, 0)] |= obstacles[
                    max(-dy, 0) : height + min(-dy, 0), max(-dx, 0) : width + min(-dx, 0)
                ]
        ys, xs = np.nonzero(near & ~obstacles & (cells != self.c_space))
        cells[ys, xs] = self.c_space
        self.write_cells(grid_map, xs, ys, cells)
        return grid_map

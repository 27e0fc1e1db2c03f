#!/usr/bin/env python3
"""
    # B. Student
    # 20000202-5678
    # bstudent@kth.se

A solution with the noise level, written the way a student would: the
course's E/C Mapping in plain Python, and a CountingMapping that counts hits
and misses per cell in numpy arrays, using the course's raytrace. The tests
run it unmodified, and its one-hit variant by changing OCCUPIED_AT.
"""

# Python standard library
from math import atan2, cos, sin

# Numpy
import numpy as np

# "Local version" of ROS messages
from local.geometry_msgs import PoseStamped, Quaternion
from local.sensor_msgs import LaserScan
from local.map_msgs import OccupancyGridUpdate

from grid_map import GridMap


class Mapping:
    def __init__(self, unknown_space, free_space, c_space, occupied_space,
                 radius, optional=None):
        self.unknown_space = unknown_space
        self.free_space = free_space
        self.c_space = c_space
        self.occupied_space = occupied_space
        self.allowed_values_in_map = {"self.unknown_space": self.unknown_space,
                                      "self.free_space": self.free_space,
                                      "self.c_space": self.c_space,
                                      "self.occupied_space": self.occupied_space}
        self.radius = radius
        self.__optional = optional

    def get_yaw(self, q):
        return atan2(2 * (q.w * q.z + q.x * q.y),
                     1 - 2 * (q.y * q.y + q.z * q.z))

    def raytrace(self, start, end):
        (start_x, start_y) = start
        (end_x, end_y) = end
        x = start_x
        y = start_y
        (dx, dy) = (abs(end_x - start_x), abs(end_y - start_y))
        n = dx + dy
        x_inc = 1
        if end_x <= start_x:
            x_inc = -1
        y_inc = 1
        if end_y <= start_y:
            y_inc = -1
        error = dx - dy
        dx *= 2
        dy *= 2

        traversed = []
        for i in range(0, int(n)):
            traversed.append((int(x), int(y)))

            if error > 0:
                x += x_inc
                error -= dy
            else:
                if error == 0:
                    traversed.append((int(x + x_inc), int(y)))
                y += y_inc
                error += dx

        return traversed

    def add_to_map(self, grid_map, x, y, value):
        if value not in self.allowed_values_in_map.values():
            raise Exception("{0} is not an allowed value to be added to the map. "
                            .format(value) + "Allowed values are: {0}. "
                            .format(self.allowed_values_in_map.keys()) +
                            "Which can be found in the '__init__' function.")

        if self.is_in_bounds(grid_map, x, y):
            grid_map[x, y] = value
            return True
        return False

    def is_in_bounds(self, grid_map, x, y):
        if x >= 0 and x < grid_map.get_width():
            if y >= 0 and y < grid_map.get_height():
                return True
        return False

    def beams(self, grid_map, pose, scan):
        """The robot's cell and the end cell of every beam to use."""
        robot_yaw = self.get_yaw(pose.pose.orientation)
        origin = grid_map.get_origin()
        resolution = grid_map.get_resolution()
        px = pose.pose.position.x
        py = pose.pose.position.y
        robot = (int((px - origin.position.x) / resolution),
                 int((py - origin.position.y) / resolution))
        ends = []
        for i in range(len(scan.ranges)):
            r = scan.ranges[i]
            if not scan.range_min < r < scan.range_max:
                continue
            angle = robot_yaw + scan.angle_min + i * scan.angle_increment
            x = px + r * cos(angle)
            y = py + r * sin(angle)
            ends.append((int((x - origin.position.x) / resolution),
                         int((y - origin.position.y) / resolution)))
        return robot, ends

    def update_map(self, grid_map, pose, scan):
        robot, ends = self.beams(grid_map, pose, scan)
        written = []
        for end in ends:
            for (x, y) in self.raytrace(robot, end):
                if self.add_to_map(grid_map, x, y, self.free_space):
                    written.append((x, y))
        for (x, y) in ends:
            if self.add_to_map(grid_map, x, y, self.occupied_space):
                written.append((x, y))

        update = OccupancyGridUpdate()
        if written:
            xs = [c[0] for c in written]
            ys = [c[1] for c in written]
            update.x = min(xs)
            update.y = min(ys)
            update.width = max(xs) - min(xs) + 1
            update.height = max(ys) - min(ys) + 1
            update.data = []
            for y in range(update.y, update.y + update.height):
                for x in range(update.x, update.x + update.width):
                    update.data.append(grid_map[x, y])
        return grid_map, update

    def inflate_map(self, grid_map):
        cells = np.array(grid_map.to_message().data).reshape(grid_map.get_height(), grid_map.get_width())
        for y, x in np.argwhere(cells == self.occupied_space):
            for dx in range(-self.radius, self.radius + 1):
                for dy in range(-self.radius, self.radius + 1):
                    if dx * dx + dy * dy > self.radius * self.radius:
                        continue
                    if not self.is_in_bounds(grid_map, x + dx, y + dy):
                        continue
                    if grid_map[x + dx, y + dy] != self.occupied_space:
                        self.add_to_map(grid_map, x + dx, y + dy, self.c_space)
        return grid_map


class CountingMapping(Mapping):
    # A hit is worth six misses: a noisy wall's cell is passed through by the
    # beams that read long about as often as the others end in it.
    HIT = 6
    MISS = 1
    OCCUPIED_AT = 12
    FREE_AT = -1

    def __init__(self, unknown_space, free_space, c_space, occupied_space,
                 radius, optional=None):
        super().__init__(unknown_space, free_space, c_space, occupied_space,
                         radius, optional)
        self.counts = None
        self.cells = None  # my copy of the map, to slice the update from

    def update_map(self, grid_map, pose, scan):
        width, height = grid_map.get_width(), grid_map.get_height()
        if self.counts is None:
            self.counts = np.zeros((height, width), dtype=np.int64)
            self.cells = np.full((height, width), self.unknown_space, dtype=np.int8)

        robot, ends = self.beams(grid_map, pose, scan)
        passed = []
        for end in ends:
            passed.extend(self.raytrace(robot, end))

        hits = np.array(ends, dtype=np.int64).reshape(-1, 2)
        misses = np.array(passed, dtype=np.int64).reshape(-1, 2)
        for cells, step in ((hits, self.HIT), (misses, -self.MISS)):
            inside = (cells[:, 0] >= 0) & (cells[:, 0] < width) & (cells[:, 1] >= 0) & (cells[:, 1] < height)
            cells = cells[inside]
            np.add.at(self.counts, (cells[:, 1], cells[:, 0]), step)

        seen = np.concatenate([hits, misses])
        inside = (seen[:, 0] >= 0) & (seen[:, 0] < width) & (seen[:, 1] >= 0) & (seen[:, 1] < height)
        seen = np.unique(seen[inside], axis=0)
        update = OccupancyGridUpdate()
        if len(seen) == 0:
            return grid_map, update

        xs, ys = seen[:, 0], seen[:, 1]
        counts = self.counts[ys, xs]
        values = np.full(len(seen), self.unknown_space, dtype=np.int8)
        values[counts <= self.FREE_AT] = self.free_space
        values[counts >= self.OCCUPIED_AT] = self.occupied_space
        changed = values != self.cells[ys, xs]
        for x, y, value in zip(xs[changed], ys[changed], values[changed]):
            grid_map[int(x), int(y)] = value
        self.cells[ys, xs] = values

        update.x = int(xs.min())
        update.y = int(ys.min())
        update.width = int(xs.max()) - update.x + 1
        update.height = int(ys.max()) - update.y + 1
        rows = self.cells[update.y:update.y + update.height, update.x:update.x + update.width]
        update.data = rows.ravel().tolist()
        return grid_map, update

"""Occupancy grid mapping: the reference solution (the model answer).

It builds the map from the robot's odometry pose and its laser scans:

* E level: the cell where each beam ends is occupied.
* C level: the cells each beam passes through are free, the end cells are
  occupied (after all free cells of the scan, so a beam never clears a
  wall another beam of the same scan just found), every scan reports the
  rectangle of cells it wrote, and ``inflate_map`` grows every obstacle by
  the robot's radius into C-space.

Pass ``optional="E"`` to build the E-level map only.
"""

from math import atan2, cos, sin

from local.map_msgs import OccupancyGridUpdate


class Mapping:
    def __init__(self, unknown_space, free_space, c_space, occupied_space, radius, optional=None):
        self.unknown_space = unknown_space
        self.free_space = free_space
        self.c_space = c_space
        self.occupied_space = occupied_space
        self.allowed_values_in_map = {
            "self.unknown_space": self.unknown_space,
            "self.free_space": self.free_space,
            "self.c_space": self.c_space,
            "self.occupied_space": self.occupied_space,
        }
        self.radius = radius
        self.__optional = optional

    def get_yaw(self, q):
        """The rotation about z of the quaternion ``q``."""
        return atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))

    def raytrace(self, start, end):
        """The cells from ``start`` towards ``end``: start included, end excluded."""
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
        for _ in range(0, int(n)):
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
        """Set cell (x, y) to ``value`` if it is in the map; True if it was set."""
        if value not in self.allowed_values_in_map.values():
            raise Exception(
                "{0} is not an allowed value to be added to the map. ".format(value)
                + "Allowed values are: {0}. ".format(", ".join(self.allowed_values_in_map.keys()))
                + "Which can be found in the '__init__' function."
            )

        if self.is_in_bounds(grid_map, x, y):
            grid_map[x, y] = value
            return True
        return False

    def is_in_bounds(self, grid_map, x, y):
        """True if cell (x, y) is inside the map."""
        return 0 <= x < grid_map.get_width() and 0 <= y < grid_map.get_height()

    def world_to_cell(self, grid_map, x, y):
        """The cell that holds the point (x, y) of the map's frame."""
        origin = grid_map.get_origin()
        origin_yaw = self.get_yaw(origin.orientation)
        resolution = grid_map.get_resolution()
        # Express the point relative to the map's corner, in the map's axes.
        dx = x - origin.position.x
        dy = y - origin.position.y
        map_x = dx * cos(-origin_yaw) - dy * sin(-origin_yaw)
        map_y = dx * sin(-origin_yaw) + dy * cos(-origin_yaw)
        # int() truncates towards zero, as the course's maps do.
        return int(map_x / resolution), int(map_y / resolution)

    def update_map(self, grid_map, pose, scan):
        """Add one scan, taken at ``pose``, to the map.

        Returns the map and an ``OccupancyGridUpdate`` holding the
        smallest rectangle that contains every cell this scan wrote.
        """
        robot_x = pose.pose.position.x
        robot_y = pose.pose.position.y
        robot_yaw = self.get_yaw(pose.pose.orientation)
        robot_cell = self.world_to_cell(grid_map, robot_x, robot_y)
        e_level_only = self.__optional == "E"

        # Where each beam that hit something ends, in cells.
        end_cells = []
        for i, distance in enumerate(scan.ranges):
            if not scan.range_min < distance < scan.range_max:
                continue  # no return (inf, nan) or out of the sensor's range
            bearing = robot_yaw + scan.angle_min + i * scan.angle_increment
            hit_x = robot_x + distance * cos(bearing)
            hit_y = robot_y + distance * sin(bearing)
            end_cells.append(self.world_to_cell(grid_map, hit_x, hit_y))

        written = []
        if not e_level_only:
            for end_cell in end_cells:
                for x, y in self.raytrace(robot_cell, end_cell):
                    if self.add_to_map(grid_map, x, y, self.free_space):
                        written.append((x, y))
        for x, y in end_cells:
            if self.add_to_map(grid_map, x, y, self.occupied_space):
                written.append((x, y))

        update = OccupancyGridUpdate()
        update.header.frame_id = grid_map.get_frame_id()
        if written:
            min_x = min(x for x, _ in written)
            max_x = max(x for x, _ in written)
            min_y = min(y for _, y in written)
            max_y = max(y for _, y in written)
            update.x = min_x
            update.y = min_y
            update.width = max_x - min_x + 1
            update.height = max_y - min_y + 1
            update.data = [grid_map[x, y] for y in range(min_y, max_y + 1) for x in range(min_x, max_x + 1)]
        return grid_map, update

    def inflate_map(self, grid_map):
        """Mark every cell within ``radius`` cells of an obstacle as C-space.

        Occupied cells stay occupied; the distance is Euclidean, in cells.
        """
        width = grid_map.get_width()
        height = grid_map.get_height()
        obstacles = [(x, y) for x in range(width) for y in range(height) if grid_map[x, y] == self.occupied_space]
        disc = [
            (dx, dy)
            for dx in range(-self.radius, self.radius + 1)
            for dy in range(-self.radius, self.radius + 1)
            if dx * dx + dy * dy <= self.radius * self.radius
        ]
        for x, y in obstacles:
            for dx, dy in disc:
                cell_x, cell_y = x + dx, y + dy
                if self.is_in_bounds(grid_map, cell_x, cell_y) and grid_map[cell_x, cell_y] != self.occupied_space:
                    self.add_to_map(grid_map, cell_x, cell_y, self.c_space)
        return grid_map

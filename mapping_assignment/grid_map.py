"""The course's occupancy grid: ``grid_map[x, y]`` is the cell at column x, row y.

Cells are stored as ``int8`` in a (height, width) array, so the message
that ``to_message`` builds is row-major from cell (0, 0), as ROS expects.
"""

from __future__ import annotations

import math

import numpy as np

from .local.geometry_msgs import Point, Pose, Quaternion
from .local.nav_msgs import MapMetaData, OccupancyGrid
from .local.std_msgs import Header

__all__ = ["GridMap"]


class GridMap:
    """A ``width`` x ``height`` grid of cells ``resolution`` metres wide.

    Cell (0, 0) has its corner at the map origin (``map_origin_x``,
    ``map_origin_y``), rotated by ``map_origin_yaw`` in the map's frame.

    >>> grid = GridMap("odom", 0.5, 3, 2)
    >>> grid[2, 1] = 0
    >>> grid[2, 1], grid[0, 0]
    (np.int8(0), np.int8(-1))
    >>> grid.to_message().data
    [-1, -1, -1, -1, -1, 0]
    """

    def __init__(
        self,
        frame_id: str = "map",
        resolution: float = 0.1,
        width: int = 0,
        height: int = 0,
        map_origin_x: float = 0.0,
        map_origin_y: float = 0.0,
        map_origin_yaw: float = 0.0,
        default_value: int = -1,
    ) -> None:
        self.__frame_id = frame_id
        self.__resolution = resolution
        self.__width = int(width)
        self.__height = int(height)
        self.__origin = Pose(
            Point(map_origin_x, map_origin_y, 0.0),
            Quaternion(0.0, 0.0, math.sin(map_origin_yaw / 2), math.cos(map_origin_yaw / 2)),
        )
        self.__origin_yaw = map_origin_yaw
        self.__cells = np.full((self.__height, self.__width), default_value, dtype=np.int8)

    # numpy would wrap a negative index to the far edge of the map and hide
    # a missing bounds check, so both accessors refuse cells outside it.
    def __getitem__(self, pos: tuple[int, int]) -> np.int8:
        x, y = pos
        if 0 <= x < self.__width and 0 <= y < self.__height:
            cell: np.int8 = self.__cells[y, x]
            return cell
        raise IndexError(self.__outside(x, y))

    def __setitem__(self, pos: tuple[int, int], value: int) -> None:
        x, y = pos
        if 0 <= x < self.__width and 0 <= y < self.__height:
            self.__cells[y, x] = value
        else:
            raise IndexError(self.__outside(x, y))

    def __outside(self, x: int, y: int) -> str:
        return (
            f"cell ({x}, {y}) is outside the {self.__width}x{self.__height} map; "
            "check is_in_bounds before reading or writing a cell"
        )

    def get_frame_id(self) -> str:
        return self.__frame_id

    def get_resolution(self) -> float:
        return self.__resolution

    def get_width(self) -> int:
        return self.__width

    def get_height(self) -> int:
        return self.__height

    def get_origin(self) -> Pose:
        """The pose of the corner of cell (0, 0); ``.position.x`` etc."""
        return self.__origin

    def get_origin_yaw(self) -> float:
        return self.__origin_yaw

    def cells(self) -> np.ndarray:
        """A copy of the cells as an ``int8`` array indexed ``[y, x]``."""
        cells: np.ndarray = self.__cells.copy()
        return cells

    def to_message(self) -> OccupancyGrid:
        info = MapMetaData(
            resolution=self.__resolution,
            width=self.__width,
            height=self.__height,
            origin=self.__origin,
        )
        return OccupancyGrid(Header(frame_id=self.__frame_id), info, self.__cells.ravel().tolist())

    def __repr__(self) -> str:
        return (
            f"GridMap({self.__frame_id!r}, {self.__resolution}, {self.__width}, {self.__height}, "
            f"{self.__origin.position.x}, {self.__origin.position.y}, {self.__origin_yaw})"
        )

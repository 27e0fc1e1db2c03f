"""The pieces a procedural world is built from, in the frame of its map window.

A ``Layout`` is drawn with the map window at ``[0, width] x [0, height]``
(metres): walls as polylines, pillars and bins as circles, desks and crates
as boxes, and the robot's waypoints. Clutter is placed by rejection
sampling away from the waypoint path and the walls, so the robot never has
to drive through anything; ``turned`` rotates a layout by quarter turns
about its window and ``world_json`` moves it to the map's origin and writes
the simulator's world format (``scripts.simulate.world``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["PATH_CLEARANCE", "Layout", "point_segment_distances", "polyline_segments"]

Point = tuple[float, float]
Rect = tuple[float, float, float, float]  # x0, y0, x1, y1
PATH_CLEARANCE = 0.4  # metres from the planned path to any clutter: the robot (0.1 m) and its corner cutting
_WALL_GAP = 0.08  # metres between clutter and walls, so beams still pass between them now and then
_DIGITS = 3  # the world file's coordinates are whole millimetres


def polyline_segments(points: list[Point], closed: bool = False) -> np.ndarray:
    """The segments ``(N, 4)`` of a polyline."""
    array = np.asarray(points, dtype=np.float64)
    ends = np.roll(array, -1, axis=0) if closed else array[1:]
    starts = array if closed else array[:-1]
    return np.concatenate([starts, ends], axis=1)


def point_segment_distances(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """For each point ``(P, 2)``, its distance to the nearest of ``segments`` ``(N, 4)`` (``inf`` for none)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(segments) == 0:
        return np.full(len(points), np.inf)
    start, end = segments[:, :2], segments[:, 2:]
    along = end - start
    length2 = np.maximum((along**2).sum(axis=1), 1e-18)
    offset = points[:, None, :] - start[None, :, :]
    share = np.clip((offset * along[None]).sum(axis=2) / length2, 0.0, 1.0)
    nearest = start[None] + share[..., None] * along[None]
    return np.sqrt(((points[:, None, :] - nearest) ** 2).sum(axis=2)).min(axis=1)


@dataclass
class Layout:
    """A world being drawn, window-relative; every list is in the order it was drawn (part of determinism)."""

    width: float
    height: float
    walls: list[tuple[list[Point], bool]] = field(default_factory=list)  # (points, closed)
    circles: list[tuple[float, float, float]] = field(default_factory=list)  # cx, cy, radius
    boxes: list[tuple[float, float, float, float, float]] = field(default_factory=list)  # cx, cy, w, h, yaw
    waypoints: list[Point] = field(default_factory=list)

    def wall(self, points: list[Point], closed: bool = False) -> None:
        self.walls.append(([(float(x), float(y)) for x, y in points], closed))

    def wall_segments(self) -> np.ndarray:
        parts = [polyline_segments(points, closed) for points, closed in self.walls]
        return np.concatenate(parts) if parts else np.empty((0, 4))

    def path_segments(self) -> np.ndarray:
        if len(self.waypoints) < 2:
            return np.empty((0, 4))
        return polyline_segments(self.waypoints)

    def path_length(self) -> float:
        return float(sum(math.dist(a, b) for a, b in zip(self.waypoints, self.waypoints[1:], strict=False)))

    def _fits(self, x: float, y: float, reach: float) -> bool:
        """Whether an obstacle reaching ``reach`` from ``(x, y)`` keeps clear of the path, walls and clutter."""
        point = np.array([[x, y]])
        if point_segment_distances(point, self.path_segments())[0] < PATH_CLEARANCE + reach:
            return False
        if point_segment_distances(point, self.wall_segments())[0] < _WALL_GAP + reach:
            return False
        taken = [(cx, cy, r) for cx, cy, r in self.circles] + [
            (cx, cy, math.hypot(w, h) / 2) for cx, cy, w, h, _ in self.boxes
        ]
        return all(math.hypot(x - cx, y - cy) >= r + reach + 0.1 for cx, cy, r in taken)

    def scatter(
        self,
        rng: np.random.Generator,
        count: int,
        regions: Sequence[Rect],
        kind: str,
        tries: int = 60,
    ) -> int:
        """Place up to ``count`` obstacles (``"pillar"``, ``"bin"`` or ``"box"``) in ``regions``.

        ``regions`` are one rectangle (x0, y0, x1, y1) or several, such as the
        legs of a corridor: each try picks one. Returns how many fit. Every try
        draws the same numbers whether it fits or not.
        """
        rects = list(regions)
        placed = 0
        for _ in range(count * tries):
            if placed == count:
                break
            x0, y0, x1, y1 = rects[int(rng.integers(len(rects)))] if len(rects) > 1 else rects[0]
            x, y = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
            size = rng.uniform(0.0, 1.0, 3)
            if kind == "box":
                w, h, yaw = 0.3 + 0.7 * size[0], 0.25 + 0.5 * size[1], float(np.pi * size[2])
                if self._fits(x, y, math.hypot(w, h) / 2):
                    self.boxes.append((x, y, float(w), float(h), yaw))
                    placed += 1
                continue
            radius = float(0.12 + 0.16 * size[0]) if kind == "pillar" else float(0.06 + 0.08 * size[0])
            if self._fits(x, y, radius):
                self.circles.append((x, y, radius))
                placed += 1
        return placed

    def straddle_edges(self, rng: np.random.Generator) -> None:
        """Try to put a pillar, box or bin across each edge line of the window, so beams end on the edge cells."""
        for edge in range(4):
            if edge in (0, 2):
                x = 0.0 if edge == 0 else self.width
                region = (x - 0.03, self.height * 0.1, x + 0.03, self.height * 0.9)
            else:
                y = 0.0 if edge == 1 else self.height
                region = (self.width * 0.1, y - 0.03, self.width * 0.9, y + 0.03)
            kind = ("pillar", "box", "bin")[int(rng.integers(3))]
            if not self.scatter(rng, 1, [region], kind):
                self.scatter(rng, 1, [region], "bin")  # a small one fits where the others did not

    def turned(self, quarter_turns: int) -> Layout:
        """This layout turned by ``quarter_turns`` x 90 degrees about its window, which stays ``[0, w] x [0, h]``."""
        turns = quarter_turns % 4
        width, height = (self.width, self.height) if turns % 2 == 0 else (self.height, self.width)

        def turn(point: Point) -> Point:
            x, y = point
            if turns == 1:
                return (self.height - y, x)
            if turns == 2:
                return (self.width - x, self.height - y)
            if turns == 3:
                return (y, self.width - x)
            return (x, y)

        result = Layout(width, height)
        result.walls = [([turn(p) for p in points], closed) for points, closed in self.walls]
        result.circles = [(*turn((cx, cy)), r) for cx, cy, r in self.circles]
        result.boxes = [(*turn((cx, cy)), w, h, yaw + turns * math.pi / 2) for cx, cy, w, h, yaw in self.boxes]
        result.waypoints = [turn(p) for p in self.waypoints]
        return result

    def world_json(self, origin: Point, name: str, description: str, grid: float | None = None) -> dict[str, Any]:
        """The world file of this layout with its window's lower-left corner at ``origin`` (world frame).

        With ``grid`` (the map's resolution) every wall corner is moved to the
        nearest corner of a cell, so the walls lie on cell boundaries, as in
        the course's own square room.
        """
        ox, oy = origin

        def at(x: float, y: float) -> list[float]:
            return [round(x + ox, _DIGITS), round(y + oy, _DIGITS)]

        def on_grid(x: float, y: float) -> list[float]:
            if grid is None:
                return at(x, y)
            # Four decimals hold the origin (0.1 mm) plus whole cells of these resolutions exactly.
            return [round(ox + round(x / grid) * grid, 4), round(oy + round(y / grid) * grid, 4)]

        walls = []
        for points, closed in self.walls:
            corners = [on_grid(*p) for p in points]
            kept = [c for i, c in enumerate(corners) if i == 0 or c != corners[i - 1]]
            if closed and len(kept) > 1 and kept[-1] == kept[0]:
                kept.pop()
            walls.append({"points": kept, "closed": closed})
        world: dict[str, Any] = {"name": name, "description": description, "walls": walls}
        if self.boxes:
            world["boxes"] = [
                {"center": at(cx, cy), "size": [round(w, _DIGITS), round(h, _DIGITS)], "yaw": round(yaw % math.pi, 4)}
                for cx, cy, w, h, yaw in self.boxes
            ]
        if self.circles:
            world["circles"] = [{"center": at(cx, cy), "radius": round(r, _DIGITS)} for cx, cy, r in self.circles]
        world["trajectory"] = {"waypoints": [at(*p) for p in self.waypoints]}
        return world

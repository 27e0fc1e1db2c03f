"""Worlds for the simulator: a small JSON file of walls and obstacles.

A world file is one JSON object; every key is optional except that a world
needs at least one thing a beam can hit::

    {
      "name": "square_room",                       # default: the file's stem
      "description": "one line saying what it is",
      "walls": [{"points": [[x, y], ...], "closed": false,    # thin polylines
                 "surface": "solid"}],                      # or "glass", "mirror"
      "boxes": [{"center": [x, y], "size": [w, h], "yaw": 0.0}],
      "circles": [{"center": [x, y], "radius": r}],
      "polygons": [{"points": [[x, y], [x, y], [x, y], ...]}],  # solid
      "occupancy": {"image": "lab.png", "resolution": 0.05,
                    "origin": [x, y], "threshold": 128},
      "trajectory": {"waypoints": [[x, y], ...], "start_yaw": 0.0}
                 or {"path": [[t, x, y, yaw], ...]},
      "movers": [{"name": "person", "radius": 0.2, "speed": 0.8,
                  "repeat": false, "trajectory": {...}}]
    }

Lengths are metres, angles radians, times seconds, all in the ``odom``
frame. Walls are thin: a beam stops at them from either side and they have
no inside. Boxes (``yaw`` turns them about their centre), circles, polygons
and the dark pixels of an occupancy image are solid. The image's ``origin``
is the world position of its bottom-left corner, as in ROS's map_server;
a pixel whose grey value is below ``threshold`` is an obstacle, and the
boundary of the obstacle pixels becomes wall segments, so beams stop
exactly on the pixel edges. A relative ``image`` path is relative to the
world file.

A wall's ``surface`` (``surfaces``) makes its readings sometimes wrong;
``movers`` (``movers``) are people or robots the laser sees as circles
moving along trajectories of their own. ``static_world`` drops both, for
a run's noise-free twin.

A world can also be a map_server map: a ``.yaml`` (or ``.yml``) file as
nav2's map_saver writes it, with its PGM or PNG image (see
``scripts.simulate.map_server``). Its occupied cells, as map_server reads
them, are the obstacles, rotated by the origin's yaw about the lower-left
corner; unknown cells are free space. Such a world has no trajectory: give
waypoints.

Errors name the file and the JSON path of the bad field::

    worlds/office.json: walls[3].points: expected at least 2 points
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple, NoReturn

import numpy as np
from PIL import Image, UnidentifiedImageError

from mapping_assignment.nav2_map import MapFileError
from mapping_assignment.ros_cells import ROS_OCCUPIED

from .errors import SimulatorError
from .map_server import MapServerMap, load_map_server_map
from .movers import Mover
from .surfaces import DEFAULT_RATES, Surface, SurfaceKind, Surfaces, surfaces_of
from .trajectory import (
    TURTLEBOT3_LIMITS,
    PathSample,
    ScriptedPath,
    Trajectory,
    TrajectoryError,
    WaypointPath,
    plan_motion,
)

__all__ = [
    "NOISY_WORLDS_DIR",
    "WORLDS_DIR",
    "Occupancy",
    "World",
    "WorldError",
    "find_world",
    "load_world",
    "occupancy_segments",
    "static_world",
    "world_from_json",
    "world_from_map",
]

WORLDS_DIR = Path(__file__).resolve().parents[1] / "worlds"
# Ready worlds with glass, mirrors or movers, for noisy runs.
NOISY_WORLDS_DIR = WORLDS_DIR / "noisy"

MAP_SUFFIXES = (".yaml", ".yml")
_TOP_KEYS = ("name", "description", "walls", "boxes", "circles", "polygons", "occupancy", "trajectory", "movers")


class WorldError(SimulatorError, ValueError):
    """A world file is not valid; the message names the file and the JSON path of the bad field."""


class Occupancy(NamedTuple):
    """An occupancy image: ``obstacles[row, column]``, row 0 at the top of the image."""

    obstacles: np.ndarray  # bool
    resolution: float  # metres per pixel
    origin: tuple[float, float]  # world position of the image's bottom-left corner
    yaw: float = 0.0  # the image turned by this about its bottom-left corner (a map_server origin's yaw)


class World(NamedTuple):
    """Everything a beam can hit, ready for ray casting."""

    name: str
    source: str  # the file it came from, for messages
    segments: np.ndarray  # (N, 4) float64 rows x1, y1, x2, y2: walls and the outlines of solids
    circles: np.ndarray  # (M, 3) float64 rows cx, cy, radius
    solids: tuple[np.ndarray, ...]  # (K, 2) outlines of boxes and polygons, whose inside is solid
    occupancy: Occupancy | None
    trajectory: Trajectory | None  # the run this world suggests when none is given
    description: str = ""
    surfaces: Surfaces | None = None  # per segment; None: every segment is solid
    movers: tuple[Mover, ...] = ()


def find_world(name: str | os.PathLike[str]) -> Path:
    """The world file ``name``: a path, or the name of a ready world (``square_room``; ``busy_hall`` of ``noisy/``).

    >>> find_world("square_room").name, find_world("busy_hall").parent.name
    ('square_room.json', 'noisy')
    """
    path = Path(name)
    if path.exists() or path.parent != Path("."):
        return path
    file_name = path.name if path.suffix == ".json" else f"{path.name}.json"
    for folder in (WORLDS_DIR, NOISY_WORLDS_DIR):
        if (folder / file_name).is_file():
            return folder / file_name
    return path


def load_world(path: str | os.PathLike[str]) -> World:
    """Read and check a world file (or map_server YAML); raises ``WorldError`` naming the file and the bad field."""
    path = Path(path)
    if path.suffix in MAP_SUFFIXES:
        try:
            return world_from_map(load_map_server_map(path))
        except MapFileError as err:
            raise WorldError(str(err)) from None
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise WorldError(f"{path}: no such world file") from None
    except UnicodeDecodeError as err:
        raise WorldError(f"{path}: not a text file ({err.reason} at byte {err.start})") from None
    except OSError as err:
        raise WorldError(f"{path}: cannot be read: {err.strerror}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise WorldError(f"{path}:{err.lineno}:{err.colno}: not valid JSON: {err.msg}") from None
    return world_from_json(data, source=str(path), base=path.parent, default_name=path.stem)


def world_from_json(
    data: Any,
    source: str = "<world>",
    base: Path | None = None,
    default_name: str = "world",
) -> World:
    """Build a world from parsed JSON; ``base`` is the folder relative image paths start from.

    >>> world = world_from_json({"walls": [{"points": [[0, 0], [1, 0], [1, 1]]}]})
    >>> world.segments.tolist()
    [[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 1.0, 1.0]]
    >>> world_from_json({"walls": [{"points": [[0, 0]]}]})
    Traceback (most recent call last):
    ...
    scripts.simulate.world.WorldError: <world>: walls[0].points: expected at least 2 points, got 1
    """
    reader = _Reader(source)
    top = reader.object(data, "", required=(), optional=_TOP_KEYS)
    name = reader.text(top.get("name", default_name), "name")
    description = reader.text(top.get("description", ""), "description", empty_ok=True)
    segments: list[np.ndarray] = []
    solids: list[np.ndarray] = []
    surfaces: list[tuple[int, Surface]] = []
    for index, wall in enumerate(reader.array(top.get("walls", []), "walls")):
        where = f"walls[{index}]"
        fields = reader.object(wall, where, required=("points",), optional=("closed", "surface"))
        closed = reader.flag(fields.get("closed", False), f"{where}.closed")
        points = reader.points(fields["points"], f"{where}.points", least=3 if closed else 2)
        segments.append(_outline(points, closed))
        surfaces.append((len(segments[-1]), reader.surface(fields.get("surface", "solid"), f"{where}.surface")))
    for index, box in enumerate(reader.array(top.get("boxes", []), "boxes")):
        where = f"boxes[{index}]"
        fields = reader.object(box, where, required=("center", "size"), optional=("yaw",))
        center = reader.point(fields["center"], f"{where}.center")
        size = reader.point(fields["size"], f"{where}.size")
        if min(size) <= 0:
            reader.fail(f"{where}.size", f"width and height must be positive, got {list(size)}")
        corners = _box_corners(center, size, reader.number(fields.get("yaw", 0.0), f"{where}.yaw"))
        solids.append(corners)
        segments.append(_outline(corners, closed=True))
    for index, polygon in enumerate(reader.array(top.get("polygons", []), "polygons")):
        where = f"polygons[{index}]"
        fields = reader.object(polygon, where, required=("points",), optional=())
        points = reader.points(fields["points"], f"{where}.points", least=3)
        solids.append(points)
        segments.append(_outline(points, closed=True))
    circles = []
    for index, circle in enumerate(reader.array(top.get("circles", []), "circles")):
        where = f"circles[{index}]"
        fields = reader.object(circle, where, required=("center", "radius"), optional=())
        center = reader.point(fields["center"], f"{where}.center")
        radius = reader.number(fields["radius"], f"{where}.radius")
        if radius <= 0:
            reader.fail(f"{where}.radius", f"must be positive, got {radius}")
        circles.append((center[0], center[1], radius))
    occupancy = None
    if "occupancy" in top:
        occupancy = reader.occupancy(top["occupancy"], "occupancy", base or Path("."))
        segments.append(occupancy_segments(occupancy))
    trajectory = reader.trajectory(top["trajectory"], "trajectory") if "trajectory" in top else None
    movers = tuple(
        reader.mover(mover, f"movers[{index}]")
        for index, mover in enumerate(reader.array(top.get("movers", []), "movers"))
    )
    all_segments = np.concatenate(segments) if segments else np.empty((0, 4))
    # Everything after the walls (outlines of solids, occupancy edges) is solid.
    surfaces.append((len(all_segments) - sum(count for count, _ in surfaces), Surface()))
    if len(all_segments) == 0 and not circles:
        reader.fail("", "the world has nothing a beam can hit: give walls, boxes, circles, polygons or occupancy")
    return World(
        name,
        source,
        all_segments,
        np.array(circles, dtype=np.float64).reshape(-1, 3),
        tuple(solids),
        occupancy,
        trajectory,
        description,
        surfaces_of(surfaces),
        movers,
    )


def static_world(world: World) -> World:
    """``world`` without its movers and with every surface solid: what a run's noise-free twin sees.

    >>> glass = {"points": [[1, -1], [1, 1]], "surface": "glass"}
    >>> world = world_from_json({"walls": [glass, {"points": [[2, -1], [2, 1]]}]})
    >>> world.surfaces.kind.tolist(), static_world(world).surfaces
    ([1, 0], None)
    """
    return world._replace(surfaces=None, movers=())


def world_from_map(loaded: MapServerMap) -> World:
    """The world of a map_server map: its occupied cells are solid, the rest is open."""
    x, y, yaw = loaded.origin
    occupancy = Occupancy(loaded.cells[::-1] == ROS_OCCUPIED, loaded.resolution, (x, y), yaw)
    segments = occupancy_segments(occupancy)
    if len(segments) == 0:
        raise WorldError(f"{loaded.source}: the map has no occupied cell, so nothing a beam can hit")
    return World(
        loaded.source.stem,
        str(loaded.source),
        segments,
        np.empty((0, 3)),
        (),
        occupancy,
        None,
        f"map_server map {loaded.source.name}",
    )


def occupancy_segments(occupancy: Occupancy) -> np.ndarray:
    """The edges between obstacle and free pixels (outside the image is free), merged along rows and columns.

    >>> square = Occupancy(np.ones((2, 2), dtype=bool), 0.5, (1.0, 0.0))
    >>> occupancy_segments(square).tolist()
    [[1.0, 1.0, 2.0, 1.0], [1.0, 0.0, 2.0, 0.0], [1.0, 0.0, 1.0, 1.0], [2.0, 0.0, 2.0, 1.0]]
    """
    obstacles = np.asarray(occupancy.obstacles, dtype=bool)
    rows = obstacles.shape[0]
    size = occupancy.resolution
    origin_x, origin_y = occupancy.origin
    padded = np.pad(obstacles, 1)
    # across[i, c]: pixel rows i-1 and i differ in column c, an edge at height rows - i.
    across = padded[:-1, 1:-1] != padded[1:, 1:-1]
    # along[c, r]: pixel columns c-1 and c differ in row r, an edge at x = c.
    along = (padded[1:-1, :-1] != padded[1:-1, 1:]).T
    line, first, last = _runs(across)
    height = (rows - line) * size
    horizontal = np.stack([first * size, height, last * size, height], axis=1)
    line, first, last = _runs(along)
    x = line * size
    vertical = np.stack([x, (rows - last) * size, x, (rows - first) * size], axis=1)
    # Built about the image's corner, then turned by its yaw and moved to its origin.
    local = np.concatenate([horizontal, vertical]).astype(np.float64).reshape(-1, 2, 2)
    cos, sin = (1.0, 0.0) if occupancy.yaw == 0 else (math.cos(occupancy.yaw), math.sin(occupancy.yaw))
    turned = local @ np.array([[cos, sin], [-sin, cos]])
    return (turned + np.array([origin_x, origin_y])).reshape(-1, 4)


def _runs(edges: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each run of True along axis 1: its row, first index and one past its last index."""
    steps = np.diff(np.pad(edges, ((0, 0), (1, 1))).astype(np.int8), axis=1)
    starts = np.argwhere(steps == 1)
    ends = np.argwhere(steps == -1)
    return starts[:, 0], starts[:, 1], ends[:, 1]


def _outline(points: np.ndarray, closed: bool) -> np.ndarray:
    ends = np.roll(points, -1, axis=0) if closed else points[1:]
    starts = points if closed else points[:-1]
    return np.concatenate([starts, ends], axis=1)


def _box_corners(center: tuple[float, float], size: tuple[float, float], yaw: float) -> np.ndarray:
    half = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=np.float64) * (np.array(size) / 2)
    cos, sin = math.cos(yaw), math.sin(yaw)
    turned = half @ np.array([[cos, sin], [-sin, cos]])
    return turned + np.array(center)


class _Reader:
    """Checks parsed JSON field by field; every failure names the source and the JSON path."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, message: str) -> NoReturn:
        raise WorldError(f"{self.source}: {where}: {message}" if where else f"{self.source}: {message}")

    def object(self, value: Any, where: str, required: Sequence[str], optional: Sequence[str]) -> dict[str, Any]:
        if not isinstance(value, dict):
            self.fail(where or "top level", f"expected an object, got {_kind(value)}")
        known = (*required, *optional)
        for key in value:
            if key not in known:
                self.fail(_join(where, key), f"unknown key; the keys are {', '.join(known)}")
        for key in required:
            if key not in value:
                self.fail(_join(where, key), "missing")
        return value

    def array(self, value: Any, where: str) -> list[Any]:
        if not isinstance(value, list):
            self.fail(where, f"expected a list, got {_kind(value)}")
        return value

    def text(self, value: Any, where: str, empty_ok: bool = False) -> str:
        if not isinstance(value, str) or not (value or empty_ok):
            self.fail(where, f"expected a non-empty string, got {_kind(value)}")
        return value

    def flag(self, value: Any, where: str) -> bool:
        if not isinstance(value, bool):
            self.fail(where, f"expected true or false, got {_kind(value)}")
        return value

    def number(self, value: Any, where: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            self.fail(where, f"expected a finite number, got {_kind(value)}")
        return float(value)

    def numbers(self, value: Any, where: str, count: int, what: str) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != count:
            self.fail(where, f"expected {what}, got {_kind(value)}")
        return tuple(self.number(item, f"{where}[{index}]") for index, item in enumerate(value))

    def point(self, value: Any, where: str) -> tuple[float, float]:
        x, y = self.numbers(value, where, 2, "[x, y]")
        return x, y

    def points(self, value: Any, where: str, least: int) -> np.ndarray:
        items = self.array(value, where)
        if len(items) < least:
            self.fail(where, f"expected at least {least} points, got {len(items)}")
        points = np.array([self.point(item, f"{where}[{index}]") for index, item in enumerate(items)])
        for index in range(1, len(points)):
            if np.array_equal(points[index], points[index - 1]):
                self.fail(f"{where}[{index}]", "repeats the point before it; remove it")
        return points

    def occupancy(self, value: Any, where: str, base: Path) -> Occupancy:
        fields = self.object(value, where, required=("image", "resolution", "origin"), optional=("threshold",))
        image_path = base / self.text(fields["image"], f"{where}.image")
        resolution = self.number(fields["resolution"], f"{where}.resolution")
        if resolution <= 0:
            self.fail(f"{where}.resolution", f"must be positive, got {resolution}")
        origin = self.point(fields["origin"], f"{where}.origin")
        threshold = self.number(fields.get("threshold", 128), f"{where}.threshold")
        try:
            with Image.open(image_path) as picture:
                grey = np.asarray(picture.convert("L"))
        except FileNotFoundError:
            self.fail(f"{where}.image", f"no such image: {image_path}")
        except (UnidentifiedImageError, OSError) as err:
            self.fail(f"{where}.image", f"cannot read {image_path} as an image: {err}")
        return Occupancy(grey < threshold, resolution, origin)

    def probability(self, value: Any, where: str) -> float:
        number = self.number(value, where)
        if not 0 <= number <= 1:
            self.fail(where, f"must be a probability from 0 to 1, got {number}")
        return number

    def surface(self, value: Any, where: str) -> Surface:
        names = ", ".join(repr(kind.value) for kind in SurfaceKind)
        if isinstance(value, str):
            fields: dict[str, Any] = {"type": value}
        else:
            fields = self.object(value, where, required=("type",), optional=("short", "long"))
        kind_name = fields["type"]
        at = where if isinstance(value, str) else f"{where}.type"
        if not isinstance(kind_name, str) or kind_name not in {kind.value for kind in SurfaceKind}:
            self.fail(at, f"expected one of {names}, got {_kind(kind_name)}")
        kind = SurfaceKind(kind_name)
        if kind is SurfaceKind.SOLID and ("short" in fields or "long" in fields):
            self.fail(where, "a solid surface always reads right; remove short and long, or make it glass or mirror")
        default_short, default_long = DEFAULT_RATES[kind]
        short = self.probability(fields.get("short", default_short), f"{where}.short")
        long = self.probability(fields.get("long", default_long), f"{where}.long")
        if short + long > 1:
            self.fail(where, f"short + long must be at most 1, got {short + long}")
        return Surface(kind, short, long)

    def mover(self, value: Any, where: str) -> Mover:
        fields = self.object(value, where, required=("radius", "trajectory"), optional=("name", "speed", "repeat"))
        name = self.text(fields.get("name", where), f"{where}.name")
        radius = self.number(fields["radius"], f"{where}.radius")
        if radius <= 0:
            self.fail(f"{where}.radius", f"must be positive, got {radius}")
        trajectory = self.trajectory(fields["trajectory"], f"{where}.trajectory")
        limits = TURTLEBOT3_LIMITS
        if "speed" in fields:
            if not isinstance(trajectory, WaypointPath):
                self.fail(f"{where}.speed", "applies to waypoints only; a scripted path sets its own speed")
            speed = self.number(fields["speed"], f"{where}.speed")
            if speed <= 0:
                self.fail(f"{where}.speed", f"must be positive, got {speed}")
            limits = limits._replace(max_linear=speed)
        repeat = self.flag(fields.get("repeat", False), f"{where}.repeat")
        try:
            motion = plan_motion(trajectory, limits)
        except TrajectoryError as err:
            self.fail(f"{where}.trajectory", str(err))
        return Mover(name, radius, motion, repeat)

    def trajectory(self, value: Any, where: str) -> Trajectory:
        if isinstance(value, dict) and "path" in value:
            fields = self.object(value, where, required=("path",), optional=())
            samples: list[PathSample] = []
            for index, item in enumerate(self.array(fields["path"], f"{where}.path")):
                at = f"{where}.path[{index}]"
                sample = PathSample(*self.numbers(item, at, 4, "[t, x, y, yaw]"))
                if samples and sample.t <= samples[-1].t:
                    self.fail(f"{at}[0]", f"times must increase, {sample.t} follows {samples[-1].t}")
                samples.append(sample)
            if not samples:
                self.fail(f"{where}.path", "expected at least 1 sample, got 0")
            return ScriptedPath(tuple(samples))
        fields = self.object(value, where, required=("waypoints",), optional=("start_yaw",))
        items = self.array(fields["waypoints"], f"{where}.waypoints")
        if not items:
            self.fail(f"{where}.waypoints", "expected at least 1 point, got 0")
        points = tuple(self.point(item, f"{where}.waypoints[{index}]") for index, item in enumerate(items))
        start_yaw = fields.get("start_yaw")
        return WaypointPath(points, None if start_yaw is None else self.number(start_yaw, f"{where}.start_yaw"))


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _kind(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return json.dumps(value)
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    return "an object" if isinstance(value, dict) else type(value).__name__

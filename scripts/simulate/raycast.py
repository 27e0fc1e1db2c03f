"""Exact ray casting in numpy: all beams of a scan against all segments and circles at once.

Each beam is a ray ``origin + t * direction`` with a unit direction; its
range is the smallest ``t > 0`` where it meets a surface, ``inf`` if none.

* Segment ends count as part of the segment, with a tolerance of 1e-9 of
  the segment's length, so that a beam through the shared corner of two
  walls cannot slip between them.
* A beam running exactly along a segment (collinear with it) hits its
  nearer end; if the beam starts on that segment it does not see it.
* A beam grazing a circle (tangent) hits it.
* Rays starting inside a solid obstacle (a box, polygon, circle or
  obstacle pixel; thin walls have no inside) are blind: every beam gets
  range 0, which the scan model then reports as too close. A point exactly
  on the outline of a solid is not inside it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    # The world's surfaces cast rays too, so the world module imports this one.
    from .world import World

__all__ = [
    "ENDPOINT_TOLERANCE",
    "NO_SEGMENT",
    "beam_directions",
    "cast_rays",
    "cast_rays_to_segments",
    "inside_solid",
    "ray_circle_distances",
    "ray_segment_distances",
    "ray_segment_hits",
]

ENDPOINT_TOLERANCE = 1e-9
_CHUNK = 1024  # segments per pass: keeps the (beams x segments) temporaries small for big occupancy worlds
NO_SEGMENT = -1  # the segment index of a beam that hit no segment, or a circle first


def beam_directions(angles: np.ndarray) -> np.ndarray:
    """Unit vectors ``(B, 2)`` for angles in radians."""
    angles = np.asarray(angles, dtype=np.float64)
    return np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def ray_segment_distances(origin: Sequence[float], directions: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """For each ray from ``origin``, the distance to the nearest segment ahead (``inf`` if none).

    ``directions`` is ``(B, 2)`` of unit vectors, ``segments`` ``(N, 4)`` rows x1, y1, x2, y2.

    >>> wall = np.array([[2.0, -1.0, 2.0, 1.0]])
    >>> ray_segment_distances((0.0, 0.0), beam_directions(np.array([0.0, np.pi])), wall).tolist()
    [2.0, inf]
    """
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 2)
    nearest = np.full(len(directions), np.inf)
    for first in range(0, len(segments), _CHUNK):
        chunk = np.asarray(segments[first : first + _CHUNK], dtype=np.float64)
        nearest = np.minimum(nearest, _segment_chunk(origin, directions, chunk).min(axis=1, initial=np.inf))
    return nearest


def ray_segment_hits(
    origin: Sequence[float], directions: np.ndarray, segments: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``ray_segment_distances`` and, per ray, the row of ``segments`` it hit (``NO_SEGMENT`` if none).

    On a tie (a shared corner) the lower row wins.

    >>> walls = np.array([[3.0, -1.0, 3.0, 1.0], [2.0, -1.0, 2.0, 1.0]])
    >>> distances, rows = ray_segment_hits((0.0, 0.0), beam_directions(np.array([0.0, np.pi])), walls)
    >>> distances.tolist(), rows.tolist()
    ([2.0, inf], [1, -1])
    """
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 2)
    nearest = np.full(len(directions), np.inf)
    rows = np.full(len(directions), NO_SEGMENT, dtype=np.int64)
    for first in range(0, len(segments), _CHUNK):
        chunk = _segment_chunk(origin, directions, np.asarray(segments[first : first + _CHUNK], dtype=np.float64))
        best = chunk.argmin(axis=1)
        distance = chunk[np.arange(len(directions)), best]
        closer = distance < nearest
        nearest = np.where(closer, distance, nearest)
        rows = np.where(closer, first + best, rows)
    return nearest, rows


def _segment_chunk(origin: Sequence[float], directions: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """The distance along each ray (rows) to each segment (columns), ``inf`` where it misses."""
    # Ray p + t r meets segment q + u s where t = (w x s) / (r x s) and u = (w x r) / (r x s), w = q - p.
    ray_x, ray_y = directions[:, :1], directions[:, 1:]
    to_x, to_y = segments[:, 0] - origin[0], segments[:, 1] - origin[1]
    along_x, along_y = segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1]
    across = ray_x * along_y - ray_y * along_x
    t_cross = to_x * along_y - to_y * along_x
    u_cross = to_x * ray_y - to_y * ray_x
    with np.errstate(divide="ignore", invalid="ignore"):
        t = t_cross / across
        u = u_cross / across
    crossing = (across != 0) & (t > 0) & (u >= -ENDPOINT_TOLERANCE) & (u <= 1 + ENDPOINT_TOLERANCE)
    distances = np.where(crossing, t, np.inf)
    # Parallel and on the same line: the ray meets the segment's nearer end, if that end is ahead.
    collinear = (across == 0) & (u_cross == 0)
    if collinear.any():
        start = to_x * ray_x + to_y * ray_y
        end = (to_x + along_x) * ray_x + (to_y + along_y) * ray_y
        near = np.minimum(start, end)
        distances = np.where(collinear & (near > 0), near, distances)
    return distances


def ray_circle_distances(origin: Sequence[float], directions: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """For each ray from ``origin``, the distance to the nearest circle ahead (``inf`` if none).

    ``circles`` is ``(M, 3)`` rows cx, cy, radius. From inside a circle the
    ray meets it where it leaves; ``cast_rays`` treats that case as blind.

    >>> pillar = np.array([[2.0, 0.0, 0.5]])
    >>> ray_circle_distances((0.0, 0.0), beam_directions(np.array([0.0, np.pi / 2])), pillar).tolist()
    [1.5, inf]
    """
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 2)
    circles = np.asarray(circles, dtype=np.float64).reshape(-1, 3)
    # |p + t r - c|^2 = R^2 with |r| = 1: t^2 + 2 b t + k = 0, b = r . (p - c), k = |p - c|^2 - R^2.
    from_x, from_y = origin[0] - circles[:, 0], origin[1] - circles[:, 1]
    b = directions[:, :1] * from_x + directions[:, 1:] * from_y
    k = from_x**2 + from_y**2 - circles[:, 2] ** 2
    discriminant = b**2 - k
    root = np.sqrt(np.maximum(discriminant, 0.0))
    near, far = -b - root, -b + root
    ahead = np.where(near > 0, near, np.where(far > 0, far, np.inf))
    return np.where(discriminant >= 0, ahead, np.inf).min(axis=1, initial=np.inf)


def inside_solid(world: World, point: Sequence[float]) -> bool:
    """True if ``point`` is strictly inside a box, polygon, circle or obstacle pixel of ``world``.

    >>> from .world import world_from_json
    >>> box, circle = {"center": [0, 0], "size": [1, 1]}, {"center": [3, 0], "radius": 1}
    >>> world = world_from_json({"boxes": [box], "circles": [circle]})
    >>> inside_solid(world, (0.2, 0.2)), inside_solid(world, (3.5, 0.0)), inside_solid(world, (1.5, 0.0))
    (True, True, False)
    """
    x, y = float(point[0]), float(point[1])
    circles = world.circles
    if len(circles) and bool(((x - circles[:, 0]) ** 2 + (y - circles[:, 1]) ** 2 < circles[:, 2] ** 2).any()):
        return True
    if any(_inside_polygon(outline, x, y) for outline in world.solids):
        return True
    occupancy = world.occupancy
    if occupancy is None:
        return False
    rows, columns = occupancy.obstacles.shape
    east, north = x - occupancy.origin[0], y - occupancy.origin[1]
    if occupancy.yaw:  # into the image's own axes
        cos, sin = math.cos(occupancy.yaw), math.sin(occupancy.yaw)
        east, north = cos * east + sin * north, -sin * east + cos * north
    column = int(np.floor(east / occupancy.resolution))
    row = rows - 1 - int(np.floor(north / occupancy.resolution))
    return 0 <= row < rows and 0 <= column < columns and bool(occupancy.obstacles[row, column])


def _inside_polygon(outline: np.ndarray, x: float, y: float) -> bool:
    """Even-odd rule, with points on an edge counted as outside."""
    start = outline
    end = np.roll(outline, -1, axis=0)
    cross = (end[:, 0] - start[:, 0]) * (y - start[:, 1]) - (end[:, 1] - start[:, 1]) * (x - start[:, 0])
    on_line = cross == 0
    within = (
        (np.minimum(start[:, 0], end[:, 0]) <= x)
        & (x <= np.maximum(start[:, 0], end[:, 0]))
        & (np.minimum(start[:, 1], end[:, 1]) <= y)
        & (y <= np.maximum(start[:, 1], end[:, 1]))
    )
    if (on_line & within).any():
        return False
    straddles = (start[:, 1] > y) != (end[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        crossing_x = start[:, 0] + (y - start[:, 1]) * (end[:, 0] - start[:, 0]) / (end[:, 1] - start[:, 1])
    return bool(np.count_nonzero(straddles & (x < crossing_x)) % 2)


def cast_rays(world: World, origin: Sequence[float], angles: np.ndarray, max_distance: float = np.inf) -> np.ndarray:
    """The range of each beam from ``origin`` at ``angles`` (radians, world frame); ``inf`` for no hit.

    Surfaces farther than ``max_distance`` from ``origin`` are skipped (their
    beams read ``inf``): only a speed-up for big worlds.
    """
    angles = np.asarray(angles, dtype=np.float64)
    if inside_solid(world, origin):
        return np.zeros(angles.shape)
    directions = beam_directions(angles.ravel())
    segments, circles = world.segments, world.circles
    if np.isfinite(max_distance):
        segments = segments[_segment_distance(segments, origin) <= max_distance]
        gap = np.hypot(circles[:, 0] - origin[0], circles[:, 1] - origin[1]) - circles[:, 2]
        circles = circles[gap <= max_distance]
    ranges = np.minimum(
        ray_segment_distances(origin, directions, segments),
        ray_circle_distances(origin, directions, circles),
    )
    return ranges.reshape(angles.shape)


def cast_rays_to_segments(
    world: World, origin: Sequence[float], angles: np.ndarray, max_distance: float = np.inf
) -> tuple[np.ndarray, np.ndarray]:
    """``cast_rays`` for a 1-D ``angles``, and per beam the row of ``world.segments`` it stopped at.

    The row is ``NO_SEGMENT`` where the beam hit nothing, hit a circle
    first, or started inside a solid; the ranges equal ``cast_rays``'s.

    >>> from .world import world_from_json
    >>> wall, pillar = {"points": [[2, -1], [2, 1]]}, {"center": [0, 2], "radius": 1}
    >>> world = world_from_json({"walls": [wall], "circles": [pillar]})
    >>> ranges, rows = cast_rays_to_segments(world, (0.0, 0.0), np.array([0.0, np.pi / 2, np.pi]))
    >>> ranges.tolist(), rows.tolist()
    ([2.0, 1.0, inf], [0, -1, -1])
    """
    angles = np.asarray(angles, dtype=np.float64).reshape(-1)
    if inside_solid(world, origin):
        return np.zeros(angles.shape), np.full(angles.shape, NO_SEGMENT, dtype=np.int64)
    directions = beam_directions(angles)
    rows_kept = np.arange(len(world.segments))
    circles = world.circles
    if np.isfinite(max_distance):
        rows_kept = rows_kept[_segment_distance(world.segments, origin) <= max_distance]
        gap = np.hypot(circles[:, 0] - origin[0], circles[:, 1] - origin[1]) - circles[:, 2]
        circles = circles[gap <= max_distance]
    to_segments, nearest = ray_segment_hits(origin, directions, world.segments[rows_kept])
    to_circles = ray_circle_distances(origin, directions, circles)
    hit_rows = rows_kept[nearest] if len(rows_kept) else nearest  # NO_SEGMENT indexes the last row: masked below
    rows = np.where((nearest != NO_SEGMENT) & (to_segments <= to_circles), hit_rows, NO_SEGMENT)
    return np.minimum(to_segments, to_circles), rows


def _segment_distance(segments: np.ndarray, point: Sequence[float]) -> np.ndarray:
    """The distance from ``point`` to each segment."""
    start = segments[:, :2]
    along = segments[:, 2:] - start
    offset = np.asarray(point, dtype=np.float64) - start
    length = np.einsum("ij,ij->i", along, along)
    fraction = np.clip(np.einsum("ij,ij->i", offset, along) / np.where(length > 0, length, 1.0), 0.0, 1.0)
    return np.hypot(*(offset - fraction[:, None] * along).T)

"""The reference solution (``mapkit/reference/mapping.py``) computed with numpy.

It builds the same E-level, C-level and inflated maps as the readable
reference run through the runner, bit for bit, and the rectangle of cells
each scan wrote, some fifty times faster (about 0.1 s for a course stage),
so the grader and the test-case generator can afford it on every case.

How it stays bit-identical:

* Every float is computed with the reference's operations in the
  reference's order (numpy rounds each float64 add, multiply and divide as
  Python does), and the trigonometry goes through ``math``: numpy's SIMD
  ``cos``/``sin`` may differ in the last bit, which can move a cell.
* ``int()`` truncates toward zero, so cells use ``np.trunc``, not floor.
* The course's raytrace is a walk of ``dx + dy`` unit moves whose error
  term says, in closed form, how many moves along the longer axis come
  before each move along the shorter one, and where it records an extra
  cell on a tie. ``trace_beams`` places those moves for all beams of a batch
  at once and sums them up, giving the cells in the reference's order.
* Scans are written in order, and within a scan all free cells before the
  end cells, exactly as the reference overwrites them.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from mapkit.core.case import MapParams
from mapkit.core.cells import C_SPACE, FREE, OCCUPIED, UNKNOWN
from mapkit.core.course_log import ScanRecord
from mapkit.reference.errors import ReferenceSolutionError
from mapping_assignment.runner import new_grid_map

__all__ = [
    "MAX_CELL_OFFSET",
    "BeamEnds",
    "ReferenceMaps",
    "ReferenceMapsError",
    "Traversal",
    "beam_end_cells",
    "build_reference_maps",
    "grid_text",
    "inflate",
    "trace_beams",
]

# Cells farther than this from the map's corner would need a walk of a
# billion cells in the reference; refusing them keeps int32 arithmetic exact.
MAX_CELL_OFFSET = 2**29
# Scans are traced in batches of about this many cells, to bound memory.
_BATCH_CELLS = 1 << 20


class ReferenceMapsError(ReferenceSolutionError):
    """A log line cannot be mapped (a non-finite or absurdly far pose or hit).

    The message names the log line and what to check.
    """


class ReferenceMaps(NamedTuple):
    e_map: np.ndarray  # int8 [y, x]: E level, only occupied cells written
    c_map: np.ndarray  # int8 [y, x]: C level final map
    inflated: np.ndarray  # int8 [y, x]: c_map after inflation
    # Per scan, (min_x, min_y, max_x, max_y) of every in-bounds cell the C level
    # wrote, free or occupied, changed or not; None when it wrote none.
    touched_bounds: list[tuple[int, int, int, int] | None]


class BeamEnds(NamedTuple):
    """Where the used beams of every scan start and end, in cells (int64)."""

    robot_x: np.ndarray  # [scans]: the robot's cell, where every beam of the scan starts
    robot_y: np.ndarray
    beam_starts: np.ndarray  # [scans + 1]: the beams of scan s are beam_starts[s]:beam_starts[s + 1]
    end_x: np.ndarray  # [beams]: the cell of each used beam's hit, in scan and beam order
    end_y: np.ndarray


class Traversal(NamedTuple):
    """The cells the course's raytrace records for a batch of beams.

    Beam b's entries are ``starts[b]:starts[b + 1]``: the cells in the order
    the reference records them, then the beam's end cell, which the walk
    reaches but does not record (``recorded`` is False there only).
    """

    x: np.ndarray  # int32 [entries]
    y: np.ndarray  # int32 [entries]
    recorded: np.ndarray  # bool [entries]
    starts: np.ndarray  # int64 [beams + 1]


class _MapFrame(NamedTuple):
    """What ``world_to_cell`` of the reference reads from the map, as it computes it."""

    origin_x: float
    origin_y: float
    cos_yaw: float  # cos(-origin_yaw)
    sin_yaw: float  # sin(-origin_yaw)
    resolution: float


def _quaternion_yaw(x: float, y: float, z: float, w: float) -> float:
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def _map_frame(params: MapParams) -> _MapFrame:
    # The reference reads the origin back from the GridMap's quaternion, so
    # take it from there too: its yaw may differ from params.origin_yaw by an ulp.
    grid_map = new_grid_map(params)
    origin = grid_map.get_origin()
    q = origin.orientation
    yaw = _quaternion_yaw(q.x, q.y, q.z, q.w)
    return _MapFrame(origin.position.x, origin.position.y, math.cos(-yaw), math.sin(-yaw), grid_map.get_resolution())


def _world_to_cell(frame: _MapFrame, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The reference's ``world_to_cell`` on arrays; the offsets are still floats."""
    dx = x - frame.origin_x
    dy = y - frame.origin_y
    map_x = dx * frame.cos_yaw - dy * frame.sin_yaw
    map_y = dx * frame.sin_yaw + dy * frame.cos_yaw
    return np.trunc(map_x / frame.resolution), np.trunc(map_y / frame.resolution)


def _check_cells(cell_x: np.ndarray, cell_y: np.ndarray, lines: np.ndarray, what: str) -> tuple[np.ndarray, np.ndarray]:
    """The cells as int64; ``ReferenceMapsError`` naming the first bad line."""
    usable = (np.abs(cell_x) <= MAX_CELL_OFFSET) & (np.abs(cell_y) <= MAX_CELL_OFFSET)
    if not usable.all():
        bad = int(np.argmin(usable))
        raise ReferenceMapsError(
            f"log line {int(lines[bad])}: {what} lands at cell ({cell_x[bad]}, {cell_y[bad]}), "
            f"not finite or more than {MAX_CELL_OFFSET} cells from the map; check the pose and the ranges"
        )
    return cell_x.astype(np.int64), cell_y.astype(np.int64)


def beam_end_cells(records: Sequence[ScanRecord], params: MapParams) -> BeamEnds:
    """The robot's cell and the end cell of every beam the reference uses.

    A beam is used when ``range_min < r < range_max`` (so never inf or nan).

    >>> from mapkit.core.case import COURSE_PARAMS
    >>> from mapkit.core.course_log import parse_log_text
    >>> odom = "1, 5, odom, 0.0, 0.0, 0, 0, 0, 0, 1"
    >>> scan = "2, 7, laser, 0, 6.28, 1.5707963, 0, 0, 0.1, 3.5, [1.0 inf 0.05 1.0]"
    >>> ends = beam_end_cells(parse_log_text(f"{odom}; {scan}"), COURSE_PARAMS)
    >>> (int(ends.robot_x[0]), int(ends.robot_y[0])), ends.end_x.tolist(), ends.end_y.tolist()
    ((150, 150), [190, 149], [150, 110])
    """
    frame = _map_frame(params)
    scans = len(records)
    counts = np.array([len(record.ranges) for record in records], dtype=np.int64)
    beam_offsets = np.zeros(scans + 1, dtype=np.int64)
    np.cumsum(counts, out=beam_offsets[1:])
    per_scan = np.array(
        [
            (
                record.position[0],
                record.position[1],
                _quaternion_yaw(*record.orientation) + record.angle_min,
                record.angle_increment,
                record.range_min,
                record.range_max,
                record.line,
            )
            for record in records
        ],
        dtype=np.float64,
    ).reshape(scans, 7)
    robot_x, robot_y, first_bearing, increment, range_min, range_max, lines = per_scan.T
    robot_cell_x, robot_cell_y = _check_cells(*_world_to_cell(frame, robot_x, robot_y), lines, "the robot")

    if scans:
        ranges = np.concatenate([np.asarray(record.ranges, dtype=np.float64).reshape(-1) for record in records])
    else:
        ranges = np.empty(0)
    scan_of_beam = np.repeat(np.arange(scans), counts)
    index_in_scan = np.arange(ranges.size) - beam_offsets[scan_of_beam]
    used = (range_min[scan_of_beam] < ranges) & (ranges < range_max[scan_of_beam])
    scan_of_beam = scan_of_beam[used]
    distance = ranges[used]
    bearing = first_bearing[scan_of_beam] + index_in_scan[used].astype(np.float64) * increment[scan_of_beam]
    angles = bearing.tolist()
    cos_bearing = np.fromiter(map(math.cos, angles), dtype=np.float64, count=len(angles))
    sin_bearing = np.fromiter(map(math.sin, angles), dtype=np.float64, count=len(angles))
    hit_x = robot_x[scan_of_beam] + distance * cos_bearing
    hit_y = robot_y[scan_of_beam] + distance * sin_bearing
    end_x, end_y = _check_cells(*_world_to_cell(frame, hit_x, hit_y), lines[scan_of_beam], "a beam's hit")
    beam_starts = np.searchsorted(scan_of_beam, np.arange(scans + 1), side="left").astype(np.int64)
    return BeamEnds(robot_cell_x, robot_cell_y, beam_starts, end_x, end_y)


def trace_beams(start_x: np.ndarray, start_y: np.ndarray, end_x: np.ndarray, end_y: np.ndarray) -> Traversal:
    """The course's raytrace of every beam ``start -> end`` at once (int arrays, one entry a beam).

    >>> walk = trace_beams(np.array([0, 5]), np.array([0, 5]), np.array([2, 5]), np.array([1, 5]))
    >>> list(zip(walk.x.tolist(), walk.y.tolist(), walk.recorded.tolist()))
    [(0, 0, True), (1, 0, True), (1, 1, True), (2, 1, False), (5, 5, False)]
    >>> walk.starts.tolist()
    [0, 4, 5]
    """
    packed, starts = _packed_walk(start_x, start_y, end_x, end_y)
    x = _low_word(packed).copy()
    y = ((packed - x) >> 32).astype(np.int32)
    recorded = np.ones(starts[-1], dtype=bool)
    recorded[starts[1:] - 1] = False
    return Traversal(x, y, recorded, starts)


def _low_word(packed: np.ndarray) -> np.ndarray:
    """The low 32 bits of each int64, as an int32 view."""
    return packed.view(np.int32)[0 if sys.byteorder == "little" else 1 :: 2]


def _high_word(packed: np.ndarray) -> np.ndarray:
    """The high 32 bits of each int64, as an int32 view."""
    return packed.view(np.int32)[1 if sys.byteorder == "little" else 0 :: 2]


def _packed_walk(
    start_x: np.ndarray, start_y: np.ndarray, end_x: np.ndarray, end_y: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``trace_beams`` with each entry's cell packed as ``y * 2**32 + x`` (int64), and its ``starts``.

    One cumulative sum builds both coordinates. For a cell with x >= 0 the
    high word is y; for x < 0 it is y - 1, but such a cell is outside any map.
    """
    start_x = np.asarray(start_x, dtype=np.int64).reshape(-1)
    start_y = np.asarray(start_y, dtype=np.int64).reshape(-1)
    end_x = np.asarray(end_x, dtype=np.int64).reshape(-1)
    end_y = np.asarray(end_y, dtype=np.int64).reshape(-1)
    beams = start_x.size
    dx = np.abs(end_x - start_x)
    dy = np.abs(end_y - start_y)
    step_x = np.where(end_x > start_x, 1, -1)
    step_y = np.where(end_y > start_y, 1, -1)
    # Enumerate the moves along the shorter axis (the minor moves) and place
    # the major moves between them: far fewer rows than cells.
    y_minor = dy <= dx
    major = np.where(y_minor, dx, dy)
    minor = np.where(y_minor, dy, dx)
    minor_offsets = np.zeros(beams + 1, dtype=np.intp)
    np.cumsum(minor, out=minor_offsets[1:])
    moves = int(minor_offsets[-1])
    longest = int(major.max(initial=0))
    # int32 is faster, and exact while the products below and the move count fit.
    work: type[np.signedinteger[Any]] = np.int32 if 4 * (longest + 1) ** 2 < 2**31 and moves < 2**31 else np.int64
    beam_of_move = np.repeat(np.arange(beams), minor)
    in_y_mode = y_minor[beam_of_move]
    y_mode = in_y_mode.astype(work)
    move_major = major.astype(work)[beam_of_move]
    move_minor = minor.astype(work)[beam_of_move]
    move = np.arange(moves, dtype=work) - minor_offsets[:-1].astype(work)[beam_of_move]
    # The walk's error before minor move m is (2m + 1) * major - (2k + 1) * minor
    # after k major moves; a y-move waits while it is > 0, an x-move while it is >= 0
    # (on 0 the walk moves y), so the major moves before m are a ceiling or a floor.
    crossing = (2 * move + 1) * move_major
    major_before = (crossing + move_minor - y_mode) // (2 * move_minor)
    # Error exactly 0 at a y-move: the walk records one extra cell, one x-move ahead.
    tie = crossing == (2 * major_before + 2 * y_mode - 1) * move_minor
    ties_so_far = np.zeros(moves + 1, dtype=np.intp)
    np.cumsum(tie, out=ties_so_far[1:])
    ties = ties_so_far[minor_offsets[1:]] - ties_so_far[minor_offsets[:-1]]

    # Entries of a beam: its dx + dy recorded walk cells, its tie cells, its end cell.
    counts = dx + dy + 1 + ties
    starts = np.zeros(beams + 1, dtype=np.intp)
    np.cumsum(counts, out=starts[1:])
    # The entry a minor move arrives at: the major moves, minor moves and tie cells before it.
    base = starts[:-1] - ties_so_far[minor_offsets[:-1]] - minor_offsets[:-1]
    arrival = base[beam_of_move] + np.arange(moves) + major_before + 1 + ties_so_far[1:]

    # Each entry is its predecessor plus a delta: a major move by default, a
    # minor move where one arrives, and at a beam's first entry the jump from
    # the previous beam's end. A tie cell sits one x-move ahead of the walk,
    # so the y-move after it also steps back in x.
    move_step_x = step_x[beam_of_move]
    move_step_y = step_y[beam_of_move] << 32
    delta = np.repeat(np.where(y_minor, step_x, step_y << 32), counts)
    delta[arrival] = np.where(in_y_mode, move_step_y - np.where(tie, move_step_x, 0), move_step_x)
    x_tie = tie & ~in_y_mode
    x_tie_arrival = arrival[x_tie]
    delta[x_tie_arrival - 2] = move_step_x[x_tie]  # the tie cell
    delta[x_tie_arrival - 1] = move_step_y[x_tie] - move_step_x[x_tie]  # the y-move back from it
    delta[starts[:-1]] = ((start_y - np.concatenate(([0], end_y[:-1]))) << 32) + (
        start_x - np.concatenate(([0], end_x[:-1]))
    )
    return np.cumsum(delta), starts


def _segment_bounds(
    x: np.ndarray, y: np.ndarray, starts: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per segment ``starts[s]:starts[s + 1]``: non-empty?, min x, min y, max x, max y (sentinels when empty)."""
    segments = starts.size - 1
    present = np.diff(starts) > 0
    lows_x = np.full(segments, np.iinfo(np.int64).max)
    lows_y = lows_x.copy()
    highs_x = np.full(segments, np.iinfo(np.int64).min)
    highs_y = highs_x.copy()
    if present.any():
        first = starts[:-1][present]
        lows_x[present] = np.minimum.reduceat(x, first)
        lows_y[present] = np.minimum.reduceat(y, first)
        highs_x[present] = np.maximum.reduceat(x, first)
        highs_y[present] = np.maximum.reduceat(y, first)
    return present, lows_x, lows_y, highs_x, highs_y


def _kept_starts(keep: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Where each segment ``starts[s]:starts[s + 1]`` of ``keep`` begins once compressed by it."""
    counts = np.zeros(starts.size - 1, dtype=np.intp)
    present = np.diff(starts) > 0
    if present.any():
        counts[present] = np.add.reduceat(keep, starts[:-1][present], dtype=np.intp)
    kept_starts = np.zeros(starts.size, dtype=np.intp)
    np.cumsum(counts, out=kept_starts[1:])
    return kept_starts


def _in_bounds(x: np.ndarray, y: np.ndarray, width: int, height: int) -> np.ndarray:
    return (x >= 0) & (x < width) & (y >= 0) & (y < height)


def build_reference_maps(records: Sequence[ScanRecord], params: MapParams) -> ReferenceMaps:
    """The reference's maps for ``records`` on the map ``params`` describes.

    >>> from mapkit.core.case import MapParams
    >>> from mapkit.core.course_log import parse_log_text
    >>> line = "1, 5, odom, 1.5, 1.5, 0, 0, 0, 0, 1; 2, 7, laser, 0, 6.28, 1.5707963, 0, 0, 0.1, 9.5, [3.0 inf 3.0 1.2]"
    >>> maps = build_reference_maps(parse_log_text(line), MapParams("odom", 1.0, 6, 4, 0.0, 0.0, 0.0, 1))
    >>> print(grid_text(maps.c_map))
    ??????
    ??????
    ____#?
    ?#????
    >>> print(grid_text(maps.inflated))
    ??????
    ????+?
    _+_+#+
    +#+?+?
    >>> maps.touched_bounds
    [(0, 0, 4, 1)]
    """
    width, height = params.width, params.height
    ends = beam_end_cells(records, params)
    e_map = new_grid_map(params).cells()
    c_map = e_map.copy()
    e_flat = e_map.reshape(-1)
    c_flat = c_map.reshape(-1)

    end_inside = _in_bounds(ends.end_x, ends.end_y, width, height)
    end_flat = (ends.end_y * width + ends.end_x)[end_inside]
    e_flat[end_flat] = OCCUPIED
    inside_so_far = np.zeros(end_inside.size + 1, dtype=np.int64)
    np.cumsum(end_inside, out=inside_so_far[1:])
    end_starts = inside_so_far[ends.beam_starts]
    end_bounds = _segment_bounds(ends.end_x[end_inside], ends.end_y[end_inside], end_starts)

    scans = len(records)
    scan_of_beam = np.repeat(np.arange(scans), np.diff(ends.beam_starts))
    beam_cells = np.abs(ends.end_x - ends.robot_x[scan_of_beam]) + np.abs(ends.end_y - ends.robot_y[scan_of_beam])
    cells_so_far = np.zeros(beam_cells.size + 1, dtype=np.int64)
    np.cumsum(beam_cells + 1, out=cells_so_far[1:])
    scan_cells = cells_so_far[ends.beam_starts]

    flat_type = np.int32 if width * height < 2**31 else np.int64
    free_bounds = [np.empty(0, dtype=bool), *(np.empty(0, dtype=np.int64) for _ in range(4))]
    first_scan = 0
    while first_scan < scans:
        # As many scans as fit in a batch (at least one).
        last_scan = int(np.searchsorted(scan_cells, scan_cells[first_scan] + _BATCH_CELLS, side="right")) - 1
        last_scan = min(max(last_scan, first_scan + 1), scans)
        beam_range = slice(ends.beam_starts[first_scan], ends.beam_starts[last_scan])
        batch_scans = scan_of_beam[beam_range]
        packed, entry_starts = _packed_walk(
            ends.robot_x[batch_scans],
            ends.robot_y[batch_scans],
            ends.end_x[beam_range],
            ends.end_y[beam_range],
        )
        # Negative words wrap to huge unsigned ones: one comparison per axis,
        # and a wrong high word (x < 0) never passes the low word's test.
        keep = (_low_word(packed).view(np.uint32) < width) & (_high_word(packed).view(np.uint32) < height)
        keep[entry_starts[1:] - 1] = False  # each beam's end cell is not a traversal cell
        kept = packed[keep]
        kept_x = _low_word(kept)
        kept_y = _high_word(kept)
        free_flat = kept_y.astype(flat_type) * width + kept_x
        batch_beam_starts = ends.beam_starts[first_scan : last_scan + 1] - ends.beam_starts[first_scan]
        free_starts = _kept_starts(keep, entry_starts[batch_beam_starts])
        # Scan order matters (a later scan overwrites), and within a scan the
        # end cells are written after all free cells.
        for scan in range(last_scan - first_scan):
            c_flat[free_flat[free_starts[scan] : free_starts[scan + 1]]] = FREE
            end_range = slice(end_starts[first_scan + scan], end_starts[first_scan + scan + 1])
            c_flat[end_flat[end_range]] = OCCUPIED
        batch_bounds = _segment_bounds(kept_x, kept_y, free_starts)
        free_bounds = [np.concatenate((done, new)) for done, new in zip(free_bounds, batch_bounds, strict=True)]
        first_scan = last_scan

    present = free_bounds[0] | end_bounds[0]
    low_x = np.minimum(free_bounds[1], end_bounds[1]).tolist()
    low_y = np.minimum(free_bounds[2], end_bounds[2]).tolist()
    high_x = np.maximum(free_bounds[3], end_bounds[3]).tolist()
    high_y = np.maximum(free_bounds[4], end_bounds[4]).tolist()
    touched_bounds: list[tuple[int, int, int, int] | None] = [
        (low_x[s], low_y[s], high_x[s], high_y[s]) if present[s] else None for s in range(scans)
    ]
    return ReferenceMaps(e_map, c_map, inflate(c_map, params.radius), touched_bounds)


def inflate(cells: np.ndarray, radius: int) -> np.ndarray:
    """A copy of ``cells`` ([y, x]) where every cell within ``radius`` cells of an occupied one is C-space.

    Within means ``dx*dx + dy*dy <= radius*radius``; occupied cells stay occupied.

    >>> cells = np.full((5, 7), UNKNOWN, dtype=np.int8)
    >>> cells[2, 3] = OCCUPIED
    >>> cells[4, 0] = FREE
    >>> print(grid_text(inflate(cells, 2)))
    _??+???
    ??+++??
    ?++#++?
    ??+++??
    ???+???
    """
    cells = np.asarray(cells)
    obstacles = cells == OCCUPIED
    height, width = obstacles.shape
    near = np.zeros_like(obstacles)
    if radius >= 0 and obstacles.any():
        # Occupied cells to the left of each column, per row: a window's count
        # is a difference of two of them, so each row offset costs one pass.
        before = np.zeros((height, width + 1), dtype=np.int32)
        np.cumsum(obstacles, axis=1, out=before[:, 1:])
        columns = np.arange(width)
        for dy in range(min(radius, height - 1) + 1):
            half = math.isqrt(radius * radius - dy * dy)
            low = np.clip(columns - half, 0, width)
            high = np.clip(columns + half + 1, 0, width)
            row_has = before[:, high] > before[:, low]
            near[: height - dy] |= row_has[dy:]
            if dy:
                near[dy:] |= row_has[: height - dy]
    inflated: np.ndarray = cells.copy()
    inflated[near & ~obstacles] = C_SPACE
    return inflated


_TEXT = {UNKNOWN: "?", FREE: "_", C_SPACE: "+", OCCUPIED: "#"}


def grid_text(cells: np.ndarray) -> str:
    """A text picture of ``cells`` ([y, x]), top line the highest y as in the PNGs.

    ``?`` unknown, ``_`` free, ``#`` occupied, ``+`` C-space, ``!`` any other value.

    >>> print(grid_text(np.array([[-2, 0], [-1, -128]], dtype=np.int8)))
    ?+
    #_
    """
    rows = np.asarray(cells).tolist()
    return "\n".join("".join(_TEXT.get(value, "!") for value in row) for row in reversed(rows))

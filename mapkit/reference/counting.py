"""The counting reference: a map that is right despite noise, from hit and miss counts per cell (staff only).

Each cell keeps a count. A beam that ends in a cell adds ``hit`` to it; a
beam that passes through a cell (the course's raytrace, start included,
end excluded) subtracts ``miss``. After the last scan a cell that some
beam touched is occupied when its count is at least ``occupied``, free
when it is at most ``free``, and unknown in between; a cell no beam
touched stays unknown. The count is the log-odds of occupancy with
integer steps, without a prior and without clamping: one wrong reading
cannot make a wall, and a mover leaves a cell once more beams have seen
through it than have stopped in it.

The beams used, their end cells and the raytrace are the C-level
reference's (``mapkit.reference.fast``). ``build_counting_map`` counts a
whole run at once; ``CountingGrid`` counts scan by scan, as a student's
``CountingMapping.update_map`` would, and after the last scan holds the
same map.

>>> from mapkit.core.case import MapParams
>>> from mapkit.core.course_log import parse_log_text
>>> odom = "1, 5, odom, 0.5, 0.5, 0, 0, 0, 0, 1"
>>> scan = "2, 7, laser, 0, 0, 0, 0, 0, 0.1, 9.5, [{}]"
>>> lines = [f"{odom}; {scan.format(r)}" for r in ("3.0", "1.2", "3.0")]  # one beam a scan, along x
>>> print(grid_text(build_counting_map(parse_log_text("\\n".join(lines)), MapParams("m", 1.0, 5, 1, 0, 0, 0, 1))))
_?_#?

Cell 3 holds two hits (12), a wall; cell 1 one hit and two passes (4), not
sure yet; cells 0 and 2 only passes, free; cell 4 was never seen.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from mapkit.core.case import MapParams
from mapkit.core.cells import FREE, OCCUPIED, UNKNOWN
from mapkit.core.course_log import ScanRecord
from mapkit.reference.fast import beam_end_cells, grid_text, trace_beams

__all__ = [
    "COUNTING_RULE",
    "ONE_HIT_RULE",
    "BeamCounts",
    "CountingGrid",
    "CountingRule",
    "ScanWrite",
    "build_counting_map",
    "classify",
    "count_beams",
    "grid_text",
]

_BATCH_CELLS = 1 << 21  # traversal entries per batch, to bound memory


class CountingRule(NamedTuple):
    """How counts become cells; weights and thresholds are whole numbers, so every order of adding agrees."""

    hit: int  # added for a beam that ends in the cell
    miss: int  # subtracted for a beam that passes through it
    occupied: int  # a count at or above this is occupied
    free: int  # a count at or below this is free


# A hit outweighs six passes: with range noise about a cell wide, the beams
# that read long pass through a wall's own cell about as often as beams end
# in it, so equal weights would wear walls away. Two hits make a wall (less
# what the passes took), one net pass makes free space.
COUNTING_RULE = CountingRule(hit=6, miss=1, occupied=12, free=-1)
# The same with a single hit enough for a wall: what the noise level must not reward.
ONE_HIT_RULE = COUNTING_RULE._replace(occupied=COUNTING_RULE.hit)


class BeamCounts(NamedTuple):
    hits: np.ndarray  # int32 [y, x]: beams that ended in the cell
    misses: np.ndarray  # int32 [y, x]: beams that passed through it


def count_beams(records: Sequence[ScanRecord], params: MapParams) -> BeamCounts:
    """How many used beams of ``records`` ended in, and passed through, each cell of the map ``params`` describes.

    >>> from mapkit.core.course_log import parse_log_text
    >>> line = "1, 5, odom, 0.5, 0.5, 0, 0, 0, 0, 1; 2, 7, laser, 0, 3.14159, 3.14159, 0, 0, 0.1, 9.5, [2.0 9.9]"
    >>> counts = count_beams(parse_log_text(line), MapParams("m", 1.0, 4, 1, 0, 0, 0, 1))
    >>> counts.hits.tolist(), counts.misses.tolist()
    ([[0, 0, 1, 0]], [[1, 1, 0, 0]])
    """
    width, height = params.width, params.height
    ends = beam_end_cells(records, params)
    scan_of_beam = np.repeat(np.arange(len(records)), np.diff(ends.beam_starts))
    start_x, start_y = ends.robot_x[scan_of_beam], ends.robot_y[scan_of_beam]
    inside = (ends.end_x >= 0) & (ends.end_x < width) & (ends.end_y >= 0) & (ends.end_y < height)
    hits = np.bincount((ends.end_y * width + ends.end_x)[inside], minlength=width * height)
    misses = np.zeros(width * height, dtype=np.int64)
    cells_so_far = np.cumsum(np.abs(ends.end_x - start_x) + np.abs(ends.end_y - start_y) + 1)
    first = 0
    while first < len(start_x):
        done_before = cells_so_far[first - 1] if first else 0
        last = max(int(np.searchsorted(cells_so_far, done_before + _BATCH_CELLS, side="right")), first + 1)
        beams = slice(first, last)
        walk = trace_beams(start_x[beams], start_y[beams], ends.end_x[beams], ends.end_y[beams])
        keep = walk.recorded & (walk.x >= 0) & (walk.x < width) & (walk.y >= 0) & (walk.y < height)
        flat = walk.y[keep].astype(np.int64) * width + walk.x[keep]
        misses += np.bincount(flat, minlength=width * height)
        first = last
    shape = (height, width)
    return BeamCounts(hits.reshape(shape).astype(np.int32), misses.reshape(shape).astype(np.int32))


def classify(counts: BeamCounts, rule: CountingRule = COUNTING_RULE) -> np.ndarray:
    """The int8 ``[y, x]`` map the counts make under ``rule``."""
    count = counts.hits.astype(np.int64) * rule.hit - counts.misses.astype(np.int64) * rule.miss
    return _cells(count, (counts.hits > 0) | (counts.misses > 0), rule)


def _cells(count: np.ndarray, touched: np.ndarray, rule: CountingRule) -> np.ndarray:
    cells = np.full(count.shape, UNKNOWN, dtype=np.int8)
    cells[touched & (count <= rule.free)] = FREE
    cells[touched & (count >= rule.occupied)] = OCCUPIED
    return cells


def build_counting_map(
    records: Sequence[ScanRecord], params: MapParams, rule: CountingRule = COUNTING_RULE
) -> np.ndarray:
    """The counting reference's final map of ``records`` (int8 ``[y, x]``)."""
    return classify(count_beams(records, params), rule)


class ScanWrite(NamedTuple):
    """The cells one scan touched, with their values after it; ``bounds`` is None when it touched none."""

    x: np.ndarray  # int64 cell columns
    y: np.ndarray  # int64 cell rows
    values: np.ndarray  # int8
    bounds: tuple[int, int, int, int] | None  # min_x, min_y, max_x, max_y, inclusive


class CountingGrid:
    """The counts of a ``width`` x ``height`` map, scan by scan.

    >>> grid = CountingGrid(5, 1)
    >>> for _ in range(2):
    ...     write = grid.add_scan(0, 0, np.array([3]), np.array([0]))
    >>> write.x.tolist(), write.values.tolist(), write.bounds
    ([0, 1, 2, 3], [0, 0, 0, -2], (0, 0, 3, 0))
    >>> print(grid_text(grid.current_map()))
    ___#?
    """

    def __init__(self, width: int, height: int, rule: CountingRule = COUNTING_RULE) -> None:
        self.width = width
        self.height = height
        self.rule = rule
        self._count = np.zeros(width * height, dtype=np.int64)
        self._touched = np.zeros(width * height, dtype=bool)

    def add_scan(self, robot_x: int, robot_y: int, end_x: np.ndarray, end_y: np.ndarray) -> ScanWrite:
        """Count one scan: the robot's cell and the end cells of its used beams (int arrays)."""
        end_x = np.asarray(end_x, dtype=np.int64).reshape(-1)
        end_y = np.asarray(end_y, dtype=np.int64).reshape(-1)
        walk = trace_beams(np.full(end_x.size, robot_x), np.full(end_y.size, robot_y), end_x, end_y)
        walk_x, walk_y = walk.x.astype(np.int64), walk.y.astype(np.int64)
        inside = (walk_x >= 0) & (walk_x < self.width) & (walk_y >= 0) & (walk_y < self.height)
        flat = walk_y * self.width + walk_x
        # The entries that are no traversal cell are each beam's end cell.
        np.add.at(self._count, flat[inside & walk.recorded], -self.rule.miss)
        np.add.at(self._count, flat[inside & ~walk.recorded], self.rule.hit)
        cells = np.unique(flat[inside])
        self._touched[cells] = True
        values = _cells(self._count[cells], np.ones(cells.size, dtype=bool), self.rule)
        y, x = np.divmod(cells, self.width)
        bounds = (int(x.min()), int(y.min()), int(x.max()), int(y.max())) if cells.size else None
        return ScanWrite(x, y, values, bounds)

    def current_map(self) -> np.ndarray:
        """The map after the scans so far (int8 ``[y, x]``)."""
        return _cells(self._count, self._touched, self.rule).reshape(self.height, self.width)

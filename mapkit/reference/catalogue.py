"""The catalogue of known mistakes: what students get wrong, each as a variant of the vectorized reference.

Every entry names one mistake students make, the step of the task it gets
wrong (the numbered steps of the student file's ``update_map`` and
``inflate_map``), and the level it must cost on the graded cases. It is
written as one exact replacement in ``mapkit/reference/vectorized_mapping.py``
(``old`` by ``new``), so the variant is the correct solution but for that
one mistake, and runs at the vectorized solution's speed: the audit
(``python -m mapkit.grader audit``) grades every entry on every case through the
grader's own sandbox and scoring.

What a level means, checked by the audit on the graded cases (a run that
loses the E points loses the C point too: the C point needs the C map,
whose walls the E check reads):

* ``"E"``: it must cost the E points on at least one case: it moves or
  loses walls, or the run fails;
* ``"C"``: it must cost the C point on at least one case and the E points
  on none: the walls are right, so an E-level solution is not punished;
* ``"both"``: it must cost the E points on one case and the C point alone
  on another: a C-level slip that moves walls only where the run revisits.

A variant of this catalogue is staff material: it is the solution with one
line changed, so it lives with the solutions and is never shipped.

>>> len(MISTAKES) >= 25, len({m.name for m in MISTAKES}) == len(MISTAKES)
(True, True)
>>> text = mistake_text(BASE.read_text(encoding="utf-8"), by_name("rectangle_one_short"))
>>> "update.width = max_x - min_x\\n" in text
True
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from enum import Enum
from pathlib import Path
from typing import Literal, NamedTuple

from mapkit.reference.errors import ReferenceSolutionError

__all__ = [
    "BASE",
    "MISTAKES",
    "CatalogueError",
    "Level",
    "Mistake",
    "Step",
    "by_name",
    "mistake_text",
    "select",
]

BASE = Path(__file__).with_name("vectorized_mapping.py")

Level = Literal["E", "C", "both"]


class Step(Enum):
    """The step of the task a mistake gets wrong, as the student file numbers them."""

    BEAMS = "update_map step 2: which beams count"
    BEARING = "update_map step 3: the beam's bearing and end point"
    CELLS = "update_map step 4: map frame to cell index"
    BOUNDS = "is_in_bounds: which cells are in the map"
    FREE = "update_map step 6: the free cells"
    ORDER = "update_map step 6: free cells before end cells"
    UPDATE = "update_map step 7: the update"
    INFLATION = "inflate_map"


class CatalogueError(ReferenceSolutionError):
    """A mistake does not apply to the base solution, or a name is unknown; the message says which and what to do."""


class Mistake(NamedTuple):
    name: str
    description: str
    step: Step
    costs: Level
    old: str  # the snippet of mapkit/reference/vectorized_mapping.py it replaces, there exactly once
    new: str


def mistake_text(base: str, mistake: Mistake) -> str:
    """The submission a student with ``mistake`` hands in: ``base`` with its one replacement and a first line."""
    found = base.count(mistake.old)
    if found != 1:
        raise CatalogueError(
            f"{BASE}: mistake {mistake.name!r} expects its snippet exactly once, found it {found} times: "
            f"{mistake.old.strip()[:70]!r}; update the entry in mapkit/reference/catalogue.py"
        )
    return f"# Mistake {mistake.name}: {mistake.description}\n" + base.replace(mistake.old, mistake.new)


_CELLS = "        return as_cells(map_x / resolution), as_cells(map_y / resolution)\n"
_ORIGIN = "        dx = x - origin.position.x\n        dy = y - origin.position.y\n"
_USED = "        used = (scan.range_min < ranges) & (ranges < scan.range_max)\n"
_BEARINGS = "(robot_yaw + scan.angle_min + beams.astype(np.float64) * scan.angle_increment)"
_BOUNDS = "(0 <= x) & (x < grid_map.get_width()) & (0 <= y) & (y < grid_map.get_height())"
_WRITES = "        cells[free_y, free_x] = self.free_space\n        cells[end_y, end_x] = self.occupied_space\n"
_RECTANGLE = "        update.width = max_x - min_x + 1\n        update.height = max_y - min_y + 1\n"
_DATA = "        update.data = cells[min_y : max_y + 1, min_x : max_x + 1].reshape(-1).copy()\n"
_DISC = "                if dx * dx + dy * dy > radius * radius:\n"
_DILATION = (
    "        near = np.zeros_like(obstacles)\n"
    "        radius = self.radius\n"
    "        for dy in range(-radius, radius + 1):\n"
    "            for dx in range(-radius, radius + 1):\n" + _DISC + "                    continue\n"
    "                # near[y + dy, x + dx] |= obstacles[y, x], cut to the map.\n"
    "                near[max(dy, 0) : height + min(dy, 0), max(dx, 0) : width + min(dx, 0)] |= obstacles[\n"
    "                    max(-dy, 0) : height + min(-dy, 0), max(-dx, 0) : width + min(-dx, 0)\n"
    "                ]\n"
)
_MARK = "        ys, xs = np.nonzero(near & ~obstacles & (cells != self.c_space))\n"


def _bounds(old: str, new: str) -> str:
    """The bounds check with its one comparison ``old`` written ``new``."""
    return _BOUNDS.replace(old, new)


MISTAKES: tuple[Mistake, ...] = (
    # --- where a point lands: world to cell ------------------------------------------------------------------
    Mistake(
        "round_cells",
        "cell indices with round() instead of int()'s truncation",
        Step.CELLS,
        "E",
        _CELLS,
        "        return np.round(map_x / resolution).astype(np.int64), np.round(map_y / resolution).astype(np.int64)\n",
    ),
    Mistake(
        "floor_cells",
        "cell indices with floor(), which differs from int() on negative offsets (left of or below the map)",
        Step.CELLS,
        "E",
        _CELLS,
        "        return np.floor(map_x / resolution).astype(np.int64), np.floor(map_y / resolution).astype(np.int64)\n",
    ),
    Mistake(
        "int_before_origin",
        "int() applied before subtracting the origin: int(x / resolution) - int(origin_x / resolution)",
        Step.CELLS,
        "E",
        _CELLS,
        "        return (\n"
        "            as_cells(x / resolution) - int(origin.position.x / resolution),\n"
        "            as_cells(y / resolution) - int(origin.position.y / resolution),\n"
        "        )\n",
    ),
    Mistake(
        "origin_added",
        "the map origin added instead of subtracted",
        Step.CELLS,
        "E",
        _ORIGIN,
        "        dx = x + origin.position.x\n        dy = y + origin.position.y\n",
    ),
    Mistake(
        "cells_transposed",
        "cells written as grid_map[y, x]: the map transposed, and a cell past a non-square map's side refused",
        Step.CELLS,
        "E",
        "            grid_map[x, y] = value\n",
        "            grid_map[y, x] = value\n",
    ),
    # --- which beams count -----------------------------------------------------------------------------------
    Mistake(
        "range_min_inclusive",
        "readings equal to range_min used (range_min <= r)",
        Step.BEAMS,
        "E",
        _USED,
        "        used = (scan.range_min <= ranges) & (ranges < scan.range_max)\n",
    ),
    Mistake(
        "range_max_inclusive",
        "readings equal to range_max used (r <= range_max)",
        Step.BEAMS,
        "E",
        _USED,
        "        used = (scan.range_min < ranges) & (ranges <= scan.range_max)\n",
    ),
    Mistake(
        "nan_not_skipped",
        "the range check written as not (r <= range_min or r >= range_max): nan passes it and int() of nan fails",
        Step.BEAMS,
        "E",
        _USED,
        "        used = ~((ranges <= scan.range_min) | (ranges >= scan.range_max))\n",
    ),
    Mistake(
        "range_max_not_checked",
        "only range_min checked: readings at or past range_max used, and int() of an end at inf (or nan) fails",
        Step.BEAMS,
        "E",
        _USED,
        "        used = scan.range_min < ranges\n",
    ),
    Mistake(
        "inf_as_range_max",
        "a reading of inf taken as range_max and used (r <= range_max): a wall where the beam saw nothing",
        Step.BEAMS,
        "E",
        _USED,
        "        ranges = np.where(np.isinf(ranges), scan.range_max, ranges)\n"
        "        used = (scan.range_min < ranges) & (ranges <= scan.range_max)\n",
    ),
    # --- the bearing and the end point -----------------------------------------------------------------------
    Mistake(
        "bearing_without_yaw",
        "the beam's bearing without the robot's yaw",
        Step.BEARING,
        "E",
        _BEARINGS,
        "(scan.angle_min + beams.astype(np.float64) * scan.angle_increment)",
    ),
    Mistake(
        "bearing_without_angle_min",
        "the beam's bearing without scan.angle_min",
        Step.BEARING,
        "E",
        _BEARINGS,
        "(robot_yaw + beams.astype(np.float64) * scan.angle_increment)",
    ),
    Mistake(
        "beams_counted_from_one",
        "beam i's bearing counted from i + 1",
        Step.BEARING,
        "E",
        _BEARINGS,
        "(robot_yaw + scan.angle_min + (beams + 1).astype(np.float64) * scan.angle_increment)",
    ),
    Mistake(
        "increment_from_angle_max",
        "the angle step computed as (angle_max - angle_min) / (beams - 1) instead of scan.angle_increment",
        Step.BEARING,
        "E",
        _BEARINGS,
        "(robot_yaw + scan.angle_min + beams.astype(np.float64) * "
        "((scan.angle_max - scan.angle_min) / (len(scan.ranges) - 1)))",
    ),
    Mistake(
        "cos_sin_swapped",
        "the end point with sin for x and cos for y",
        Step.BEARING,
        "E",
        "        hit_x = robot_x + ranges * cos_b\n        hit_y = robot_y + ranges * sin_b\n",
        "        hit_x = robot_x + ranges * sin_b\n        hit_y = robot_y + ranges * cos_b\n",
    ),
    # --- the bounds check ------------------------------------------------------------------------------------
    Mistake(
        "right_edge_inclusive",
        "the bounds check written x <= width: a cell in column width is written, and the map refuses it (IndexError)",
        Step.BOUNDS,
        "E",
        _BOUNDS,
        _bounds("(x < grid_map.get_width())", "(x <= grid_map.get_width())"),
    ),
    Mistake(
        "top_edge_inclusive",
        "the bounds check written y <= height: a cell in row height is written, and the map refuses it (IndexError)",
        Step.BOUNDS,
        "E",
        _BOUNDS,
        _bounds("(y < grid_map.get_height())", "(y <= grid_map.get_height())"),
    ),
    Mistake(
        "left_column_excluded",
        "the bounds check written x > 0: column 0 is never written",
        Step.BOUNDS,
        "E",
        _BOUNDS,
        _bounds("(0 <= x)", "(0 < x)"),
    ),
    Mistake(
        "bottom_row_excluded",
        "the bounds check written y > 0: row 0 is never written",
        Step.BOUNDS,
        "E",
        _BOUNDS,
        _bounds("(0 <= y)", "(0 < y)"),
    ),
    Mistake(
        "last_column_excluded",
        "the bounds check written x < width - 1: the last column is never written",
        Step.BOUNDS,
        "E",
        _BOUNDS,
        _bounds("(x < grid_map.get_width())", "(x < grid_map.get_width() - 1)"),
    ),
    Mistake(
        "last_row_excluded",
        "the bounds check written y < height - 1: the last row is never written",
        Step.BOUNDS,
        "E",
        _BOUNDS,
        _bounds("(y < grid_map.get_height())", "(y < grid_map.get_height() - 1)"),
    ),
    # --- free cells and their order --------------------------------------------------------------------------
    Mistake(
        "occupied_before_free",
        "a scan's end cells marked before its free cells, so other beams of the scan clear its walls",
        Step.ORDER,
        "E",
        _WRITES,
        "        cells[end_y, end_x] = self.occupied_space\n        cells[free_y, free_x] = self.free_space\n",
    ),
    Mistake(
        "free_overwrites_walls",
        "each beam's free cells and end cell marked beam by beam, so later beams of a scan clear earlier ones' walls",
        Step.ORDER,
        "E",
        _WRITES,
        "        # Beam by beam: its free cells, then its end cell; the last write of a cell wins.\n"
        "        key = np.concatenate((2 * free_beam, 2 * end_beam + 1))\n"
        "        order = np.argsort(key, kind='stable')[::-1]\n"
        "        flat = (written_y * cells.shape[1] + written_x)[order]\n"
        "        values = np.concatenate((np.full(free_x.size, self.free_space), np.full(end_x.size, "
        "self.occupied_space)))[order]\n"
        "        _, last = np.unique(flat, return_index=True)\n"
        "        cells.reshape(-1)[flat[last]] = values[last]\n",
    ),
    Mistake(
        "robot_cell_rounded",
        "the raytrace started from the robot's cell rounded, not truncated",
        Step.FREE,
        "E",
        "        return int(robot[0][0]), int(robot[1][0]), end_x, end_y\n",
        "        start = self.world_to_cell(grid_map, np.array([robot_x + grid_map.get_resolution() / 2]), "
        "np.array([robot_y + grid_map.get_resolution() / 2]))\n"
        "        return int(start[0][0]), int(start[1][0]), end_x, end_y\n",
    ),
    Mistake(
        "raytrace_without_tie_cell",
        "a plain Bresenham walk: the course's extra cell on an exact tie is not marked free",
        Step.FREE,
        "E",
        "        tie = (2 * i_before + 1) * dy_j == (2 * j + 1) * dx_j\n",
        "        tie = np.zeros(of_y.size, dtype=bool)\n",
    ),
    # --- the update ------------------------------------------------------------------------------------------
    Mistake(
        "rectangle_from_end_cells",
        "the update's rectangle from the end cells only, missing the free cells outside it",
        Step.UPDATE,
        "C",
        "        min_x, max_x = int(written_x.min()), int(written_x.max())\n"
        "        min_y, max_y = int(written_y.min()), int(written_y.max())\n",
        "        ends_x, ends_y = (end_x, end_y) if end_x.size else (written_x, written_y)\n"
        "        min_x, max_x = int(ends_x.min()), int(ends_x.max())\n"
        "        min_y, max_y = int(ends_y.min()), int(ends_y.max())\n",
    ),
    Mistake(
        "rectangle_one_short",
        "the update's width and height one cell short (max - min, not max - min + 1)",
        Step.UPDATE,
        "C",
        _RECTANGLE + _DATA,
        "        update.width = max_x - min_x\n"
        "        update.height = max_y - min_y\n"
        "        update.data = cells[min_y:max_y, min_x:max_x].reshape(-1).copy()\n",
    ),
    Mistake(
        "rectangle_from_map_origin",
        "the update's rectangle from the map's cell (0, 0) to the farthest cell written",
        Step.UPDATE,
        "C",
        "        update.x = min_x\n        update.y = min_y\n" + _RECTANGLE + _DATA,
        "        update.x = 0\n"
        "        update.y = 0\n"
        "        update.width = max_x + 1\n"
        "        update.height = max_y + 1\n"
        "        update.data = cells[: max_y + 1, : max_x + 1].reshape(-1).copy()\n",
    ),
    Mistake(
        "rectangle_transposed",
        "the update's x and y (and width and height) swapped",
        Step.UPDATE,
        "C",
        "        update.x = min_x\n        update.y = min_y\n" + _RECTANGLE,
        "        update.x = min_y\n"
        "        update.y = min_x\n"
        "        update.width = max_y - min_y + 1\n"
        "        update.height = max_x - min_x + 1\n",
    ),
    Mistake(
        "rectangle_whole_map",
        "every update covers the whole map",
        Step.UPDATE,
        "C",
        "        update.x = min_x\n        update.y = min_y\n" + _RECTANGLE + _DATA,
        "        update.x = 0\n"
        "        update.y = 0\n"
        "        update.width = cells.shape[1]\n"
        "        update.height = cells.shape[0]\n"
        "        update.data = cells.reshape(-1).copy()\n",
    ),
    Mistake(
        "data_in_column_order",
        "the update's data column by column (x outer, y inner) instead of row by row",
        Step.UPDATE,
        "C",
        _DATA,
        "        update.data = cells[min_y : max_y + 1, min_x : max_x + 1].T.reshape(-1).copy()\n",
    ),
    # --- inflation -------------------------------------------------------------------------------------------
    Mistake(
        "square_inflation",
        "inflation by a square of side 2 radius + 1 instead of a disc",
        Step.INFLATION,
        "C",
        _DISC,
        "                if max(abs(dx), abs(dy)) > radius:\n",
    ),
    Mistake(
        "inflation_radius_exclusive",
        "inflation to the cells with dx*dx + dy*dy < radius*radius, not <=",
        Step.INFLATION,
        "C",
        _DISC,
        "                if dx * dx + dy * dy >= radius * radius:\n",
    ),
    Mistake(
        "inflation_half_open",
        "inflation over range(-radius, radius): the disc's last row and column are missing",
        Step.INFLATION,
        "C",
        "        for dy in range(-radius, radius + 1):\n            for dx in range(-radius, radius + 1):\n",
        "        for dy in range(-radius, radius):\n            for dx in range(-radius, radius):\n",
    ),
    Mistake(
        "inflation_from_c_space",
        "inflation done in place, so the C-space cells it marks spread again: a second pass of the disc",
        Step.INFLATION,
        "C",
        _DILATION,
        "        near = np.zeros_like(obstacles)\n"
        "        radius = self.radius\n"
        "        for _ in range(2):\n"
        "            sources = obstacles | near  # in place: what the first pass marked spreads in the second\n"
        "            for dy in range(-radius, radius + 1):\n"
        "                for dx in range(-radius, radius + 1):\n"
        "                    if dx * dx + dy * dy > radius * radius:\n"
        "                        continue\n"
        "                    near[max(dy, 0) : height + min(dy, 0), max(dx, 0) : width + min(dx, 0)] |= sources[\n"
        "                        max(-dy, 0) : height + min(-dy, 0), max(-dx, 0) : width + min(-dx, 0)\n"
        "                    ]\n",
    ),
    Mistake(
        "inflation_overwrites_walls",
        "inflation marks occupied cells C-space too",
        Step.INFLATION,
        "C",
        _MARK,
        "        ys, xs = np.nonzero(near & (cells != self.c_space))\n",
    ),
    Mistake(
        "inflation_of_free_cells_only",
        "inflation marks only free cells C-space, not the unknown cells near a wall",
        Step.INFLATION,
        "C",
        _MARK,
        "        ys, xs = np.nonzero(near & ~obstacles & (cells == self.free_space))\n",
    ),
    Mistake(
        "inflation_wraps_at_the_edges",
        "inflation by shifting with np.roll: a wall near one edge of the map inflates cells at the opposite edge",
        Step.INFLATION,
        "C",
        "                near[max(dy, 0) : height + min(dy, 0), max(dx, 0) : width + min(dx, 0)] |= obstacles[\n"
        "                    max(-dy, 0) : height + min(-dy, 0), max(-dx, 0) : width + min(-dx, 0)\n"
        "                ]\n",
        "                near |= np.roll(np.roll(obstacles, dy, axis=0), dx, axis=1)\n",
    ),
)

_BY_NAME = {mistake.name: mistake for mistake in MISTAKES}


def by_name(name: str) -> Mistake:
    """The entry called ``name``; ``CatalogueError`` listing the names when there is none."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise CatalogueError(f"no mistake {name!r} in the catalogue; it has: {', '.join(_BY_NAME)}") from None


def select(names: Iterable[str] | None) -> Sequence[Mistake]:
    """The entries called ``names``, in the catalogue's order; every entry when ``names`` is None."""
    if names is None:
        return MISTAKES
    wanted = {by_name(name).name for name in names}
    return tuple(mistake for mistake in MISTAKES if mistake.name in wanted)

"""Tiny hand-built inputs for the mistake catalogue's proofs, and what a solution makes of them.

A proof runs the reference and one variant of ``mapkit/reference/catalogue.py`` in
this process, through the runner the graders use, and compares what each
returns: the final map, the update of every scan, the inflated map, or the
exception the run raised. Maps are written as text pictures, top line the
highest row, as ``mapkit.reference.fast.grid_text`` draws them:

>>> print(grid_text(picture('''
...     ?#
...     _+
... ''')))
?#
_+
"""

from __future__ import annotations

import math
import warnings
from functools import cache
from pathlib import Path
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np
from numpy.testing import assert_array_equal

from mapkit.core.case import Case, MapParams
from mapkit.core.cells import C_SPACE, FREE, OCCUPIED, UNKNOWN
from mapkit.core.course_log import ScanRecord
from mapkit.reference.catalogue import BASE, by_name, mistake_text
from mapkit.reference.fast import grid_text, inflate
from mapping_assignment.runner import run_case
from mapping_assignment.submission import SubmissionError, load_submission, make_mapping

__all__ = [
    "BASE",
    "REFERENCE",
    "Outcome",
    "Update",
    "assert_map",
    "assert_own_updates_and_inflation",
    "assert_same",
    "grid_text",
    "map_params",
    "picture",
    "run",
    "run_file",
    "scan",
    "variant_path",
]

REFERENCE = Path(__file__).resolve().parents[1] / "mapkit" / "reference" / "mapping.py"

_CHARACTERS = {"?": UNKNOWN, "_": FREE, "#": OCCUPIED, "+": C_SPACE}


def picture(text: str) -> np.ndarray:
    """The int8 ``[y, x]`` cells a text picture shows; its top line is the highest row."""
    rows = [[_CHARACTERS[c] for c in line.strip()] for line in text.strip().splitlines()]
    return np.array(rows[::-1], dtype=np.int8)


def map_params(
    width: int = 8,
    height: int = 6,
    resolution: float = 1.0,
    origin: tuple[float, float] = (0.0, 0.0),
    radius: int = 1,
) -> MapParams:
    """A small map; at resolution 1.0 a point's cell is its coordinates truncated, which keeps proofs readable."""
    return MapParams("odom", resolution, width, height, float(origin[0]), float(origin[1]), 0.0, radius)


def scan(
    robot: tuple[float, float],
    ranges: list[float],
    yaw: float = 0.0,
    angle_min: float = 0.0,
    angle_increment: float = math.pi / 2,
    angle_max: float | None = None,
    range_min: float = 0.1,
    range_max: float = 9.0,
) -> ScanRecord:
    """One log line: the robot at ``robot`` heading ``yaw``; beam i points ``angle_min + i * angle_increment`` off it.

    ``angle_max`` is the last beam's bearing unless given: a scan may claim a
    span its increment does not fill.
    """
    values = np.asarray(ranges, dtype=np.float64)
    if angle_max is None:
        angle_max = angle_min + angle_increment * max(values.size - 1, 0)
    return ScanRecord(
        1,
        1,
        100_000_000,
        "odom",
        (float(robot[0]), float(robot[1]), 0.0),
        (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)),
        1,
        100_000_000,
        "base_scan",
        angle_min,
        angle_max,
        angle_increment,
        0.0,
        0.0,
        range_min,
        range_max,
        values,
        np.empty(0),
    )


class Update(NamedTuple):
    """A scan's ``OccupancyGridUpdate`` as plain numbers."""

    x: int
    y: int
    width: int
    height: int
    data: tuple[int, ...]


class Outcome(NamedTuple):
    """What one run returned; an ``error`` (the exception's last traceback line) instead when it raised."""

    c_map: np.ndarray | None  # int8 [y, x]: the map the last update_map returned
    updates: tuple[Update, ...]  # one per scan that returned
    after: tuple[np.ndarray, ...]  # the map right after each of those scans
    inflated: np.ndarray | None
    error: str | None = None
    warned: tuple[str, ...] = ()  # the warnings the run gave, which the grader's child only prints

    @property
    def walls(self) -> np.ndarray:
        """The occupied cells of the final map: what the E level grades."""
        assert self.c_map is not None, self.error
        return self.c_map == OCCUPIED


@cache
def _reference() -> ModuleType:
    # Every proof runs the reference: load it once.
    return load_submission(REFERENCE)


def run_file(path: Path, records: list[ScanRecord], params: MapParams) -> Outcome:
    """Run the submission at ``path`` on ``records``, as the grader's child does, in this process."""
    module = _reference() if path == REFERENCE else load_submission(path)
    mapping = make_mapping(module, params.radius)
    updates: list[Update] = []
    after: list[np.ndarray] = []

    def on_scan(index: int, grid_map: Any, update: Any) -> None:
        data = tuple(int(value) for value in update.data)
        updates.append(Update(int(update.x), int(update.y), int(update.width), int(update.height), data))
        after.append(grid_map.cells())

    case = Case("proof", path.with_name("proof.txt"), params, records, "")
    # Under pytest every warning is an error; in the grader's child numpy's warnings are only printed.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = run_case(mapping, case, path, on_scan=on_scan)
        except SubmissionError as error:
            failed = error.details.splitlines()[-1]
        else:
            failed = None
    warned = tuple(f"{w.category.__name__}: {w.message}" for w in caught)
    if failed is not None:
        return Outcome(None, tuple(updates), tuple(after), None, failed, warned)
    return Outcome(result.grid_map.cells(), tuple(updates), tuple(after), result.inflated.cells(), None, warned)


def variant_path(name: str, folder: Path) -> Path:
    """The variant of catalogue entry ``name``, written as ``folder / "mapping.py"``."""
    path = folder / "mapping.py"
    path.write_text(mistake_text(BASE.read_text(encoding="utf-8"), by_name(name)), encoding="utf-8")
    return path


def run(name: str, folder: Path, records: list[ScanRecord], params: MapParams) -> tuple[Outcome, Outcome]:
    """The reference's outcome and the variant ``name``'s on the same input."""
    return run_file(REFERENCE, records, params), run_file(variant_path(name, folder), records, params)


def assert_map(cells: np.ndarray | None, expected: str) -> None:
    """``cells`` are the picture ``expected``; a failure shows the picture they are."""
    assert cells is not None, "the run raised instead of returning a map"
    assert_array_equal(cells, picture(expected), err_msg="\nthe map is:\n" + grid_text(cells))


def assert_same(variant: Outcome, reference: Outcome, *parts: str) -> None:
    """The variant returned what the reference did in each of ``parts``: "c_map", "updates", "inflated"."""
    for part in parts:
        if part == "updates":
            assert variant.updates == reference.updates
        else:
            assert_array_equal(getattr(variant, part), getattr(reference, part), err_msg=part)


def assert_own_updates_and_inflation(outcome: Outcome, radius: int) -> None:
    """Every update holds the run's own map after its scan, and the inflation is right for its final map.

    A mistake in where cells go must not show up as a second mistake in the
    update or the inflation, which read the map the run built.
    """
    assert outcome.c_map is not None, outcome.error
    for update, cells in zip(outcome.updates, outcome.after, strict=True):
        window = cells[update.y : update.y + update.height, update.x : update.x + update.width]
        assert update.data == tuple(window.reshape(-1).tolist())
    assert_array_equal(outcome.inflated, inflate(outcome.c_map, radius))

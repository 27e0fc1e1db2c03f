"""Run a submission on a case: the one loop the command line, the grader's child and the Kattis judge share.

For every line of the log ``run_case`` builds the ``PoseStamped`` and
``LaserScan`` messages, calls ``update_map`` and hands what it returned to
``on_scan``; at the end it calls ``inflate_map`` on a deep copy of the map
(unless told not to: the noise level scores the map alone).
The command line that draws the maps is ``mapping_assignment.run_command``.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

from mapkit.core.case import Case, MapParams

from .grid_map import GridMap
from .messages import pose_message, scan_message
from .submission import SubmissionError, student_traceback

__all__ = ["RunResult", "ScanCallback", "grid_cells", "new_grid_map", "run_case"]

# Called after every scan with its index, the map and the update returned.
ScanCallback = Callable[[int, Any, Any], None]


class RunResult(NamedTuple):
    grid_map: Any  # what the last update_map returned
    inflated: Any  # what inflate_map returned
    scans: int
    update_seconds: float
    inflate_seconds: float


def new_grid_map(params: MapParams) -> GridMap:
    """The empty (all unknown) map a case starts from."""
    return GridMap(
        params.frame_id,
        params.resolution,
        params.width,
        params.height,
        params.origin_x,
        params.origin_y,
        params.origin_yaw,
    )


def run_case(
    mapping: Any,
    case: Case,
    submission_path: Path,
    on_scan: ScanCallback | None = None,
    inflate: bool = True,
) -> RunResult:
    """Feed every scan of ``case`` to ``mapping``, then inflate a copy of the map (none without ``inflate``).

    Raises ``SubmissionError`` when the submission raises or returns
    something that is not ``(grid_map, update)``.
    """
    grid_map = new_grid_map(case.params)
    update_seconds = 0.0
    for index, record in enumerate(case.records):
        pose, scan = pose_message(record), scan_message(record)
        phase = f"update_map on scan {index} (line {record.line} of {case.path.name})"
        started = time.perf_counter()
        try:
            returned = mapping.update_map(grid_map, pose, scan)
        except Exception as error:
            raise SubmissionError(phase, student_traceback(error, submission_path)) from None
        update_seconds += time.perf_counter() - started
        if not (isinstance(returned, tuple) and len(returned) == 2):
            raise SubmissionError(
                phase, f"update_map must return (grid_map, update), it returned {_describe(returned)}"
            )
        grid_map, update = returned
        if on_scan is not None:
            on_scan(index, grid_map, update)
    if not inflate:
        return RunResult(grid_map, None, len(case.records), update_seconds, 0.0)
    started = time.perf_counter()
    try:
        inflated = mapping.inflate_map(copy.deepcopy(grid_map))
    except Exception as error:
        raise SubmissionError("inflate_map", student_traceback(error, submission_path)) from None
    inflate_seconds = time.perf_counter() - started
    return RunResult(grid_map, inflated, len(case.records), update_seconds, inflate_seconds)


def _describe(value: Any) -> str:
    if isinstance(value, tuple):
        return f"a tuple of {len(value)} values"
    return "None" if value is None else f"a {type(value).__name__}"


def grid_cells(grid_map: Any, what: str) -> Any:
    """The cells of a map the submission returned; ``SubmissionError`` if it is no map."""
    if not isinstance(grid_map, GridMap):
        raise SubmissionError(what, f"expected the GridMap, got {_describe(grid_map)}")
    return grid_map.cells()

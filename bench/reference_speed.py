"""The readable reference through the runner against the vectorized reference, on one case.

Both sides do the whole job of making a case's expected maps: every scan
and the inflation. The readable side is ``mapkit/reference/mapping.py`` run
by ``mapping_assignment.runner.run_case`` in this process (message building
included, as when it made the expected maps); the vectorized side is
``mapkit.reference.fast.build_reference_maps`` on the parsed records. The
log is parsed once, outside the timings. Each round runs the readable side
once and the vectorized side several times; the C map, the inflated map and
every scan's rectangle of the readable run are then compared with the
vectorized result, cell for cell.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from mapkit.core.case import Case, load_case
from mapkit.reference.fast import ReferenceMaps, build_reference_maps
from mapping_assignment.runner import run_case
from mapping_assignment.submission import load_submission, make_mapping

from .inputs import REPO
from .timing import Timing, time_pair

__all__ = ["READABLE_REFERENCE", "ReadableRun", "ReferenceSpeed", "measure_reference_speed", "run_readable"]

READABLE_REFERENCE = REPO / "mapkit" / "reference" / "mapping.py"


class ReadableRun(NamedTuple):
    c_map: np.ndarray
    inflated: np.ndarray
    rectangles: list[tuple[int, int, int, int] | None]  # each scan's update as min_x, min_y, max_x, max_y


class ReferenceSpeed(NamedTuple):
    case: Path
    scans: int
    readable: Timing
    vectorized: Timing
    identical: bool  # C map, inflated map and every scan's rectangle


def run_readable(case: Case, path: Path = READABLE_REFERENCE) -> ReadableRun:
    """The readable reference's maps and update rectangles for ``case``."""
    mapping = make_mapping(load_submission(path), case.params.radius)
    rectangles: list[tuple[int, int, int, int] | None] = []

    def keep_rectangle(index: int, grid_map: Any, update: Any) -> None:
        if update.width and update.height:
            rectangles.append((update.x, update.y, update.x + update.width - 1, update.y + update.height - 1))
        else:
            rectangles.append(None)

    result = run_case(mapping, case, path.resolve(), on_scan=keep_rectangle)
    return ReadableRun(result.grid_map.cells(), result.inflated.cells(), rectangles)


def _identical(readable: ReadableRun, vectorized: ReferenceMaps) -> bool:
    return (
        np.array_equal(readable.c_map, vectorized.c_map)
        and np.array_equal(readable.inflated, vectorized.inflated)
        and readable.rectangles == vectorized.touched_bounds
    )


def measure_reference_speed(case_path: Path, rounds: int, vectorized_repeats: int) -> ReferenceSpeed:
    """Time both references on the case at ``case_path`` and compare their outputs."""
    case = load_case(case_path)
    readable_runs: list[ReadableRun] = []
    vectorized_runs: list[ReferenceMaps] = []
    readable, vectorized = time_pair(
        lambda: readable_runs.append(run_readable(case)),
        lambda: vectorized_runs.append(build_reference_maps(case.records, case.params)),
        rounds,
        vectorized_repeats,
    )
    identical = all(_identical(run, maps) for run in readable_runs[-1:] for maps in vectorized_runs[-1:])
    return ReferenceSpeed(case_path, len(case.records), readable, vectorized, identical)

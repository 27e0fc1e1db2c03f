"""Where a run first parts from the reference's: the scan, the cell, and the beam behind it.

``compare_runs`` follows both maps scan by scan from their changes
(``mapkit.core.scan_changes``) and counts the cells where they
differ after each scan; the first scan where any does gives the first
difference, at its first differing cell in row-major order (lowest y,
then lowest x). ``difference_text`` says it in one sentence, naming the
beam of that scan that ends in the cell or passes through it
(``mapping_assignment.scan_geometry``).

>>> from mapkit.core.scan_changes import ScanChanges
>>> reference = ScanChanges(3, 1, np.array([0, 1, 2]), np.array([0, 1]), np.array([0, -2], np.int8))
>>> mine = ScanChanges(3, 1, np.array([0, 1, 1]), np.array([0]), np.array([0], np.int8))
>>> comparison = compare_runs(reference, mine)
>>> comparison.differing.tolist(), comparison.first
([0, 1], CellDifference(scan=1, x=1, y=0, expected=-2, got=-1, cells=1))
>>> scan, cell = difference_text(comparison.first, None, 12).split(": ")
>>> scan
'your map first differs from the reference after scan 1 (log line 12)'
>>> cell
'cell (1, 0) expected occupied, got unknown (no beam of that scan passes through it)'
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mapkit.core.cells import CELL_NAMES as VALUE_NAMES
from mapkit.core.scan_changes import ScanChanges

from .scan_geometry import BeamAtCell

__all__ = ["CellDifference", "RunComparison", "beam_text", "compare_runs", "difference_text", "value_name"]


class CellDifference(NamedTuple):
    scan: int  # the first scan after which the maps differ
    x: int  # the first cell that differs then
    y: int
    expected: int  # the reference's value there
    got: int  # the run's value there
    cells: int  # how many cells differ after that scan


class RunComparison(NamedTuple):
    differing: np.ndarray  # int64 [scans compared]: cells that differ after each scan
    first: CellDifference | None


def value_name(value: int) -> str:
    return VALUE_NAMES.get(value, str(value))


def compare_runs(reference: ScanChanges, run: ScanChanges) -> RunComparison:
    """Both maps after every scan both cover, cell by cell; ``ValueError`` if they are of other sizes."""
    if (reference.width, reference.height) != (run.width, run.height):
        raise ValueError(
            f"a {run.width}x{run.height} run cannot be compared with a {reference.width}x{reference.height} reference"
        )
    expected = np.full(reference.width * reference.height, -1, dtype=np.int8)
    got = expected.copy()
    scans = min(reference.scans, run.scans)
    differing = np.zeros(scans, dtype=np.int64)
    count = 0
    first = None
    for scan in range(scans):
        expected_cells, expected_values = reference.of_scan(scan)
        got_cells, got_values = run.of_scan(scan)
        # Only a cell one of the two changed can change whether the maps agree there.
        touched = np.union1d(expected_cells, got_cells)
        before = int(np.count_nonzero(expected[touched] != got[touched]))
        expected[expected_cells] = expected_values
        got[got_cells] = got_values
        now = expected[touched] != got[touched]
        count += int(np.count_nonzero(now)) - before
        differing[scan] = count
        if first is None and count:
            # Every cell that differs was touched now: before this scan none did.
            cell = int(touched[now][0])
            y, x = divmod(cell, reference.width)
            first = CellDifference(scan, x, y, int(expected[cell]), int(got[cell]), count)
    return RunComparison(differing, first)


def beam_text(beam: BeamAtCell | None, range_min: float, range_max: float) -> str:
    """Which beam of the scan explains a cell, e.g. ``beam 23 of that scan passes through it``.

    >>> beam, why = beam_text(BeamAtCell(4, True, False, 3.5), 0.12, 3.5).split(": ")
    >>> beam
    'beam 4 of that scan ends in it, but the reference skips that beam'
    >>> why
    'its range 3.5 is not between range_min 0.12 and range_max 3.5'
    """
    if beam is None:
        return "no beam of that scan passes through it"
    text = f"beam {beam.beam} of that scan {'ends in' if beam.ends else 'passes through'} it"
    if not beam.used:
        text += (
            f", but the reference skips that beam: its range {beam.distance:g} is not between "
            f"range_min {range_min:g} and range_max {range_max:g}"
        )
    return text


def difference_text(
    difference: CellDifference,
    beam: BeamAtCell | None,
    line: int | None,
    range_min: float = 0.0,
    range_max: float = 0.0,
) -> str:
    """The first difference in one sentence; ``line`` is the scan's log line, if known."""
    where = f" (log line {line})" if line is not None else ""
    text = (
        f"your map first differs from the reference after scan {difference.scan}{where}: "
        f"cell ({difference.x}, {difference.y}) expected {value_name(difference.expected)}, "
        f"got {value_name(difference.got)} ({beam_text(beam, range_min, range_max)})"
    )
    if difference.cells > 1:
        text += f"; {difference.cells} cells differ after that scan"
    return text

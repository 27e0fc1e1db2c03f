"""The reference's run scan by scan: which cells each scan changed (``expected/scan_changes.json``).

Computed with the vectorized reference's primitives: the beams' end cells
and their traversals for a batch of scans at once, then the scans written
in order, each scan's free cells before its end cells, as the reference
does. Only the public cases ship the result (``scripts.make_testcases``);
``mapkit.core.scan_changes`` reads and writes the file.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mapkit.core.case import MapParams
from mapkit.core.cells import FREE, OCCUPIED, UNKNOWN, Bounds
from mapkit.core.course_log import ScanRecord
from mapkit.core.scan_changes import ChangeRecorder, ReferenceChanges
from mapkit.reference.fast import beam_end_cells, trace_beams

__all__ = ["reference_changes"]

_BATCH_SCANS = 64  # scans traced at once: a few hundred thousand cells


def _inside(x: np.ndarray, y: np.ndarray, params: MapParams) -> np.ndarray:
    return (x >= 0) & (x < params.width) & (y >= 0) & (y < params.height)


def reference_changes(records: Sequence[ScanRecord], params: MapParams) -> ReferenceChanges:
    """What each scan of ``records`` changed in the reference's C-level map, and the cells it wrote.

    >>> from mapkit.core.course_log import parse_log_text
    >>> line = "1, 5, odom, 1.5, 1.5, 0, 0, 0, 0, 1; 2, 7, laser, 0, 6.28, 1.5707963, 0, 0, 0.1, 9.5, [3.0 inf 3.0 1.2]"
    >>> run = reference_changes(parse_log_text(line + "\\n" + line), MapParams("odom", 1.0, 6, 4, 0.0, 0.0, 0.0, 1))
    >>> run.changes.of_scan(0)[0].tolist(), run.changes.of_scan(1)[0].tolist(), run.bounds
    ([1, 6, 7, 8, 9, 10], [], [(0, 0, 4, 1), (0, 0, 4, 1)])
    """
    width = params.width
    ends = beam_end_cells(records, params)
    flat = np.full(width * params.height, UNKNOWN, dtype=np.int8)
    recorder = ChangeRecorder(width, params.height, budget=len(records) * flat.size)
    bounds: list[Bounds | None] = []
    for first in range(0, len(records), _BATCH_SCANS):
        last = min(first + _BATCH_SCANS, len(records))
        beam_starts = ends.beam_starts[first : last + 1]
        scan_of_beam = np.repeat(np.arange(first, last), np.diff(beam_starts))
        beams = slice(int(beam_starts[0]), int(beam_starts[-1]))
        walk = trace_beams(ends.robot_x[scan_of_beam], ends.robot_y[scan_of_beam], ends.end_x[beams], ends.end_y[beams])
        entry_starts = walk.starts[beam_starts - beam_starts[0]]
        for offset in range(last - first):
            entries = slice(int(entry_starts[offset]), int(entry_starts[offset + 1]))
            walk_x, walk_y = walk.x[entries].astype(np.int64), walk.y[entries].astype(np.int64)
            free = walk.recorded[entries] & _inside(walk_x, walk_y, params)
            free_cells = walk_y[free] * width + walk_x[free]
            scan_beams = slice(int(beam_starts[offset]), int(beam_starts[offset + 1]))
            end_x, end_y = ends.end_x[scan_beams], ends.end_y[scan_beams]
            hit = _inside(end_x, end_y, params)
            end_cells = end_y[hit] * width + end_x[hit]
            written = np.concatenate((free_cells, end_cells))  # with repeats
            before = flat[written]
            flat[free_cells] = FREE
            flat[end_cells] = OCCUPIED  # after every free cell of the scan, as the reference writes them
            # Most writes rewrite a cell's value: sort only the few that changed one.
            changed = np.unique(written[flat[written] != before])
            recorder.add(changed, flat[changed])
            if written.size:
                rows, columns = np.divmod(written, width)
                bounds.append((int(columns.min()), int(rows.min()), int(columns.max()), int(rows.max())))
            else:
                bounds.append(None)
    return ReferenceChanges(recorder.result(), bounds)

"""Score a report (``mapkit.kattis.report_text``) against the answer file, with the grader's own rules.

A report is a run's frames (``mapkit.core.run_facts``), read by the
reader and checked for order by the state machine (``mapkit.core.protocol``)
that the grader uses on a sandboxed run. The answer file of a test case is
the report the reference solution writes on it, so the package checks that
the judges' answer is itself accepted. ``expected_from_answer`` reads the
reference's outputs back from it: the C-level map (its cells after the last
scan), the inflated map, per scan the rectangle it wrote (its update: the
reference's update is exactly the bounding box of the cells it wrote, so it
is the touched bounds), and the E-level map, whose occupied cells are those
that were ever occupied in the C-level run (the E level writes each scan's
end cells and nothing else; the C level writes the same end cells last).
The builder checks every one of these against the case's ``expected/``
files before it writes a package.

``score_report`` feeds the submission's scan frames to
``mapkit.grader.judge.scoring.ScanChecker`` as they are read and scores the final and
inflated maps with ``mapkit.grader.judge.scoring.score_maps``: the same E and C points
as ``python -m grader``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from mapkit.core.cells import OCCUPIED, UNKNOWN, Bounds, cell_name
from mapkit.core.protocol import Collector
from mapkit.core.run_facts import ChannelError, DoneFrame, FrameReader, HelloFrame, ScanFrame
from mapkit.grader.judge.scoring import MapScore, ScanChecker, score_maps
from mapkit.kattis.report_text import ReportError, report_frames

__all__ = ["AnswerMaps", "describe_score", "expected_from_answer", "read_report", "score_report"]

NONCE = ""  # the judge's main.py runs alone: no other run's report can reach its validator


class AnswerMaps(NamedTuple):
    """The reference's outputs, with the fields of ``mapkit.core.expected.Expected`` that ``score_maps`` reads."""

    e_map: np.ndarray  # int8 [y, x]: occupied where the E level is, else unknown
    c_map: np.ndarray  # int8 [y, x]
    inflated: np.ndarray  # int8 [y, x]
    touched_bounds: list[Bounds | None]


def read_report(text: bytes, max_cells: int, scans: int | None, on_scan: Callable[[ScanFrame], None]) -> DoneFrame:
    """Hand every scan frame of a report to ``on_scan`` in order; its done frame.

    ``scans`` is how many scans the report must hold (None: as many as its
    hello says). Raises ``ReportError`` for anything but a true account of
    a run that reached its end.
    """
    try:
        frames = FrameReader(max_cells).feed(report_frames(text))
        if not frames or not isinstance(frames[0], HelloFrame):
            raise ReportError("the report does not start with the run's hello")
        collector = Collector(NONCE, frames[0].scans if scans is None else scans, on_scan)
        for frame in frames:
            collector.take(frame)
    except ChannelError as error:
        raise ReportError(str(error)) from None
    if collector.startup_error:
        raise ReportError(collector.startup_error)
    if collector.done is None:
        what = "reports a failure" if collector.fail is not None else "was cut short"
        raise ReportError(f"the report {what} after {collector.count} of {collector.scans} scans")
    return collector.done


class _AnswerScans:
    """Rebuilds the reference's run from its scan frames, checking they are a reference's."""

    def __init__(self) -> None:
        self.checker: ScanChecker | None = None
        self.ever_occupied: np.ndarray | None = None
        self.bounds: list[Bounds | None] = []

    def __call__(self, scan: ScanFrame) -> None:
        update = scan.update
        if scan.full is not None or update.error or update.differing != 0:
            raise ReportError(
                f"answer, scan {scan.index}: an answer must change cells in place and return updates matching the map"
            )
        if self.checker is None:
            self.checker = ScanChecker(scan.shape)
            self.ever_occupied = np.zeros(scan.shape[0] * scan.shape[1], dtype=bool)
        self.checker.add(scan)
        assert self.ever_occupied is not None
        self.ever_occupied[scan.changed[scan.values == OCCUPIED]] = True
        x, y, width, height = update.x, update.y, update.width, update.height
        self.bounds.append((x, y, x + width - 1, y + height - 1) if width > 0 and height > 0 else None)


def expected_from_answer(answer: bytes) -> AnswerMaps:
    """The reference's outputs recorded in an answer file; ``ReportError`` if it is not a reference's report."""
    scans = _AnswerScans()
    done = read_report(answer, 2**31, None, scans)
    if scans.checker is None or scans.ever_occupied is None:
        raise ReportError("answer: it holds no scan")
    shape = scans.checker.cells.shape
    if done.inflated is None or done.inflated.shape != shape:
        raise ReportError("answer: the inflated map is missing or not the size of the map")
    occupied = scans.ever_occupied.reshape(shape)
    e_map = np.where(occupied, np.int8(OCCUPIED), np.int8(UNKNOWN)).astype(np.int8)
    return AnswerMaps(e_map, scans.checker.cells, done.inflated, scans.bounds)


def score_report(report: bytes, answer: AnswerMaps) -> MapScore:
    """The E and C points of a submission's report; ``ReportError`` when it cannot be a true account of a run."""
    height, width = answer.c_map.shape
    checker = ScanChecker((height, width))
    done = read_report(report, height * width, len(answer.touched_bounds), checker.add)
    updates = checker.summary(answer.touched_bounds)
    return score_maps(answer, checker.cells, done.inflated, updates, done.inflated_error)


def _cells_text(what: str, count: int, first: Sequence[tuple[int, int, int, int]]) -> str:
    cells = "; ".join(f"({x}, {y}) expected {cell_name(want)}, got {cell_name(got)}" for x, y, want, got in first)
    return f"{what}: {count} cells differ (first: {cells})"


def describe_score(score: MapScore) -> str:
    """A few lines for the judges: the points and what failed, in the grader's terms."""
    lines = [f"points {score.e + score.c} (E {score.e}, C {score.c})"]
    if score.occupancy is not None:
        lines.append(_cells_text("occupied cells (E)", score.occupancy.count, score.occupancy.first))
    if score.cells is not None:
        lines.append(_cells_text("map (C)", score.cells.count, score.cells.first))
    problem = score.updates.first
    if problem is not None:
        lines.append(
            f"updates (C): {score.updates.invalid} of {score.updates.scans} scans invalid; "
            f"the first, scan {problem.scan} {problem.rectangle}: {problem.reason}"
        )
    if score.inflated is not None:
        lines.append(_cells_text("inflated map (C)", score.inflated.count, score.inflated.first))
    if score.inflated_error:
        lines.append(f"inflated map (C): {score.inflated_error}")
    return "\n".join(lines) + "\n"

"""What a student reads of a scored E/C run: the message, the details of each check, the first difference.

Texts name cells as (x, y), the way ``grid_map[x, y]`` does, and their
values by name (``occupied``, never -2). When the case ships the
reference's changes, a detail names the first scan and cell where the map
parts from the reference's (``first_difference_found``), and a failed
public case gets the input of its ``replay.html`` (``replay_input``). The
judge writes these into the result as it scores a run; what is drawn and
written for people from the results is ``mapkit.grader.outputs``'s.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

from mapkit.core.case import Case
from mapkit.core.cells import cell_name
from mapkit.core.scan_changes import ReferenceChanges, ScanChanges
from mapkit.grader.judge.results import CheckName, Detail
from mapkit.grader.judge.scoring import MapDifference, MapScore, UpdateProblem, UpdateSummary
from mapping_assignment.first_difference import compare_runs, difference_text
from mapping_assignment.replay import Rectangle, ReplayInput
from mapping_assignment.scan_geometry import beam_at_cell, scan_geometry

__all__ = [
    "FoundDifference",
    "check_details",
    "first_difference_detail",
    "first_difference_found",
    "printable",
    "replay_input",
    "score_details",
    "score_summary",
    "updates_text",
]

_PAIRS_SHOWN = 6  # (expected, got) pairs counted by name; the rest together


class FoundDifference(NamedTuple):
    """The first difference of a run from the reference's: its detail, and its cell (x, y)."""

    detail: Detail
    cell: tuple[int, int]


def printable(text: str) -> str:
    r"""``text`` with control characters (terminal escapes, say) shown as ``?``, lines and tabs kept.

    >>> printable("ok\x1b[2Jgone\n")
    'ok?[2Jgone\n'
    """
    return "".join(c if c in "\n\t" or c.isprintable() else "?" for c in text)


def _bounds_text(bounds: tuple[int, int, int, int]) -> str:
    return f"x {bounds[0]}..{bounds[2]}, y {bounds[1]}..{bounds[3]}"


def _rectangle_text(rectangle: tuple[int, int, int, int]) -> str:
    """An update's rectangle as returned and as the cells it covers.

    >>> _rectangle_text((76, 76, 148, 148))
    'update x=76, y=76, width=148, height=148 (yours covers x 76..223, y 76..223)'
    >>> _rectangle_text((3, 4, 0, 2))
    'update x=3, y=4, width=0, height=2 (yours covers no cell)'
    """
    x, y, width, height = rectangle
    text = f"update x={x}, y={y}, width={width}, height={height}"
    if width <= 0 or height <= 0:
        return f"{text} (yours covers no cell)"
    return f"{text} (yours covers {_bounds_text((x, y, x + width - 1, y + height - 1))})"


def _pairs_text(difference: MapDifference) -> str:
    """How many cells of each (expected, got) pair, most first."""
    shown = [f"{count} expected {cell_name(want)}, got {cell_name(got)}" for want, got, count in difference.pairs]
    rest = difference.pairs[_PAIRS_SHOWN:]
    if rest:
        shown = [*shown[:_PAIRS_SHOWN], f"{sum(count for _, _, count in rest)} in {len(rest)} other pairs"]
    return "; ".join(shown)


def _size_text(shape: tuple[int, int]) -> str:
    return f"the map is {shape[1]}x{shape[0]} cells, not the expected size"


def _difference_text(what: str, difference: MapDifference, against: str) -> str:
    if difference.shape is not None:
        return f"{what}: {_size_text(difference.shape)}"
    cells = "; ".join(
        f"({x}, {y}) expected {cell_name(want)}, got {cell_name(got)}" for x, y, want, got in difference.first
    )
    pairs = f": {_pairs_text(difference)}" if difference.pairs else ""
    return f"{what}: {difference.count} cells differ from {against}{pairs} (first: {cells})"


def _occupancy_text(difference: MapDifference) -> str:
    if difference.shape is not None:
        return f"E: {_size_text(difference.shape)}, so its occupied cells cannot be the reference's"
    cells = "; ".join(f"({x}, {y}) should {'' if want else 'not '}be occupied" for x, y, want, _ in difference.first)
    count = f"{difference.count} cell" + ("" if difference.count == 1 else "s")
    return f"E: the occupied cells differ from the reference's in {count} (first: {cells})"


def _problem_text(problem: UpdateProblem, lines: Sequence[int]) -> str:
    line = f" (log line {lines[problem.scan]})" if problem.scan < len(lines) else ""
    text = f"scan {problem.scan}{line}: "
    if problem.rectangle is not None:
        text += f"{_rectangle_text(problem.rectangle)}: "
    text += problem.reason
    needed, allowed = problem.needed, problem.allowed
    if needed is None and allowed is None:
        text += "; this scan changed nothing and the reference wrote nothing, so the update must be empty"
    elif needed is None and allowed is not None:
        text += (
            f"; valid: an empty update, or a rectangle within {_bounds_text(allowed)} (the cells the reference wrote)"
        )
    elif needed is not None and allowed is not None:
        text += (
            f"; valid: a rectangle holding {_bounds_text(needed)} (the cells this scan changed) "
            f"within {_bounds_text(allowed)} (the cells the reference wrote)"
        )
    return text


def updates_text(summary: UpdateSummary, lines: Sequence[int]) -> str:
    """The line saying how many updates are invalid, and why the first is."""
    if summary.first is None:
        return f"updates: {summary.scans} of {len(lines)} scans reported"
    return (
        f"updates: {summary.invalid} of {summary.scans} scans returned an invalid update; "
        f"the first is {_problem_text(summary.first, lines)}"
    )


def score_summary(score: MapScore) -> str:
    """One line naming what failed, e.g. ``failed: occupied cells (E), updates (C)``."""
    failed = []
    if not score.e:
        failed.append("occupied cells (E)")
    failed.extend(
        f"{name} (C)" for name, ok in zip(("map", "updates", "inflated map"), score.checks, strict=True) if not ok
    )
    return "failed: " + ", ".join(failed) if failed else ""


def first_difference_found(
    case: Case, reference: ReferenceChanges, run: ScanChanges, first_problem: UpdateProblem | None
) -> FoundDifference | None:
    """The first scan after which the run's map parts from the reference's: scan, cell, values and beam.

    ``None`` when the maps agree after every scan the run recorded.
    """
    first = compare_runs(reference.changes, run).first
    if first is None:
        return None
    record = case.records[first.scan]
    beam = beam_at_cell(scan_geometry([record], case.params), 0, first.x, first.y)
    text = "map: " + difference_text(first, beam, record.line, record.range_min, record.range_max)
    if first_problem is not None and first_problem.scan < first.scan:
        text += f"; already the update of scan {first_problem.scan}, before it, is not valid (see updates)"
    return FoundDifference(Detail(CheckName.MAP, text), (first.x, first.y))


def first_difference_detail(
    case: Case, reference: ReferenceChanges, run: ScanChanges, first_problem: UpdateProblem | None
) -> Detail | None:
    """The detail of ``first_difference_found``, or ``None``."""
    found = first_difference_found(case, reference, run, first_problem)
    return found.detail if found is not None else None


def check_details(score: MapScore, lines: Sequence[int], first_difference: Detail | None = None) -> tuple[Detail, ...]:
    """What failed in a run that reached the end, each line under its check; ``lines`` are the scans' log lines.

    ``first_difference`` (see ``first_difference_detail``) leads the lines of its check.
    """
    details = []
    if score.occupancy is not None:
        details.append(Detail(CheckName.OCCUPIED, _occupancy_text(score.occupancy)))
    if first_difference is not None:
        details.append(first_difference)
    if score.cells is not None:
        details.append(Detail(CheckName.MAP, _difference_text("map", score.cells, "the C-level map")))
    if not score.checks.updates:
        details.append(Detail(CheckName.UPDATES, updates_text(score.updates, lines)))
    if score.inflated_error:
        details.append(Detail(CheckName.INFLATED, f"inflated map: {score.inflated_error}"))
    elif score.inflated is not None:
        text = _difference_text("inflated map", score.inflated, "the reference's inflated map")
        details.append(Detail(CheckName.INFLATED, text))
    return tuple(details)


def score_details(score: MapScore, lines: Sequence[int]) -> tuple[str, ...]:
    """The text of ``check_details``, line by line."""
    return tuple(detail.text for detail in check_details(score, lines))


def replay_input(
    case: Case,
    title: str,
    run: ScanChanges,
    rectangles: Sequence[Rectangle | None],
    reference: ReferenceChanges | None,
    problems: Sequence[UpdateProblem],
    notes: Sequence[str] = (),
) -> ReplayInput:
    """What the replay of a graded run shows: its map, its rectangles and the reasons its updates are not valid."""
    lines = [record.line for record in case.records]
    reasons = [(problem.scan, _problem_text(problem, lines)) for problem in problems if problem.scan < run.scans]
    return ReplayInput(case, title, run, list(rectangles), reference, reasons, list(notes))

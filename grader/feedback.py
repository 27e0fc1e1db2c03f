"""What a student reads: the table of a submission, what failed and where, and pictures.

Texts name cells as (x, y), the way ``grid_map[x, y]`` does. Pictures
(``--feedback DIR``) are drawn in the course's colours: the expected map,
the submission's map, and an overlay where the cells that differ are
magenta over a faded copy of the submission's map. A submission's map that
is not the expected size is not drawn (its size came from the sandbox, and
the details already say it); the expected one still is. A failed public
case also gets ``replay.html``, its run scan by scan beside the reference's
(``mapping_assignment.replay``), and, when the case ships the reference's
changes, a detail naming the first scan and cell where the map parts from
the reference's (``first_difference_detail``).

"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image

from mapping_assignment.atomic_write import write_bytes_atomically
from mapping_assignment.case import Case
from mapping_assignment.cells import cell_name
from mapping_assignment.first_difference import compare_runs, difference_text
from mapping_assignment.render import cells_to_rgb, write_map_png
from mapping_assignment.replay import REPLAY_NAME, Rectangle, ReplayInput, write_replay
from mapping_assignment.scan_changes import ReferenceChanges, ScanChanges
from mapping_assignment.scan_geometry import beam_at_cell, scan_geometry

from .noise_feedback import noise_summary_text, noise_table_lines
from .results import CaseResult, CheckName, Detail, NoiseCaseResult, SubmissionResult
from .scoring import MapDifference, MapScore, UpdateProblem, UpdateSummary
from .verdict import Verdict

__all__ = [
    "DIFFERENCE_COLOUR",
    "check_details",
    "difference_picture",
    "first_difference_detail",
    "format_submission",
    "format_summary_line",
    "printable",
    "replay_input",
    "sandbox_text",
    "score_details",
    "score_summary",
    "updates_text",
    "write_pictures",
    "write_replays",
]

DIFFERENCE_COLOUR = (255, 0, 255)


def printable(text: str) -> str:
    r"""``text`` with control characters (terminal escapes, say) shown as ``?``, lines and tabs kept.

    >>> printable("ok\x1b[2Jgone\n")
    'ok?[2Jgone\n'
    """
    return "".join(c if c in "\n\t" or c.isprintable() else "?" for c in text)


def _bounds_text(bounds: tuple[int, int, int, int]) -> str:
    return f"x {bounds[0]}..{bounds[2]}, y {bounds[1]}..{bounds[3]}"


def _size_text(shape: tuple[int, int]) -> str:
    return f"the map is {shape[1]}x{shape[0]} cells, not the expected size"


def _difference_text(what: str, difference: MapDifference, against: str) -> str:
    if difference.shape is not None:
        return f"{what}: {_size_text(difference.shape)}"
    cells = "; ".join(
        f"({x}, {y}) expected {cell_name(want)}, got {cell_name(got)}" for x, y, want, got in difference.first
    )
    return f"{what}: {difference.count} cells differ from {against} (first: {cells})"


def _occupancy_text(difference: MapDifference) -> str:
    if difference.shape is not None:
        return f"E: {_size_text(difference.shape)}, so its occupied cells cannot be the reference's"
    cells = "; ".join(f"({x}, {y}) should {'' if want else 'not '}be occupied" for x, y, want, _ in difference.first)
    return f"E: the occupied cells differ from the reference's in {difference.count} cells (first: {cells})"


def _problem_text(problem: UpdateProblem, lines: Sequence[int]) -> str:
    line = f" (log line {lines[problem.scan]})" if problem.scan < len(lines) else ""
    text = f"scan {problem.scan}{line}: "
    if problem.rectangle is not None:
        x, y, width, height = problem.rectangle
        text += f"update x={x}, y={y}, width={width}, height={height}: "
    text += problem.reason
    needed, allowed = problem.needed, problem.allowed
    if needed is None and allowed is None:
        text += "; this scan changed nothing and the reference wrote nothing, so the update must be empty"
    elif needed is None and allowed is not None:
        text += f"; valid: an empty update, or a rectangle within {_bounds_text(allowed)}"
    elif needed is not None and allowed is not None:
        text += (
            f"; valid: a rectangle holding {_bounds_text(needed)} (the cells this scan changed) "
            f"within {_bounds_text(allowed)} (the cells it wrote)"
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


def first_difference_detail(
    case: Case, reference: ReferenceChanges, run: ScanChanges, first_problem: UpdateProblem | None
) -> Detail | None:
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
    return Detail(CheckName.MAP, text)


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


def sandbox_text(isolation: dict[str, object]) -> str:
    """The table's footer line: which sandbox mode ran, and what held."""
    if not isolation:
        return "sandbox: no run started"
    if "mode" not in isolation:
        return "sandbox: " + "; ".join(f"{key} {value}" for key, value in isolation.items())
    parts = [f"{isolation.get('mode')}"]
    for key in ("user", "namespaces", "files", "memory"):
        if key in isolation:
            parts.append(f"{key} {isolation[key]}")
    if isolation.get("limits", "all set") != "all set":
        parts.append(f"resource limits {isolation.get('limits')}")
    return "sandbox: " + "; ".join(parts)


def _case_row(case: CaseResult) -> str:
    return (
        f"  {case.name:<20} {case.verdict.value:<7} {case.e:>3} {case.c:>3} "
        f"{f'{case.points}/{case.max_points}':>7} {case.cpu_s:>8.2f} s"
    )


def _case_notes(case: CaseResult | NoiseCaseResult) -> list[str]:
    """What a case that did not get every point says: its verdict, message, details and output."""
    lines = [f"{case.name}: {case.verdict.value} ({case.verdict.meaning})"]
    lines.extend(f"  {text}" for text in case.message.splitlines() if text.strip())
    details = case.detail_lines() if isinstance(case, CaseResult) else case.details
    lines.extend(f"  {text}" for text in details)
    if case.output.strip():
        lines.append("  output:")
        lines.extend(f"    | {text}" for text in case.output.splitlines()[:40])
    return lines


def format_submission(result: SubmissionResult, verbose_sandbox: bool = True) -> str:
    """The terminal table of a submission, its total and grade, the noise level's own rows, then what failed.

    A public noisy case shows its scores even at full points: its F1 is worth reading either way.
    """
    width = max([20, *(len(case.name) for case in result.cases)])
    lines = [f"{result.submission}: {result.path}" + (" (unchanged since the last run)" if result.reused else "")]
    if result.cases:
        lines.append(f"  {'case':<{width}} verdict   E   C  points       time")
        for case in result.cases:
            lines.append(_case_row(case._replace(name=f"{case.name:<{width}}")))
        total = f"{result.total}/{result.max}"
        lines.append(f"  {'total':<{width}} {'':<7} {'':>3} {'':>3} {total:>7}   grade {result.grade}")
    lines.extend(noise_table_lines(result, width))
    for case in result.cases:
        if case.verdict is not Verdict.AC:
            lines.extend(_case_notes(case))
    for noisy in result.noise:
        if noisy.verdict is not Verdict.AC or noisy.details:
            lines.extend(_case_notes(noisy))
    if verbose_sandbox:
        lines.append(sandbox_text(result.sandbox))
    return "\n".join(lines)


def format_summary_line(result: SubmissionResult) -> str:
    """One line per student, for a class."""
    verdicts = " ".join(case.verdict.value for case in result.cases)
    note = " (unchanged)" if result.reused else ""
    return (
        f"{result.submission:<24} {result.total:>4}/{result.max:<4} grade {result.grade}  {verdicts}"
        f"{noise_summary_text(result)}{note}"
    )


def difference_picture(expected: np.ndarray, got: np.ndarray) -> np.ndarray:
    """RGB picture: ``got`` faded, with every cell that differs from ``expected`` in magenta."""
    picture = cells_to_rgb(got).astype(np.float32)
    picture = (picture * 0.4 + 255 * 0.6).astype(np.uint8)
    picture[np.flipud(got != expected)] = DIFFERENCE_COLOUR
    return picture


def _write_picture(path: Path, picture: np.ndarray) -> None:
    buffer = io.BytesIO()
    Image.fromarray(picture).save(buffer, format="PNG")
    write_bytes_atomically(path, buffer.getvalue())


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


def write_replays(result: SubmissionResult, directory: Path) -> list[Path]:
    """``replay.html`` of every failing public case under ``directory/<submission>/<case>/``."""
    written = []
    for case in result.cases:
        if case.replay is None or case.hidden:
            continue
        folder = directory / result.submission / case.name
        folder.mkdir(parents=True, exist_ok=True)
        write_replay(folder / REPLAY_NAME, case.replay)
        written.append(folder / REPLAY_NAME)
    return written


def write_pictures(result: SubmissionResult, directory: Path) -> list[Path]:
    """Pictures of every failing public case under ``directory/<submission>/<case>/``."""
    written = []
    for case in result.cases:
        if case.maps is None or case.hidden:
            continue
        folder = directory / result.submission / case.name
        folder.mkdir(parents=True, exist_ok=True)
        maps = case.maps
        pairs = [("map", maps.expected_map, maps.got_map), ("inflated_map", maps.expected_inflated, maps.got_inflated)]
        for name, expected, got in pairs:
            write_map_png(folder / f"expected_{name}.png", expected)
            written.append(folder / f"expected_{name}.png")
            # The shape is checked before anything is drawn: a map of 0 x 10**15 cells has no bytes but no
            # picture either, and the case's own size is the only one known to be drawable.
            if got is None or got.shape != expected.shape:
                continue
            write_map_png(folder / f"{name}.png", got)
            written.append(folder / f"{name}.png")
            _write_picture(folder / f"{name}_difference.png", difference_picture(expected, got))
            written.append(folder / f"{name}_difference.png")
    return written

"""The raytrace check of the RAYTRACE=stub kit: a student's ``raytrace`` against the course's traversals.

    python -m mapping_assignment.raytrace_check [--mapping FILE] [--segments N]

The kit ships this file as ``mapping_assignment/raytrace_check.py``; its
``make test`` runs it after the grader's table. It calls ``raytrace(start,
end)`` of the ``Mapping`` in FILE on many segments between cells (every
short offset, so all eight octants and zero length; exact ties, where the
line passes through a cell corner; axis-parallel, short random and long
random segments, also with cells outside the map) and compares each answer
with the cells the course's raytrace gives for it. Those are data, not code:
the file ``raytrace_segments.json`` beside this one holds every segment with
its expected cells (``load_segments``). An answer matches when it holds the
same cells, in any order: that is all the maps depend on.

It prints one line when every segment matches, else how many differ and the
first few, with the cells missing and the cells too many. It earns no points
by itself: a wrong raytrace shows in the grader's table as wrong free cells.
Exit code 0 when the check ran, whatever it found; 2 for bad arguments or a
missing segments file.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import operator
import re
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from enum import Enum
from pathlib import Path
from typing import Any, NamedTuple

from mapkit.core.case import COURSE_PARAMS
from mapkit.core.cells import Cell
from mapping_assignment.errors import AssignmentError
from mapping_assignment.submission import SubmissionError, load_submission, make_mapping, student_traceback

__all__ = [
    "MOVES",
    "SEGMENTS_FILE",
    "CheckResult",
    "CheckStatus",
    "Mismatch",
    "SegmentDataError",
    "Traversal",
    "check_raytrace",
    "decode_moves",
    "format_result",
    "load_segments",
    "main",
    "parse_segments",
]


SEGMENTS_FILE = Path(__file__).with_name("raytrace_segments.json")
# The step from one cell of a traversal to the next, by its letter in the segments file.
MOVES: dict[str, Cell] = {
    "E": (1, 0),
    "W": (-1, 0),
    "N": (0, 1),
    "S": (0, -1),
    "F": (1, 1),
    "G": (-1, 1),
    "H": (-1, -1),
    "J": (1, -1),
}
_RUN = re.compile(r"(\d*)([A-Z])")
DEFAULT_TIME_LIMIT_S = 60.0
MISMATCHES_SHOWN = 5
CELLS_SHOWN = 8  # a cell list up to this long is printed whole
STUDENT_FILE = Path("mapping_assignment/mapping.py")


class Traversal(NamedTuple):
    start: Cell
    end: Cell
    expected: tuple[Cell, ...]  # the cells of the course's raytrace


class SegmentDataError(AssignmentError, ValueError):
    """The segments file is missing or damaged; the message names it and says what to do."""


def load_segments(path: Path = SEGMENTS_FILE, count: int | None = None) -> list[Traversal]:
    """The first ``count`` (default: all) segments of the file at ``path`` and the cells expected for them."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise SegmentDataError(
            f"{path}: cannot read the raytrace check's segments ({error.strerror}); unzip the kit again to restore it"
        ) from None
    return parse_segments(text, path, count)


def parse_segments(text: str, source: Path, count: int | None = None) -> list[Traversal]:
    """The first ``count`` (default: all) segments of ``text`` (the segments file at ``source``).

    The file is JSON (written by the staff's kit build): ``{"segments":
    [[start_x, start_y, end_x, end_y, moves], ...]}``; ``moves`` is null for
    no cell, else the cells from the start one move at a time, each letter
    of ``MOVES`` a step to the next cell and a number before a letter
    repeating it.

    >>> parse_segments('{"segments": [[0, 0, 2, 1, "ENW"]]}', Path("s.json"))
    [Traversal(start=(0, 0), end=(2, 1), expected=((0, 0), (1, 0), (1, 1), (0, 1)))]
    """
    found: list[Traversal] = []
    try:
        for row in json.loads(text)["segments"][:count]:
            start_x, start_y, end_x, end_y, moves = row
            start, end = (int(start_x), int(start_y)), (int(end_x), int(end_y))
            found.append(Traversal(start, end, tuple(decode_moves(start, moves))))
    except (ValueError, KeyError, TypeError) as error:
        where = f" (segment {len(found) + 1})"
        raise SegmentDataError(
            f"{source}: the raytrace check's segments are damaged{where}: {type(error).__name__}: {error}; "
            "unzip the kit again to restore the file"
        ) from None
    return found


def decode_moves(start: Cell, moves: str | None) -> list[Cell]:
    """The cells ``moves`` stand for, from ``start`` (see ``load_segments``).

    >>> decode_moves((5, 5), "2EG"), decode_moves((0, 0), None)
    ([(5, 5), (6, 5), (7, 5), (6, 6)], [])
    """
    if moves is None:
        return []
    x, y = start
    cells = [start]
    for count, letter in _RUN.findall(moves):
        step_x, step_y = MOVES[letter]
        for _ in range(int(count or 1)):
            x, y = x + step_x, y + step_y
            cells.append((x, y))
    return cells


class CheckStatus(str, Enum):
    PASSED = "passed"
    FAILED = "failed"  # some segments differ
    NOT_WRITTEN = "not written"  # raytrace raises NotImplementedError
    BROKEN = "broken"  # the file cannot be loaded, or the check ran out of time


class Mismatch(NamedTuple):
    start: Cell
    end: Cell
    expected: tuple[Cell, ...]
    got: tuple[Cell, ...] | None  # None when raytrace raised or returned no list of cells
    problem: str


class CheckResult(NamedTuple):
    status: CheckStatus
    checked: int
    differ: int
    first: tuple[Mismatch, ...]
    message: str = ""  # NOT_WRITTEN, BROKEN: why; else the traceback of raytrace's first exception, if any


class _NotCells(ValueError):
    """raytrace returned something that is not a list of (x, y) cells."""


class _OutOfTime(BaseException):
    """Raised in the middle of raytrace; not an Exception, so a student's ``except Exception`` lets it through."""


def _cells_of(answer: Any) -> tuple[Cell, ...]:
    """The cells of an answer, as int pairs; ``_NotCells`` saying what is wrong with it."""
    if answer is None or isinstance(answer, str | bytes) or not hasattr(answer, "__iter__"):
        raise _NotCells(f"returned {'None' if answer is None else type(answer).__name__}, not a list of (x, y) cells")
    cells = []
    for position, item in enumerate(answer):
        try:
            x, y = item
            if isinstance(x, bool) or isinstance(y, bool):
                raise TypeError
            cells.append((operator.index(x), operator.index(y)))
        except (TypeError, ValueError):
            raise _NotCells(f"item {position} is {item!r:.40}, not an (x, y) pair of whole numbers") from None
    return tuple(cells)


def _difference(expected: Sequence[Cell], got: Sequence[Cell], start: Cell, end: Cell) -> str:
    missing = sorted(set(expected) - set(got))
    extra = sorted(set(got) - set(expected))
    parts = []
    if missing:
        parts.append(f"missing {len(missing)}: {_cell_list(missing)}")
    if extra:
        parts.append(f"too many {len(extra)}: {_cell_list(extra)}")
    if end in extra:
        parts.append("the end cell must be left out")
    if start in missing:
        parts.append("the start cell must be in the list")
    return "; ".join(parts)


def _cell_list(cells: Sequence[Cell]) -> str:
    shown = ", ".join(f"({x}, {y})" for x, y in cells[:CELLS_SHOWN])
    return shown + (", ..." if len(cells) > CELLS_SHOWN else "")


@contextlib.contextmanager
def _time_limit(seconds: float) -> Iterator[None]:
    """Stop a raytrace that never returns (a loop that does not end), where the system has timers."""
    if not hasattr(signal, "setitimer") or seconds <= 0:
        yield
        return

    def expire(signum: int, frame: Any) -> None:
        raise _OutOfTime

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def check_raytrace(
    raytrace: Callable[[Cell, Cell], Any],
    cases: Sequence[Traversal],
    source: Path = STUDENT_FILE,
    time_limit_s: float = DEFAULT_TIME_LIMIT_S,
) -> CheckResult:
    """Compare ``raytrace`` with the expected cells of every segment of ``cases``.

    ``source`` is the student's file: tracebacks show only its lines.

    >>> cases = [Traversal((0, 0), (2, 0), ((0, 0), (1, 0))), Traversal((3, 3), (3, 3), ())]
    >>> check_raytrace(lambda s, e: [(1, 0), (0, 0)] if s != e else [], cases).status
    <CheckStatus.PASSED: 'passed'>
    >>> check_raytrace(lambda s, e: [(0, 0), (1, 0), (2, 0)], cases).first[0].problem
    'too many 1: (2, 0); the end cell must be left out'
    """
    first: list[Mismatch] = []
    differ, checked, traceback_text = 0, 0, ""
    segment = Traversal((0, 0), (0, 0), ())
    try:
        with _time_limit(time_limit_s):
            for segment in cases:
                start, end, expected = segment
                try:
                    got, problem = _judge(raytrace(start, end), expected, start, end)
                except NotImplementedError as error:
                    if checked == 0:
                        return CheckResult(CheckStatus.NOT_WRITTEN, 0, 0, (), str(error) or "NotImplementedError")
                    got, problem = None, f"raised NotImplementedError: {error}"
                except Exception as error:
                    got, problem = None, f"raised {type(error).__name__}: {error}"
                    traceback_text = traceback_text or student_traceback(error, source)
                checked += 1
                if problem:
                    differ += 1
                    if len(first) < MISMATCHES_SHOWN:
                        first.append(Mismatch(start, end, expected, got, problem))
    except _OutOfTime:
        start, end, _ = segment
        message = (
            f"the check ran out of time ({time_limit_s:g} s) in raytrace({start}, {end}) after {checked} segments; "
            "does its loop always end?"
        )
        return CheckResult(CheckStatus.BROKEN, checked, differ, tuple(first), message)
    status = CheckStatus.FAILED if differ else CheckStatus.PASSED
    return CheckResult(status, checked, differ, tuple(first), traceback_text)


def _judge(answer: Any, expected: tuple[Cell, ...], start: Cell, end: Cell) -> tuple[tuple[Cell, ...] | None, str]:
    """The answer's cells (None when it is no list of cells) and what is wrong with them ("" if nothing)."""
    try:
        got = _cells_of(answer)
    except _NotCells as error:
        return None, str(error)
    return got, "" if set(got) == set(expected) else _difference(expected, got, start, end)


def format_result(result: CheckResult, source: Path) -> str:
    """What ``make test`` prints below the grader's table."""
    head = f"raytrace check ({source}, against the course's algorithm):"
    if result.status is CheckStatus.PASSED:
        return f"{head} OK, all {result.checked} segments match"
    if result.status is CheckStatus.NOT_WRITTEN:
        return f"{head} not written yet (NotImplementedError)\n  {result.message}"
    if result.status is CheckStatus.BROKEN:
        lines = [f"{head} could not finish; {result.differ} of the {result.checked} segments checked differ"]
    else:
        lines = [f"{head} {result.differ} of {result.checked} segments differ"]
    if result.first:
        lines.append(f"  the first {len(result.first)} (cells as (x, y)):")
    for mismatch in result.first:
        lines.append(f"  raytrace({mismatch.start}, {mismatch.end}): {mismatch.problem}")
        if len(mismatch.expected) <= CELLS_SHOWN and (mismatch.got is None or len(mismatch.got) <= CELLS_SHOWN):
            got = "-" if mismatch.got is None else f"[{_cell_list(mismatch.got)}]"
            lines.append(f"    expected [{_cell_list(mismatch.expected)}]")
            lines.append(f"    got      {got}")
    if result.message:
        lines.extend(f"  {line}" for line in result.message.splitlines())
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m mapping_assignment.raytrace_check",
        description="Compare the raytrace of a mapping.py with the course's traversals of many segments.",
    )
    parser.add_argument("--mapping", type=Path, default=STUDENT_FILE, help="the mapping.py (default: %(default)s)")
    parser.add_argument("--segments", type=int, help="check only the first N segments of the file (default: all)")
    parser.add_argument(
        "--time-limit", type=float, default=DEFAULT_TIME_LIMIT_S, help="seconds for all segments (default: %(default)g)"
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the check; 0 when it ran (whatever it found), 2 for bad arguments or a missing file."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as stop:
        return 2 if stop.code else 0
    if args.segments is not None and args.segments < 1:
        print(f"error: --segments must be at least 1, not {args.segments}", file=sys.stderr)
        return 2
    if not args.mapping.is_file():
        print(f"error: {args.mapping}: no such file", file=sys.stderr)
        return 2
    try:
        mapping = make_mapping(load_submission(args.mapping), COURSE_PARAMS.radius)
        raytrace = mapping.raytrace
    except SubmissionError as error:
        result = CheckResult(CheckStatus.BROKEN, 0, 0, (), f"{args.mapping} failed in {error.phase}:\n{error.details}")
    except AttributeError:
        result = CheckResult(CheckStatus.BROKEN, 0, 0, (), "class Mapping has no method raytrace(self, start, end)")
    else:
        try:
            chosen = load_segments(SEGMENTS_FILE, args.segments)
        except SegmentDataError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        result = check_raytrace(raytrace, chosen, args.mapping.resolve(), args.time_limit)
    print(format_result(result, args.mapping))
    return 0


if __name__ == "__main__":
    sys.exit(main())

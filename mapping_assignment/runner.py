"""Run a submission on a case and draw the maps it builds.

    python -m mapping_assignment CASE [--mapping FILE] [--out DIR] [--optional TEXT]

CASE is a course log (``.txt``) or a case directory of ``testcases/``.
For every line of the log the runner builds the ``PoseStamped`` and
``LaserScan`` messages, calls ``update_map``, and at the end calls
``inflate_map`` on a deep copy of the map. It writes ``map.png``,
``inflated_map.png`` and ``replay.html`` (the run scan by scan, beside the
reference's for a public case: ``mapping_assignment.replay``) to DIR
(default ``maps/<case name>/``); when the submission fails, the replay of
the scans before the failure.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple, TextIO

from .case import Case, CaseError, MapParams, load_case
from .course_log import LogFormatError
from .grid_map import GridMap
from .messages import pose_message, scan_message
from .render import write_map_png
from .submission import SubmissionError, load_submission, make_mapping, student_traceback

__all__ = ["RunResult", "ScanCallback", "main", "new_grid_map", "run_case"]

STUB_PATH = Path(__file__).with_name("mapping.py")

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
) -> RunResult:
    """Feed every scan of ``case`` to ``mapping``, then inflate a copy of the map.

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


class _Progress:
    """A one-line progress counter on a terminal; silent when output is a file."""

    def __init__(self, total: int, stream: TextIO) -> None:
        self.total = total
        self.stream = stream
        self.active = stream.isatty()
        self.step = max(1, total // 100)

    def __call__(self, index: int, grid_map: Any, update: Any) -> None:
        if self.active and (index % self.step == 0 or index + 1 == self.total):
            self.stream.write(f"\rscan {index + 1}/{self.total}")
            self.stream.flush()

    def clear(self) -> None:
        if self.active:
            self.stream.write("\r" + " " * 40 + "\r")
            self.stream.flush()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m mapping_assignment",
        description="Run a mapping.py on a case and draw map.png and inflated_map.png.",
    )
    parser.add_argument("case", type=Path, help="a course log (.txt) or a case directory")
    parser.add_argument("--mapping", type=Path, default=STUB_PATH, help="the mapping.py to run (default: %(default)s)")
    parser.add_argument("--out", type=Path, help="where to write the maps (default: maps/<case name>/)")
    parser.add_argument("--optional", help="passed as the 'optional' argument of Mapping(...)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Exit code 0 on success, 1 when the submission failed, 2 for bad input."""
    args = build_parser().parse_args(argv)
    try:
        case = load_case(args.case)
    except (CaseError, LogFormatError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if not args.mapping.is_file():
        print(f"error: {args.mapping}: no such file", file=sys.stderr)
        return 2
    out = args.out if args.out is not None else Path("maps") / case.name
    progress = _Progress(len(case.records), sys.stderr)
    from .replay import REPLAY_NAME, ReplayRecorder, write_replay  # only the command line draws a replay

    recorder = ReplayRecorder(case.params)

    def on_scan(index: int, grid_map: Any, update: Any) -> None:
        progress(index, grid_map, update)
        recorder(index, grid_map, update)

    title = f"{args.mapping.name} on {case.name}"
    started = time.perf_counter()
    try:
        module = load_submission(args.mapping)
        mapping = make_mapping(module, case.params.radius, args.optional)
        result = run_case(mapping, case, args.mapping.resolve(), on_scan=on_scan)
        cells = grid_cells(result.grid_map, "the map update_map returned")
        inflated = grid_cells(result.inflated, "the map inflate_map returned")
    except SubmissionError as error:
        progress.clear()
        print(f"{args.mapping} failed in {error.phase}:\n{error.details}", file=sys.stderr)
        if recorder.recorder.scans:
            out.mkdir(parents=True, exist_ok=True)
            note = f"partial: {args.mapping.name} failed in {error.phase}; this replay shows the scans before"
            write_replay(out / REPLAY_NAME, recorder.replay(case, title, [note]))
            print(f"replay of the scans before the failure: {out / REPLAY_NAME}", file=sys.stderr)
        return 1
    progress.clear()
    out.mkdir(parents=True, exist_ok=True)
    write_map_png(out / "map.png", cells)
    write_map_png(out / "inflated_map.png", inflated)
    first = write_replay(out / REPLAY_NAME, recorder.replay(case, title))
    elapsed = time.perf_counter() - started
    print(
        f"{case.name}: {result.scans} scans in {elapsed:.2f} s "
        f"(update_map {result.update_seconds:.2f} s, inflate_map {result.inflate_seconds:.2f} s); "
        f"maps in {out}/"
    )
    print(f"replay: {out / REPLAY_NAME} (open it in a browser)" + (f"; {first}" if first else ""))
    return 0

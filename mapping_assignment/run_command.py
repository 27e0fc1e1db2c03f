"""The runner's command line: run a submission on a case and draw the maps it builds.

    python -m mapping_assignment CASE [--mapping FILE] [--out DIR] [--optional TEXT]
        [--bag [OUT] [--storage mcap|sqlite3] [--values ros|course]] [--save-map [PREFIX]]

CASE is a course log (``.txt``) or a case directory of ``testcases/``. The
run is ``mapping_assignment.runner.run_case``'s. It writes ``map.png``,
``inflated_map.png`` and ``replay.html`` (the run scan by scan, beside the
reference's for a public case: ``mapping_assignment.replay``) to DIR
(default ``maps/<case name>/``); when the submission fails, the replay of
the scans before the failure. With ``--bag`` and ``--save-map`` it also
writes a bag of the run and nav2 map files (``mapping_assignment.ros_outputs``).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any, TextIO

from mapkit.core.case import CaseError, find_case, load_case
from mapkit.core.course_log import LogFormatError
from mapkit.core.render import write_map_png

from .grid_map import GridMap
from .replay import REPLAY_NAME, ReplayRecorder, write_replay
from .ros_outputs import RosOutputError, RosOutputs, add_ros_options
from .runner import grid_cells, run_case
from .submission import SubmissionError, load_submission, make_mapping

__all__ = ["PARTIAL_MAP", "STUB_PATH", "build_parser", "main"]

PARTIAL_MAP = "partial_map.png"  # the map after the last scan that worked, when a later one failed

STUB_PATH = Path(__file__).with_name("mapping.py")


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


def _scan_count(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, not {text}")
    return value


def _partial_map(out: Path, last: list[Any]) -> None:
    """A failed run leaves no maps of an earlier one: only the map after its last good scan, named as partial."""
    for name in ("map.png", "inflated_map.png", PARTIAL_MAP):
        (out / name).unlink(missing_ok=True)
    if not last:
        return
    index, cells = last
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_map_png(out / PARTIAL_MAP, cells)
    except ValueError:
        return  # no map to draw (no cell at all)
    print(f"partial map, after scan {index} (the last that worked): {out / PARTIAL_MAP}", file=sys.stderr)
    print(
        f"to run only the scans before the failure: add --scans {index + 1} (make run SCANS={index + 1})",
        file=sys.stderr,
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m mapping_assignment",
        description="Run a mapping.py on a case and draw map.png and inflated_map.png.",
    )
    parser.add_argument("case", type=Path, help="a course log (.txt), a case directory, or a public case's name")
    parser.add_argument("--mapping", type=Path, default=STUB_PATH, help="the mapping.py to run (default: %(default)s)")
    parser.add_argument("--out", type=Path, help="where to write the maps (default: maps/<case name>/)")
    parser.add_argument("--optional", help="passed as the 'optional' argument of Mapping(...)")
    parser.add_argument("--scans", type=_scan_count, metavar="N", help="run only the first N scans of the case")
    add_ros_options(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Exit code 0 on success, 1 when the submission failed, 2 for bad input or an output it cannot write."""
    args = build_parser().parse_args(argv)
    try:
        case = load_case(find_case(args.case))
    except (CaseError, LogFormatError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if args.scans is not None:
        case = case._replace(records=case.records[: args.scans])
    if not args.mapping.is_file():
        print(f"error: {args.mapping}: no such file", file=sys.stderr)
        return 2
    out = args.out if args.out is not None else Path("maps") / case.name
    try:
        ros = RosOutputs.from_args(args, case, out)
    except RosOutputError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    progress = _Progress(len(case.records), sys.stderr)
    recorder = ReplayRecorder(case.params)
    last: list[Any] = []  # the map the last scan returned, for a partial map when a later one fails

    def on_scan(index: int, grid_map: Any, update: Any) -> None:
        progress(index, grid_map, update)
        recorder(index, grid_map, update)
        if isinstance(grid_map, GridMap):  # a copy: the scan that fails may have written half its cells first
            last[:] = [index, grid_map.cells().copy()]

    title = f"{args.mapping.name} on {case.name}"
    started = time.perf_counter()
    try:
        module = load_submission(args.mapping)
        mapping = make_mapping(module, case.params.radius, args.optional)
        result = run_case(mapping, case, args.mapping.resolve(), on_scan=ros.hook(on_scan))
        cells = grid_cells(result.grid_map, "the map update_map returned")
        inflated = grid_cells(result.inflated, "the map inflate_map returned")
    except SubmissionError as error:
        progress.clear()
        print(f"{args.mapping} failed in {error.phase}:\n{error.details}", file=sys.stderr)
        _partial_map(out, last)
        if recorder.recorder.scans:
            out.mkdir(parents=True, exist_ok=True)
            note = f"partial: {args.mapping.name} failed in {error.phase}; this replay shows the scans before"
            write_replay(out / REPLAY_NAME, recorder.replay(case, title, [note]))
            print(f"replay of the scans before the failure: {out / REPLAY_NAME}", file=sys.stderr)
        return 1
    progress.clear()
    out.mkdir(parents=True, exist_ok=True)
    (out / PARTIAL_MAP).unlink(missing_ok=True)
    write_map_png(out / "map.png", cells)
    write_map_png(out / "inflated_map.png", inflated)
    first = write_replay(out / REPLAY_NAME, recorder.replay(case, title))
    try:
        written = ros.write(cells, inflated)
    except RosOutputError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    elapsed = time.perf_counter() - started
    print(
        f"{case.name}: {result.scans} scans in {elapsed:.2f} s "
        f"(update_map {result.update_seconds:.2f} s, inflate_map {result.inflate_seconds:.2f} s); "
        f"maps in {out}/"
    )
    print(f"replay: {out / REPLAY_NAME} (open it in a browser)" + (f"; {first}" if first else ""))
    for line in written:
        print(line)
    return 0

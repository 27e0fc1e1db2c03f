"""Grader overhead: the wall time of grading the readable reference on the four official stages,
against the time spent inside its own ``update_map`` and ``inflate_map``.

The reference is graded as any submission is, through ``python -m mapkit.grader
grade`` with ``--jobs 1`` (one run at a time, so the wall time is the sum of
the work and no run hides behind another), wrapped by
``timed_submission.py``, which adds up the seconds spent in each call and
prints them; the grader keeps that line as the run's output. So both figures
come from the same run: everything outside the submission's two methods
(interpreter start, reading the stages and computing their expected maps,
starting the sandboxes, building the messages, sending and checking every
scan's changes and update, comparing the maps, the report) is overhead,
including what the grader does on the second core while a run goes on, as
far as it delays the end.
"""

from __future__ import annotations

import re
import shutil
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

from mapkit.grader.sandbox.jail import SandboxMode

from .grader_process import GraderProcessError, run_grader
from .reference_speed import READABLE_REFERENCE
from .sandbox_modes import grade_options

__all__ = ["TIMED_SUBMISSION", "GraderOverhead", "OverheadRun", "measure_grader_overhead", "write_timed_submission"]

TIMED_SUBMISSION = Path(__file__).with_name("timed_submission.py")
_TIMING_LINE = re.compile(r"bench-timing update_map_s=(\S+) inflate_map_s=(\S+) calls=(\d+)")


class OverheadRun(NamedTuple):
    total_s: float  # the grader's whole process
    inside_s: float  # in update_map and inflate_map, over all stages
    sandbox_s: float  # wall time of the sandboxed runs, over all stages
    verdicts: tuple[str, ...]

    @property
    def outside_fraction(self) -> float:
        return (self.total_s - self.inside_s) / self.total_s


class GraderOverhead(NamedTuple):
    mode: SandboxMode
    stages: tuple[Path, ...]
    runs: tuple[OverheadRun, ...]

    def median(self, field: str) -> float:
        return statistics.median(getattr(run, field) for run in self.runs)


def write_timed_submission(folder: Path, wrapped: Path = READABLE_REFERENCE) -> Path:
    """A submission folder holding the timing wrapper around the submission file ``wrapped``."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(TIMED_SUBMISSION, folder / "mapping.py")
    shutil.copyfile(wrapped, folder / "wrapped_mapping.py")
    return folder


def _inside_seconds(output: str, case: str) -> float:
    match = _TIMING_LINE.search(output)
    if match is None:
        raise GraderProcessError(f"the timed run of {case} printed no timing line; its output was: {output[:500]!r}")
    return float(match.group(1)) + float(match.group(2))


def measure_grader_overhead(stages: Sequence[Path], rounds: int, scratch: Path, mode: SandboxMode) -> GraderOverhead:
    """Grade the timed reference on ``stages`` ``rounds`` times, every run isolated as ``mode`` says."""
    submission = write_timed_submission(scratch / "timed_reference")
    runs = []
    for round_number in range(rounds):
        # The mode is named rather than left to "auto": where bubblewrap cannot run, auto as root picks the
        # dedicated uid, which refuses to grade while the kit's files are readable to others.
        arguments = [str(submission), "--cases", *(str(stage) for stage in stages), "--jobs", "1", *grade_options(mode)]
        graded = run_grader(arguments, scratch, f"overhead-{round_number}")
        cases = graded.records[0]["cases"]
        inside = sum(_inside_seconds(case["output"], case["name"]) for case in cases)
        sandbox = sum(case["wall_s"] for case in cases)
        verdicts = tuple(case["verdict"] for case in cases)
        runs.append(OverheadRun(graded.wall_s, inside, sandbox, verdicts))
    return GraderOverhead(mode, tuple(stages), tuple(runs))

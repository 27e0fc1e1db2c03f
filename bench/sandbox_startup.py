"""Start-up per run: one whole sandboxed run of a submission that does nothing, jail against no sandbox.

A run is ``mapkit.grader.sandbox.run.run_in_sandbox`` with no child started ahead, as
the grader's first run of a class makes it: ``start_child`` (the interpreter,
numpy and the kit, in the jail or on the host), the settings on stdin, the
child's ``hello``, one frame per scan, ``done`` with the inflated map, and the
teardown (the child killed and reaped, its cgroup and files removed). The
submission is ``trivial_submission.py`` on a case of ``STARTUP_SCANS`` scans
of the course's map, so what is timed is the sandbox's fixed cost. Both modes
run in this process, alternating run by run after one untimed run of each
(which fills the page cache and the grader's import caches for both alike).
"""

from __future__ import annotations

import os
import statistics
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

from mapkit.core.case import Case, load_case
from mapkit.core.run_facts import ScanFrame
from mapkit.grader.judge.submissions import find_submissions
from mapkit.grader.sandbox.jail import SandboxMode
from mapkit.grader.sandbox.monitor import RunStatus
from mapkit.grader.sandbox.run import Limits, SubmissionFiles, run_in_sandbox

from .errors import BenchError
from .sandbox_modes import BASELINE, JAIL, bubblewrap_version
from .timing import Timing, time_alternating

__all__ = ["TRIVIAL_SUBMISSION", "ModeStartup", "SandboxStartup", "StartupError", "measure_sandbox_startup"]

TRIVIAL_SUBMISSION = Path(__file__).with_name("trivial_submission.py")


class StartupError(BenchError, RuntimeError):
    """A run of the trivial submission did not reach ``done``; the message says how it ended."""


class ModeStartup(NamedTuple):
    mode: SandboxMode
    whole: Timing  # run_in_sandbox from its call to its return
    from_settings_s: float  # median of the runs' own wall time, which counts from when the settings are given

    @property
    def before_settings_s(self) -> float:
        """Median whole run less the median from the settings on: about the child's start."""
        return self.whole.median - self.from_settings_s


class SandboxStartup(NamedTuple):
    case: Path
    scans: int
    cells: int
    baseline: ModeStartup
    jail: ModeStartup | None  # None: bubblewrap cannot run here
    jail_problem: str  # why not, in the grader's words; "" when the jail ran
    bubblewrap: str  # its version, "" when not run
    as_root: bool  # as root, every run of either mode gets a cgroup, and the jail's uid map is written for it

    @property
    def extra_s(self) -> float | None:
        """The jail's cost per run: the difference of the two medians."""
        return None if self.jail is None else self.jail.whole.median - self.baseline.whole.median


def _trivial_files() -> SubmissionFiles:
    # Read as the grader reads a submission, so the run gets exactly what a class's run would.
    [submission] = find_submissions([TRIVIAL_SUBMISSION])
    if submission.files is None:
        raise StartupError(f"{TRIVIAL_SUBMISSION}: {submission.problem}")
    return submission.files


def _ignore(frame: ScanFrame) -> None:
    """Frames are not scored here: scoring is the same in both modes and not the sandbox's cost."""


def _one_run(files: SubmissionFiles, case: Case, mode: SandboxMode, kept: list[float]) -> Callable[[], None]:
    cells = case.params.width * case.params.height

    def run() -> None:
        result = run_in_sandbox(files, case, cells, _ignore, Limits(), mode)
        if result.status is not RunStatus.DONE:
            raise StartupError(
                f"the trivial submission's run {mode.value} ended with {result.status.value}"
                f"{' in ' + result.phase if result.phase else ''}: {result.details[:500]}"
            )
        kept.append(result.wall_s)

    return run


def measure_sandbox_startup(case_path: Path, rounds: int, jail_problem: str) -> SandboxStartup:
    """Time ``rounds`` runs per mode on ``case_path``; the jail's only when ``jail_problem`` is ''."""
    case = load_case(case_path)
    files = _trivial_files()
    modes = [BASELINE] if jail_problem else [BASELINE, JAIL]
    kept: dict[SandboxMode, list[float]] = {mode: [] for mode in modes}
    runs = [_one_run(files, case, mode, kept[mode]) for mode in modes]
    for run in runs:
        run()
    for times in kept.values():
        times.clear()
    timings = time_alternating(runs, rounds)
    measured = {
        mode: ModeStartup(mode, timing, statistics.median(kept[mode]))
        for mode, timing in zip(modes, timings, strict=True)
    }
    return SandboxStartup(
        case_path,
        len(case.records),
        case.params.width * case.params.height,
        measured[BASELINE],
        measured.get(JAIL),
        jail_problem,
        "" if jail_problem else bubblewrap_version(),
        os.geteuid() == 0,
    )

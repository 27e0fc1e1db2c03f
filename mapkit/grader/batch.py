"""Grade a class at once: every (submission, case) pair in parallel, resumable.

Runs go to a pool of ``jobs`` threads, each of which waits on one sandboxed
child, in submission order, so whole submissions finish early, a
submission's hidden runs only after its visible ones (``mapkit.grader.judge.run_phases``); the next
``jobs`` children are started ahead (``mapkit.grader.sandbox.child_pool``), which hides a
child's start where a core is idle (``make bench``'s grader overhead, with
``--jobs 1``). On a terminal a progress line says how many runs are graded and how far each
running public case is, scan by scan (``Progress``); in a file or a CI log,
one line as each submission is graded, with its total, the time so far
and how long the rest should take. A broken
submission only ever produces its own verdicts. With ``out``, each
submission's record is written atomically (``out/<student>.json``) as soon
as its last case is graded; a rerun reuses a record whose ``key`` (a hash
of the submission's files, every case's files, the grader's config and the
limits) is unchanged, and regrades everything else.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TextIO

from mapkit.core.atomic_write import write_text_atomically
from mapkit.core.safe_text import shown
from mapkit.core.verdict import Verdict
from mapkit.grader import config
from mapkit.grader.judge.grading import GradeSettings, ScanProgress, grade_case, unscored_result
from mapkit.grader.judge.results import CaseResult, SubmissionResult
from mapkit.grader.judge.run_failure import STOPPED_RUNNING
from mapkit.grader.judge.run_phases import PhasedRuns, RunTask
from mapkit.grader.judge.submissions import Submission
from mapkit.grader.judge.suite import GradingCase
from mapkit.grader.outputs.report import file_name_for, read_record, record
from mapkit.grader.sandbox.child_pool import ChildPool
from mapkit.grader.sandbox.run import PACKAGE_ROOT

__all__ = ["Progress", "duration_text", "grade_class", "out_of_time", "rerun_key", "secret_paths_for"]


def rerun_key(submission: Submission, cases: Sequence[GradingCase], settings: GradeSettings) -> str:
    hasher = hashlib.sha256()
    for part in (submission.digest, *(case.digest for case in cases), config.fingerprint(), settings.describe()):
        hasher.update(part.encode() + b"\0")
    return hasher.hexdigest()


def secret_paths_for(
    submissions: Sequence[Submission], cases: Sequence[GradingCase], outputs: Sequence[Path] = ()
) -> tuple[str, ...]:
    """What a running submission must be unable to read: the grader's tree, the cases, every submission, the outputs.

    The jail never holds them (its root is an allow-list); the dedicated-uid
    mode refuses to grade while any is readable to the run's uid. Left out:
    the interpreter (a venv in the repository holds nothing secret), the
    student-side package ``mapping_assignment`` and the kit's core ``mapkit/core``.
    """
    paths: set[Path] = set()
    if (PACKAGE_ROOT / "pyproject.toml").is_file():
        paths.update(entry for entry in PACKAGE_ROOT.iterdir() if entry.is_dir() and not entry.is_symlink())
        paths -= {PACKAGE_ROOT / "mapping_assignment", PACKAGE_ROOT / "mapkit"}
    # The run's own imports (the core, the student package) stay readable; every other part of the kit is not.
    kit = PACKAGE_ROOT / "mapkit"
    paths.update(entry for entry in kit.iterdir() if entry.is_dir() and entry.name not in ("core", "__pycache__"))
    for grading_case in cases:
        path = grading_case.case.path
        paths.update((path, path.parent) if path.is_dir() else (path.parent,))
    for submission in submissions:
        paths.update((submission.folder, submission.folder.parent))
    paths.update(outputs)
    interpreter = [Path(p).resolve() for p in (sys.prefix, sys.base_prefix, os.path.dirname(os.__file__))]
    resolved = {path.resolve() for path in paths if path.exists()}
    return tuple(sorted(str(p) for p in resolved if not any(p == k or p in k.parents for k in interpreter)))


def duration_text(seconds: float) -> str:
    """A duration as a log line gives it.

    >>> duration_text(41.6), duration_text(200), duration_text(7322)
    ('42 s', '3 min 20 s', '2 h 2 min')
    """
    whole = round(seconds)
    if whole < 60:
        return f"{whole} s"
    if whole < 3600:
        return f"{whole // 60} min {whole % 60} s"
    return f"{whole // 3600} h {whole % 3600 // 60} min"


class Progress:
    """How the grading goes: a line on a terminal, kept up to date; in a file, a line per submission graded.

    On a terminal, the line says how many runs are graded and each public run's scans:

    >>> import io
    >>> class Terminal(io.StringIO):
    ...     def isatty(self) -> bool:
    ...         return True
    >>> line = Progress(2, 1, Terminal(), interval_s=0.0)
    >>> line.scans("square_room")(217, 508)
    >>> line.stream.getvalue().split("\\r")[-1].rstrip("\\x1b[K")
    'graded 0/2 runs, 0/1 submissions; square_room scan 217/508'

    In a log, each submission graded is a line of its own, the time left
    estimated from the runs graded so far:

    >>> log = Progress(16, 2, io.StringIO(), clock=iter([0.0, 30.0]).__next__)
    >>> log.update(cases=8)
    >>> log.submission_graded("alice", "77/88")
    >>> log.stream.getvalue()
    'graded alice: 77/88 (1/2 submissions, 30 s so far, about 30 s left)\\n'
    """

    def __init__(
        self,
        cases: int,
        submissions: int,
        stream: TextIO | None = None,
        interval_s: float = 0.1,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.active = self.stream.isatty()
        self.cases, self.submissions = cases, submissions
        self.cases_done = self.submissions_done = 0
        self.interval_s = interval_s
        self.running: dict[str, tuple[int, int]] = {}  # run name: (scans reported, scans of the case)
        self._lock = threading.Lock()
        self._shown_at = 0.0
        self._clock = clock
        self._started = clock()

    def reused(self, count: int) -> None:
        """``count`` submissions are taken from their records unchanged; in a log, a line says how many."""
        with self._lock:
            self.submissions_done += count
            if self.active:
                self._show(force=True)
            elif count:
                self.stream.write(f"unchanged since the last run: {count}/{self.submissions} submissions\n")
                self.stream.flush()

    def submission_graded(self, name: str, total: str) -> None:
        """One more submission graded, ``total`` its points; in a log, the line that says so."""
        with self._lock:
            self.submissions_done += 1
            if self.active:
                self._show(force=True)
                return
            elapsed = self._clock() - self._started
            left = ""
            if 0 < self.cases_done < self.cases:
                left = f", about {duration_text(elapsed / self.cases_done * (self.cases - self.cases_done))} left"
            done = f"{self.submissions_done}/{self.submissions} submissions, {duration_text(elapsed)} so far{left}"
            self.stream.write(f"graded {shown(name)}: {total} ({done})\n")
            self.stream.flush()

    def update(self, cases: int = 0, submissions: int = 0) -> None:
        with self._lock:
            self.cases_done += cases
            self.submissions_done += submissions
            self._show(force=True)

    def scans(self, name: str) -> ScanProgress:
        """What a run named ``name`` tells of its scans (it shows on the line until ``finished``)."""

        def tell(done: int, total: int) -> None:
            with self._lock:
                self.running[name] = (done, total)
                self._show(force=done == 0)

        return tell

    def finished(self, name: str) -> None:
        with self._lock:
            self.running.pop(name, None)

    def _show(self, force: bool) -> None:
        if not self.active:
            return
        now = time.monotonic()
        if not force and now - self._shown_at < self.interval_s:
            return
        self._shown_at = now
        text = f"graded {self.cases_done}/{self.cases} runs, {self.submissions_done}/{self.submissions} submissions"
        running = ", ".join(f"{name} scan {done}/{total}" for name, (done, total) in self.running.items())
        if running:
            text += f"; {running}"
        width = shutil.get_terminal_size((80, 24)).columns
        # \r back to the line's start, then the text and an erase to the end of the line.
        self.stream.write(f"\r{text[: max(10, width - 1)]}\x1b[K")
        self.stream.flush()

    def clear(self) -> None:
        if self.active:
            self.stream.write("\r\x1b[K")
            self.stream.flush()


def _finish(submission: Submission, key: str, cases: Sequence[CaseResult]) -> SubmissionResult:
    isolation = next((case.isolation for case in cases if case.isolation), {})
    return SubmissionResult.of_cases(submission.name, str(submission.path), key, cases, dict(isolation or {}))


def _total_text(result: SubmissionResult) -> str:
    return f"{result.total}/{result.max}" if result.cases else "no E/C case"


def _store(out: Path | None, result: SubmissionResult) -> None:
    if out is not None:
        text = json.dumps(record(result), indent=2) + "\n"
        write_text_atomically(out / f"{file_name_for(result.submission)}.json", text)


def _run_name(submissions: Sequence[Submission], cases: Sequence[GradingCase], index: int, number: int) -> str:
    case = cases[number].name
    return case if len(submissions) == 1 else f"{submissions[index].name}/{case}"


def _scan_progress(
    progress: Progress,
    submissions: Sequence[Submission],
    cases: Sequence[GradingCase],
    index: int,
    number: int,
    settings: GradeSettings,
) -> ScanProgress | None:
    """The progress of a run's scans, shown for a public case (a hidden one keeps its number of scans to itself)."""
    if not progress.active or (cases[number].hidden and not settings.reveal_hidden):
        return None
    return progress.scans(_run_name(submissions, cases, index, number))


def grade_class(
    submissions: Sequence[Submission],
    cases: Sequence[GradingCase],
    settings: GradeSettings,
    jobs: int,
    out: Path | None = None,
    progress: Progress | None = None,
    hidden_alone: bool = False,
    budget_s: float | None = None,
) -> list[SubmissionResult]:
    """Grade every submission on every case; results in the order of ``submissions``.

    A submission's hidden runs start once its visible runs have ended; with
    ``hidden_alone`` each hidden run runs with nothing else running
    (``mapkit.grader.judge.run_phases``). With ``budget_s`` (Gradescope's
    timeout for all of it), the runs still going when it has passed are
    stopped, and every case not finished by then is out of time: a case
    whose run was stopped says where its code was (the scan it was on)
    and how long it ran, one never started says so.
    """
    deadline = None if budget_s is None else time.monotonic() + budget_s
    keys = [rerun_key(submission, cases, settings) for submission in submissions]
    results: dict[int, SubmissionResult] = {}
    # A record holds the E/C cases, then the noisy ones, each in the order graded.
    names = [case.name for case in sorted(cases, key=lambda case: case.noise is not None)]
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        for index, submission in enumerate(submissions):
            earlier = read_record(out / f"{file_name_for(submission.name)}.json")
            recorded = [case.name for case in earlier.all_cases] if earlier is not None else None
            if earlier is not None and earlier.key == keys[index] and recorded == names:
                results[index] = earlier
    todo = [index for index in range(len(submissions)) if index not in results]
    progress = progress if progress is not None else Progress(len(todo) * len(cases), len(submissions))
    progress.reused(len(results))
    graded: dict[int, list[CaseResult | None]] = {index: [None] * len(cases) for index in todo}
    cancel = threading.Event()
    runs = sum(len(cases) for index in todo if submissions[index].files is not None)
    tasks = [RunTask(index, number, cases[number].hidden) for index in todo for number in range(len(cases))]
    with ChildPool(runs, ahead=max(1, jobs), mode=settings.sandbox_mode()) as children:

        def work(task: RunTask) -> CaseResult | None:
            if cancel.is_set():
                return None  # not run: the batch is over (its budget, or an interrupt that keeps no result)
            index, number = task.submission, task.case
            progress_of_scans = _scan_progress(progress, submissions, cases, index, number, settings)
            return grade_case(submissions[index], cases[number], settings, cancel, progress_of_scans, children)

        with PhasedRuns(tasks, jobs, work, hidden_alone) as phased:
            try:
                for position, result in phased.results(deadline):
                    index, number = tasks[position].submission, tasks[position].case
                    graded[index][number] = result
                    progress.finished(_run_name(submissions, cases, index, number))
                    progress.update(cases=1)
                    if all(result is not None for result in graded[index]):
                        done = [result for result in graded[index] if result is not None]
                        results[index] = _finish(submissions[index], keys[index], done)
                        _store(out, results[index])
                        progress.submission_graded(submissions[index].name, _total_text(results[index]))
            except BaseException:
                # The runs going on are stopped, and none starts: then the threads can be waited for.
                cancel.set()
                phased.stop()
                raise
            finally:
                progress.clear()
            # Every run has ended, or the budget is over: the runs still going are stopped, and none starts.
            cancel.set()
            phased.stop()
    # The runs stopped when the budget ran out, by (submission, case).
    late = {(tasks[position].submission, tasks[position].case): result for position, result in phased.late_results()}
    for index in todo:
        if index not in results:  # only when the budget ran out
            done = [
                result
                if result is not None
                else _over_budget(cases[number], budget_s or 0.0, late.get((index, number)))
                for number, result in enumerate(graded[index])
            ]
            results[index] = _finish(submissions[index], keys[index], done)
            _store(out, results[index])
    return [results[index] for index in range(len(submissions))]


def out_of_time(case: GradingCase, budget_s: float) -> CaseResult:
    """The result of a case (at its level) whose run had not started when the time budget ran out."""
    message = (
        f"not run: the autograder's {budget_s:g} s for all cases ran out before its turn, "
        "the cases before it took that long: make update_map faster"
    )
    return unscored_result(case, Verdict.TLE, message)


def _over_budget(case: GradingCase, budget_s: float, stopped: CaseResult | None) -> CaseResult:
    """A case not finished when the budget ran out: never started, or ``stopped`` while it ran, saying where."""
    if stopped is None:
        return out_of_time(case, budget_s)
    if not stopped.message.startswith(STOPPED_RUNNING):
        return stopped  # it ended by itself as the budget ran out, or it is hidden: its message is its own
    message = (
        f"{stopped.message} when the autograder's {budget_s:g} s for all cases ran out, after {stopped.wall_s:.1f} s "
        "of this case: make update_map faster"
    )
    return stopped._replace(message=message)

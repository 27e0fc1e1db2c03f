"""mapkit.grader.judge.run_phases and its users: a submission's hidden runs never overlap its visible ones.

The property is checked on the intervals the runs were recorded in (a
shared counter of starts and ends, never the clock): for every hidden run
and every visible run of the same submission, one ended before the other
started. With --hidden-alone no run's interval overlaps a hidden run's.
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import NamedTuple

import pytest
from grader_cases import TEST_LIMITS, write_suite

from conftest import REFERENCE
from mapkit.grader import batch
from mapkit.grader.batch import grade_class
from mapkit.grader.judge.grading import GradeSettings
from mapkit.grader.judge.run_phases import PhasedRuns, RunTask
from mapkit.grader.judge.submissions import find_submissions
from mapkit.grader.judge.suite import find_case_paths, load_cases
from mapkit.grader.sandbox.jail import SandboxMode


class Interval(NamedTuple):
    submission: str
    case: str
    hidden: bool
    start: int
    end: int


class Recorder:
    """Starts and ends of runs on one counter: an order of events, whatever the machine's speed."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._counter = itertools.count()
        self.intervals: list[Interval] = []
        self.most_at_once = 0
        self._running = 0

    def around(self, submission: str, case: str, hidden: bool, work: Callable[[], object]) -> object:
        with self._lock:
            start = next(self._counter)
            self._running += 1
            self.most_at_once = max(self.most_at_once, self._running)
        try:
            return work()
        finally:
            with self._lock:
                self._running -= 1
                self.intervals.append(Interval(submission, case, hidden, start, next(self._counter)))


def overlaps(first: Interval, second: Interval) -> bool:
    return first.start < second.end and second.start < first.end


def hidden_overlapping_visible(intervals: list[Interval]) -> list[tuple[Interval, Interval]]:
    """Pairs (hidden run, visible run) of one submission whose intervals overlap."""
    return [
        (hidden, visible)
        for hidden in intervals
        for visible in intervals
        if hidden.hidden and not visible.hidden and hidden.submission == visible.submission
        if overlaps(hidden, visible)
    ]


def test_phases_hold_for_many_submissions_of_mixed_cases() -> None:
    recorder = Recorder()
    tasks = [RunTask(s, c, c % 3 == 1) for s in range(6) for c in range(5)]
    gate = threading.Barrier(2, timeout=30)  # two runs at once at least once: the pool really runs in parallel

    def work(task: RunTask) -> int:
        def body() -> int:
            if task == tasks[0] or task == tasks[2]:
                gate.wait()
            return task.case

        return recorder.around(str(task.submission), str(task.case), task.hidden, body)  # type: ignore[return-value]

    with PhasedRuns(tasks, 3, work) as runs:
        ended = dict(runs.results())
    assert sorted(ended) == list(range(len(tasks)))
    assert recorder.most_at_once >= 2
    assert hidden_overlapping_visible(recorder.intervals) == []


def test_hidden_alone_runs_each_hidden_run_with_nothing_else() -> None:
    recorder = Recorder()
    tasks = [RunTask(s, c, c == 0) for s in range(4) for c in range(3)]

    def work(task: RunTask) -> int:
        return recorder.around(str(task.submission), str(task.case), task.hidden, lambda: task.case)  # type: ignore[return-value]

    with PhasedRuns(tasks, 2, work, hidden_alone=True) as runs:
        assert len(dict(runs.results())) == len(tasks)
    hidden = [interval for interval in recorder.intervals if interval.hidden]
    assert len(hidden) == 4
    for one in hidden:
        assert [other for other in recorder.intervals if other != one and overlaps(one, other)] == []


def test_an_error_in_a_run_reaches_the_caller_and_nothing_more_starts() -> None:
    started: list[int] = []

    def work(task: RunTask) -> int:
        started.append(task.case)
        if task.case == 0:
            raise OSError("broken")
        return task.case

    with (
        pytest.raises(OSError, match="broken"),
        PhasedRuns([RunTask(0, 0, False), RunTask(0, 1, True)], 1, work) as runs,
    ):
        list(runs.results())
    assert started == [0]


@pytest.fixture
def two_class(tmp_path: Path) -> Iterator[Path]:
    folder = tmp_path / "class"
    for name in ("alice", "bob"):
        (folder / name).mkdir(parents=True)
        (folder / name / "mapping.py").write_bytes(REFERENCE.read_bytes())
    yield folder


@pytest.mark.slow
@pytest.mark.parametrize("hidden_alone", [False, True])
def test_a_class_at_two_jobs_never_runs_a_hidden_case_beside_a_visible_one_of_the_same_submission(
    tmp_path: Path, two_class: Path, monkeypatch: pytest.MonkeyPatch, hidden_alone: bool
) -> None:
    cases = load_cases(find_case_paths(None, "all", write_suite(tmp_path / "testcases", public=2, hidden=2)))
    recorder = Recorder()
    real = batch.grade_case

    def recorded(submission, case, *rest, **named):  # type: ignore[no-untyped-def]
        return recorder.around(submission.name, case.name, case.hidden, lambda: real(submission, case, *rest, **named))

    monkeypatch.setattr(batch, "grade_case", recorded)
    submissions = find_submissions([two_class])
    settings = GradeSettings(TEST_LIMITS, False, SandboxMode.UNSANDBOXED, unsandboxed_hidden=True)
    graded = grade_class(submissions, cases, settings, 2, hidden_alone=hidden_alone)
    assert [result.total for result in graded] == [44, 44]
    assert len(recorder.intervals) == 8
    assert hidden_overlapping_visible(recorder.intervals) == []
    if hidden_alone:
        for one in (interval for interval in recorder.intervals if interval.hidden):
            assert [other for other in recorder.intervals if other != one and overlaps(one, other)] == []

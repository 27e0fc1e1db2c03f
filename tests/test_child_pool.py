"""Children started ahead of their runs: how many, and that none is left behind."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from grader_cases import REFERENCE, TEST_LIMITS, small_records, write_case

from mapkit.core.verdict import Verdict
from mapkit.grader.judge.grading import GradeSettings, grade_case
from mapkit.grader.judge.submissions import find_submissions
from mapkit.grader.judge.suite import load_cases
from mapkit.grader.sandbox import child_pool
from mapkit.grader.sandbox.child_pool import ChildPool
from mapkit.grader.sandbox.jail import SandboxMode
from mapkit.grader.sandbox.run import StartedChild, discard_child, start_child

MODE = GradeSettings().sandbox_mode()  # the mode grading uses here: the jail where bubblewrap runs


def test_pool_keeps_ahead_children_waiting_and_never_more_than_the_runs_left() -> None:
    taken: list[StartedChild] = []
    with ChildPool(runs=3, ahead=2, mode=MODE) as pool:
        assert pool.waiting == 2
        taken.append(pool.take())
        assert pool.waiting == 2  # the third run's child was started as the first was taken
        taken.append(pool.take())
        assert pool.waiting == 1
        taken.append(pool.take())
        assert pool.waiting == 0
        taken.append(pool.take())  # a run the pool was not told of still gets a child, started now
    for child in taken:
        assert child.process.poll() is None  # each waits for its settings
        discard_child(child)
        assert child.process.returncode is not None


def test_close_stops_the_children_no_run_took() -> None:
    pool = ChildPool(runs=5, ahead=2, mode=MODE)
    with pool:
        assert pool.waiting == 2
        before = set(_children_of_this_process())
    assert pool.waiting == 0
    left = before & set(_children_of_this_process())
    assert left == set(), f"children the pool started are still running: {left}"
    discard_child(pool.take())  # after close a take still works, and starts nothing more
    assert pool.waiting == 0


def test_a_child_that_cannot_be_started_ahead_costs_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(mode: SandboxMode) -> StartedChild:
        raise OSError(24, "Too many open files")

    monkeypatch.setattr(child_pool, "start_child", refuse)
    with ChildPool(runs=3, ahead=1, mode=MODE) as pool:
        assert pool.waiting == 0
        with pytest.raises(OSError, match="Too many open files"):
            pool.take()  # the run itself cannot start: that error is the run's
        monkeypatch.setattr(child_pool, "start_child", start_child)
        child = pool.take()
        assert pool.waiting == 1  # started ahead for the third run, once children can start again
    discard_child(child)


def _children_of_this_process() -> list[int]:
    """The live processes whose parent is this one (the children the pool started, among others)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except (OSError, IndexError):
                continue
            if int(fields[1]) == os.getpid() and fields[0] not in ("Z", "X"):
                found.append(int(entry.name))
    return found


def test_pool_of_no_runs_starts_nothing() -> None:
    with ChildPool(runs=0, ahead=4, mode=MODE) as pool:
        assert pool.waiting == 0


def test_run_on_a_child_started_ahead_is_graded_as_on_a_fresh_one(tmp_path: Path) -> None:
    [case] = load_cases([write_case(tmp_path / "case", small_records(3))])
    [submission] = find_submissions([REFERENCE])
    settings = GradeSettings(TEST_LIMITS, True)
    with ChildPool(runs=1, ahead=1, mode=MODE) as pool:
        ahead = grade_case(submission, case, settings, children=pool)
    fresh = grade_case(submission, case, settings)
    assert ahead.verdict is fresh.verdict is Verdict.AC
    assert (ahead.points, ahead.facts, ahead.message) == (fresh.points, fresh.facts, fresh.message)

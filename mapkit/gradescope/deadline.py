"""Grade one submission on every case in parallel, within a time budget for all of them.

Gradescope stops ``run_autograder`` at the assignment's timeout (ten
minutes unless the staff change it), and then shows no result at all. The
grader's own limits are per case and add up to far more than that for a
submission that sleeps or loops in every case, so this stops every run
still going when ``budget_s`` has passed: those cases, and any not started,
score 0 as out of time, and results.json is still written in time.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence

from mapkit.core.verdict import Verdict
from mapkit.grader.batch import rerun_key
from mapkit.grader.judge.grading import GradeSettings, grade_case, unscored_result
from mapkit.grader.judge.results import AnyCaseResult, SubmissionResult
from mapkit.grader.judge.run_phases import PhasedRuns, RunTask
from mapkit.grader.submissions import Submission
from mapkit.grader.suite import GradingCase

__all__ = ["grade_within", "out_of_time"]


def out_of_time(case: GradingCase, budget_s: float) -> AnyCaseResult:
    """The result of a case (at its level) that had not finished when the time budget ran out."""
    message = (
        f"not finished when the autograder's {budget_s:g} s for all cases ran out; "
        "the earlier cases took too long: make update_map faster"
    )
    return unscored_result(case, Verdict.TLE, message)


def grade_within(
    submission: Submission, cases: Sequence[GradingCase], settings: GradeSettings, jobs: int, budget_s: float
) -> SubmissionResult:
    """Grade ``submission`` on ``cases`` with ``jobs`` runs at a time, stopping when ``budget_s`` is over."""
    cancel = threading.Event()
    tasks = [RunTask(0, number, case.hidden) for number, case in enumerate(cases)]
    ended: dict[int, AnyCaseResult] = {}
    deadline = time.monotonic() + budget_s

    def work(task: RunTask) -> AnyCaseResult:
        return grade_case(submission, cases[task.case], settings, cancel)

    # Public cases first, then the hidden ones in their own phase: a hidden run never overlaps a visible one.
    with PhasedRuns(tasks, jobs, work) as phased:
        try:
            for number, result in phased.results(deadline):
                ended[number] = result
        finally:
            cancel.set()
            phased.stop()
    results = []
    for number, case in enumerate(cases):
        # A run the budget stopped (it ended as "interrupted", after the deadline) or never started: what the
        # student should read is that it ran out of time.
        result = ended.get(number)
        results.append(result if result is not None else out_of_time(case, budget_s))
    isolation = next((result.isolation for result in results if result.isolation), None) or {}
    key = rerun_key(submission, cases, settings)
    return SubmissionResult.of_cases(submission.name, str(submission.path), key, results, dict(isolation))

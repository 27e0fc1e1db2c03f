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
from collections.abc import Sequence
from concurrent.futures import Future, ThreadPoolExecutor, wait

from grader.batch import rerun_key
from grader.grading import GradeSettings, grade_case, unscored_result
from grader.results import AnyCaseResult, SubmissionResult
from grader.submissions import Submission
from grader.suite import GradingCase
from grader.verdict import Verdict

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
    with ThreadPoolExecutor(max_workers=max(1, jobs), thread_name_prefix="gradescope") as pool:
        futures: list[Future[AnyCaseResult]] = [
            pool.submit(grade_case, submission, case, settings, cancel) for case in cases
        ]
        in_time, _ = wait(futures, timeout=budget_s)
        if len(in_time) < len(futures):
            cancel.set()
            for future in futures:
                future.cancel()
        wait(futures)
    results = []
    for case, future in zip(cases, futures, strict=True):
        result = None if future.cancelled() else future.result()
        # A run stopped by the budget ends as a judge error ("interrupted"):
        # what the student should read is that it ran out of time.
        if result is None or (future not in in_time and not result.verdict.ran_to_end):
            result = out_of_time(case, budget_s)
        results.append(result)
    isolation = next((result.isolation for result in results if result.isolation), None) or {}
    key = rerun_key(submission, cases, settings)
    return SubmissionResult.of_cases(submission.name, str(submission.path), key, results, dict(isolation))

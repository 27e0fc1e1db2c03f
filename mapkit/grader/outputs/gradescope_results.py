"""Gradescope's ``results.json`` for the mapping assignment: one test per case and level.

The shape (Gradescope's autograder specification)::

    {"score": <total>, "execution_time": 41, "output": "Total <total>/<max> points: grade E.",
     "visibility": "visible", "stdout_visibility": "hidden",
     "tests": [{"name": "square_room (E)", "number": "1.1", "score": <E_POINTS>, "max_score": <E_POINTS>,
                "status": "passed", "visibility": "visible", "output": "..."},
               {"name": "square_room (C)", "number": "1.2", "score": <C_POINTS>, "max_score": <C_POINTS>,
                "status": "passed", "visibility": "visible", "output": "..."}, ...]}

``<max>`` is ``config.POINTS_PER_CASE`` times the number of cases graded,
and the grade is ``config.grade_for``'s.

Each case gives two tests: its E level (``config.E_POINTS``, the occupied
cells) and its C level (``config.C_POINTS``: the map cell for cell, every
update, the inflated map). A hidden case's tests are ``after_published``:
students see them once the staff publish the grades, and even then only the
verdict and points, since the grader already removed the details. The
autograder's own output (``stdout``) is for the staff only.

A case of the noise level gives one test, ``<case> (noise)`` out of
``config.NOISE_POINTS_PER_CASE``, numbered after the E/C cases. Its
points are shown but not added to ``score``, which stays the E/C total the
grade is made of (Gradescope takes a given ``score`` over the sum of the
tests); ``extra_data`` holds the level's own total.

When a submission cannot be graded (no ``mapping.py``, a syntax error) or
the grader itself breaks, ``failure_results`` gives score 0 and one visible
test that says why.
"""

from __future__ import annotations

from typing import Any, Literal, NamedTuple

from mapkit.core.verdict import Verdict
from mapkit.grader import config
from mapkit.grader.judge.results import CaseResult, CheckName, NoiseCaseResult, SubmissionResult
from mapkit.grader.levels.noise_score import points_text

__all__ = [
    "FAILURE_TEST_NAME",
    "FailureKind",
    "GradescopeTest",
    "Visibility",
    "case_tests",
    "failure_results",
    "noise_test",
    "submission_results",
    "visible_execution_time",
]

Visibility = Literal["visible", "hidden", "after_due_date", "after_published"]
FailureKind = Literal["submission", "grader"]
FAILURE_TEST_NAME = "Autograder"

_C_CHECK_LABELS = {
    CheckName.MAP: "the final map, cell for cell",
    CheckName.UPDATES: "every scan's OccupancyGridUpdate",
    CheckName.INFLATED: "the inflated map",
}
_FAILURE_OUTPUT: dict[FailureKind, str] = {
    "submission": "Your submission could not be graded: fix what the test below says and submit again.",
    "grader": "The autograder could not grade this submission; the course staff will look into it and regrade it.",
}


class GradescopeTest(NamedTuple):
    """One entry of ``tests`` in results.json."""

    name: str
    number: str
    score: float
    max_score: int
    visibility: Visibility
    output: str

    def to_json(self) -> dict[str, Any]:
        entry: dict[str, Any] = self._asdict()
        entry["status"] = "passed" if self.score == self.max_score else "failed"
        return entry


def _run_line(case: CaseResult | NoiseCaseResult) -> str:
    return f"{case.verdict.value} ({case.verdict.meaning})"


def _e_output(case: CaseResult) -> str:
    if case.e:
        verdict = "passed: the occupied cells are those of the reference's E- or C-level map"
    else:
        verdict = "failed: no E points"
    parts = [f"E level {verdict}.", f"Run: {_run_line(case)}"]
    if not case.verdict.ran_to_end or not case.details:
        parts.append(case.message)  # why the run stopped, or all a hidden case may tell
    parts += case.detail_lines("E")
    if case.output.strip():
        parts.append("Output of your program:\n" + case.output)
    return "\n".join(part for part in parts if part).rstrip()


def _check_text(value: bool | None) -> str:
    return {True: "passed", False: "failed", None: "not evaluated"}[value]


def _c_output(case: CaseResult) -> str:
    verdict = "passed" if case.c else "failed: no C point"
    parts = [f"C level {verdict}.", f"Run: {_run_line(case)}"]
    if not case.verdict.ran_to_end:
        parts.append("The run did not reach the end (see the E test of this case), so nothing was checked.")
    elif all(check is None for check in case.checks):
        parts.append(case.message)  # a hidden case: the grader kept only the verdict
    else:
        checks = case.checks._asdict()
        parts += [f"{label}: {_check_text(checks[name.value])}" for name, label in _C_CHECK_LABELS.items()]
        parts += case.detail_lines("C")
    return "\n".join(part for part in parts if part).rstrip()


def case_tests(case: CaseResult, number: int) -> tuple[GradescopeTest, GradescopeTest]:
    """The E and C tests of ``case``, the ``number``-th case.

    >>> from mapkit.grader.judge.scoring import Checks
    >>> e_only = (config.E_POINTS, 0, config.E_POINTS, config.POINTS_PER_CASE)  # e, c, points, max_points
    >>> case = CaseResult("room", True, Verdict.WA, *e_only, Checks(None, None, None), 1.0, 1.0, "hidden")
    >>> e, c = case_tests(case, 3)
    >>> (e.name, e.number, e.visibility), (c.name, c.number, c.score)
    (('room (E)', '3.1', 'after_published'), ('room (C)', '3.2', 0))
    >>> (e.score, e.max_score, c.max_score) == (config.E_POINTS, config.E_POINTS, config.C_POINTS)
    True
    """
    visibility: Visibility = "after_published" if case.hidden else "visible"
    return (
        GradescopeTest(f"{case.name} (E)", f"{number}.1", case.e, config.E_POINTS, visibility, _e_output(case)),
        GradescopeTest(f"{case.name} (C)", f"{number}.2", case.c, config.C_POINTS, visibility, _c_output(case)),
    )


def _noise_output(case: NoiseCaseResult) -> str:
    parts = [f"Noise level (an extension, not part of the total): {points_text(case.points)}/{case.max_points}."]
    parts += [f"Run: {_run_line(case)}", case.message, *case.details]
    if case.output.strip():
        parts.append("Output of your program:\n" + case.output)
    return "\n".join(part for part in parts if part).rstrip()


def noise_test(case: NoiseCaseResult, number: int) -> GradescopeTest:
    """The test of the noisy ``case``, the ``number``-th test of the noise level's group.

    >>> case = NoiseCaseResult("hall", False, Verdict.WA, 6.5, 10, True, None, True, 1.0, 1.0, "F1 0.8: 6.5/10")
    >>> test = noise_test(case, 9)
    >>> test.name, test.number, test.score, test.max_score, test.to_json()["status"]
    ('hall (noise)', '9.1', 6.5, 10, 'failed')
    """
    visibility: Visibility = "after_published" if case.hidden else "visible"
    return GradescopeTest(
        f"{case.name} (noise)", f"{number}.1", case.points, case.max_points, visibility, _noise_output(case)
    )


def _summary(result: SubmissionResult) -> str:
    lines = [f"Total {result.total}/{result.max} points: grade {result.grade}."]
    if result.noise:
        lines.append(
            f"Noise level (an extension, not part of the total): {points_text(result.noise_total)}/{result.noise_max}."
        )
    hidden = sum(case.hidden for case in result.cases)
    if hidden:
        lines.append(f"{hidden} of the {len(result.cases)} cases are hidden: they are shown when grades are published.")
    if any(case.verdict is Verdict.JE for case in result.all_cases):
        lines.append("The grader failed on some case (JE); the course staff will look into it and regrade.")
    if result.sandbox.get("mode"):
        lines.append(f"Sandbox: {result.sandbox['mode']}.")
    return "\n".join(lines)


def visible_execution_time(result: SubmissionResult, execution_time_s: float) -> float:
    """The grading's wall time as students may see it: with hidden cases, the visible runs' time alone.

    How long a hidden run took says something of the hidden case (its size, where a submission slowed
    down), so neither its time nor a total that holds it is shown; the staff's records keep both.

    >>> from mapkit.grader.judge.scoring import Checks
    >>> seen = CaseResult("room", False, Verdict.AC, 10, 1, 11, 11, Checks(True, True, True), 2.0, 3.0, "")
    >>> hidden = seen._replace(name="secret", hidden=True, wall_s=40.0)
    >>> visible_execution_time(SubmissionResult.of_cases("a", "a.py", "", [seen, hidden], {}), 45.0)
    3.0
    """
    runs = result.all_cases
    if not any(case.hidden for case in runs):
        return execution_time_s
    return sum(case.wall_s for case in runs if not case.hidden)


def submission_results(result: SubmissionResult, execution_time_s: float) -> dict[str, Any]:
    """results.json for a graded submission: the total, two tests per case, then one per noisy case.

    ``execution_time_s`` is the grading's wall time; students are shown ``visible_execution_time``.
    """
    tests = [test.to_json() for number, case in enumerate(result.cases, start=1) for test in case_tests(case, number)]
    first = len(result.cases) + 1
    tests += [noise_test(case, number).to_json() for number, case in enumerate(result.noise, start=first)]
    extra: dict[str, Any] = {"sandbox": result.sandbox}
    if result.noise:
        extra["noise"] = {"total": result.noise_total, "max": result.noise_max}
    return {
        "score": result.total,
        "execution_time": round(visible_execution_time(result, execution_time_s)),
        "output": _summary(result),
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": tests,
        "extra_data": extra,
    }


def failure_results(kind: FailureKind, message: str) -> dict[str, Any]:
    """results.json for a submission that could not be graded: score 0 and one visible test saying why.

    >>> document = failure_results("submission", "mapping.py, line 3: invalid syntax")
    >>> document["score"], document["tests"][0]["visibility"], document["tests"][0]["output"]
    (0, 'visible', 'mapping.py, line 3: invalid syntax')
    """
    test = GradescopeTest(FAILURE_TEST_NAME, "0", 0, 0, "visible", message)
    return {
        "score": 0,
        "output": _FAILURE_OUTPUT[kind],
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": [{**test.to_json(), "status": "failed"}],
    }

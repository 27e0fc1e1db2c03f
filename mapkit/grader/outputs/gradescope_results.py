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

Each case gives one test per scored part of its level
(``mapkit.grader.levels``): a case of the course's gives two, its E level
(``config.E_POINTS``, the occupied cells) and its C level
(``config.C_POINTS``: the map cell for cell, every update, the inflated
map). A hidden case's tests are ``after_published``:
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
from mapkit.grader.judge.results import CaseResult, SubmissionResult
from mapkit.grader.levels.level import points_text
from mapkit.grader.levels.registry import level_named

__all__ = [
    "FAILURE_TEST_NAME",
    "FailureKind",
    "GradescopeTest",
    "Visibility",
    "case_tests",
    "failure_results",
    "submission_results",
    "visible_execution_time",
]

Visibility = Literal["visible", "hidden", "after_due_date", "after_published"]
FailureKind = Literal["submission", "grader"]
FAILURE_TEST_NAME = "Autograder"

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


def case_tests(case: CaseResult, number: int) -> tuple[GradescopeTest, ...]:
    """The tests of ``case``, the ``number``-th case: one per scored part of its level (E and C, or noise).

    >>> from mapkit.grader import config
    >>> from mapkit.grader.judge.results import COURSE_LEVEL
    >>> from mapkit.grader.levels.course import NOT_RUN, CourseFacts
    >>> facts = CourseFacts(config.E_POINTS, 0, NOT_RUN)
    >>> case = CaseResult("room", True, COURSE_LEVEL, Verdict.WA, config.E_POINTS, 11, facts, 1.0, 1.0, "hidden")
    >>> e, c = case_tests(case, 3)
    >>> (e.name, e.number, e.visibility), (c.name, c.number, c.score)
    (('room (E)', '3.1', 'after_published'), ('room (C)', '3.2', 0))
    >>> (e.score, e.max_score, c.max_score) == (config.E_POINTS, config.E_POINTS, config.C_POINTS)
    True
    """
    visibility: Visibility = "after_published" if case.hidden else "visible"
    parts = enumerate(level_named(case.level).parts(case), start=1)
    return tuple(
        GradescopeTest(
            f"{case.name} ({part.label})", f"{number}.{index}", part.points, part.max_points, visibility, part.text
        )
        for index, part in parts
    )


def _summary(result: SubmissionResult) -> str:
    lines = [f"Total {result.total}/{result.max} points: grade {result.grade}."]
    for name in result.extension_levels:
        total = f"{points_text(result.level_total(name))}/{result.level_max(name)}"
        lines.append(f"{name.capitalize()} level (an extension, not part of the total): {total}.")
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

    >>> from mapkit.grader.judge.results import COURSE_LEVEL
    >>> from mapkit.grader.judge.scoring import Checks
    >>> from mapkit.grader.levels.course import CourseFacts
    >>> seen = CaseResult("room", False, COURSE_LEVEL, Verdict.AC, 11, 11, CourseFacts(10, 1, Checks(True, True, True)),
    ...                   2.0, 3.0, "")
    >>> hidden = seen._replace(name="secret", hidden=True, wall_s=40.0)
    >>> visible_execution_time(SubmissionResult.of_cases("a", "a.py", "", [seen, hidden], {}), 45.0)
    3.0
    """
    runs = result.all_cases
    if not any(case.hidden for case in runs):
        return execution_time_s
    return sum(case.wall_s for case in runs if not case.hidden)


def submission_results(result: SubmissionResult, execution_time_s: float) -> dict[str, Any]:
    """results.json for a graded submission: the total, the tests of every case in order (the course's first).

    ``execution_time_s`` is the grading's wall time; students are shown ``visible_execution_time``.
    """
    numbered = enumerate(result.all_cases, start=1)
    tests = [test.to_json() for number, case in numbered for test in case_tests(case, number)]
    extra: dict[str, Any] = {"sandbox": result.sandbox}
    for name in result.extension_levels:
        extra[name] = {"total": result.level_total(name), "max": result.level_max(name)}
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

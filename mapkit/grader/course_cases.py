"""How many hidden cases the course grades, where this copy of the grader has none of them.

The student kit ships the public cases only, yet the line under its table
says what the course grades ("public cases: 44/44; the course grades 8
cases, 4 of them hidden"). So the kit build (``mapkit.student_kit.build``) counts
the cases of each hidden suite (``config.HIDDEN_SUITES``) in ``testcases/``
and writes the counts, never a case's name, into
``testcases/course_cases.json``::

    {"about": "...", "hidden_cases": {"hidden": 4, "noise_hidden": 3}}

``hidden_case_count`` counts a suite's folder where it is there (the
repository, the Gradescope autograder) and reads the file where it is not
(the student kit). Without either the count is unknown (None), and the
total says only that it is no grade.

>>> counts = parse_course_cases(course_cases_text({"hidden": 5, "noise_hidden": 0}), "course_cases.json")
>>> counts
{'hidden': 5, 'noise_hidden': 0}
>>> try:
...     parse_course_cases('{"hidden_cases": {"hidden": "four"}}', "course_cases.json")
... except CourseCasesError as error:
...     print(error)
course_cases.json: field hidden_cases.hidden must be a whole number >= 0, not 'four'
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

from mapkit.core.case import case_folders
from mapkit.core.json_fields import json_object, whole_number
from mapkit.grader.errors import GraderError

__all__ = [
    "COURSE_CASES_NAME",
    "HIDDEN_CASES_FIELD",
    "CourseCasesError",
    "course_cases_text",
    "hidden_case_count",
    "parse_course_cases",
]

COURSE_CASES_NAME = "course_cases.json"  # in testcases/, beside the suites' folders
HIDDEN_CASES_FIELD = "hidden_cases"
_ABOUT = (
    "How many cases each hidden suite of the course holds; this copy has none of them. "
    "Written by python -m mapkit.student_kit.build from the course's testcases/."
)


class CourseCasesError(GraderError, ValueError):
    """``course_cases.json`` cannot be read; the message names the file and the field."""


def course_cases_text(hidden_cases: Mapping[str, int]) -> str:
    """The file's text for ``hidden_cases`` (suite folder name: how many cases it holds)."""
    counts = {suite: int(count) for suite, count in sorted(hidden_cases.items())}
    document = {"about": _ABOUT, HIDDEN_CASES_FIELD: counts}
    return json.dumps(document, indent=2) + "\n"


def parse_course_cases(text: str, source: str) -> dict[str, int]:
    """The hidden suites' case counts in ``text``, the content of the file ``source``."""
    document = json_object(text, source, CourseCasesError)
    if HIDDEN_CASES_FIELD not in document:
        raise CourseCasesError(f"{source}: field {HIDDEN_CASES_FIELD} is missing; rebuild the kit")
    counts = document[HIDDEN_CASES_FIELD]
    if not isinstance(counts, dict):
        raise CourseCasesError(
            f"{source}: field {HIDDEN_CASES_FIELD} must be an object of suite: count, not {counts!r}"
        )
    return {
        suite: whole_number(count, f"{source}: field {HIDDEN_CASES_FIELD}.{suite}", CourseCasesError)
        for suite, count in counts.items()
    }


def hidden_case_count(testcases: Path, suite: str) -> int | None:
    """How many cases the hidden ``suite`` of ``testcases`` holds: its folder's, else ``course_cases.json``'s.

    None when neither is there. Raises ``CourseCasesError`` for a file that
    cannot be read or lacks ``suite``.
    """
    folder = testcases / suite
    if folder.is_dir():
        return len(case_folders(folder))
    path = testcases / COURSE_CASES_NAME
    if not path.is_file():
        return None
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise CourseCasesError(f"{path}: cannot be read ({error})") from None
    counts = parse_course_cases(text, str(path))
    if suite not in counts:
        raise CourseCasesError(f"{path}: field {HIDDEN_CASES_FIELD}.{suite} is missing; rebuild the kit")
    return counts[suite]

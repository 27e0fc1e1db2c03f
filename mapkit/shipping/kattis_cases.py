"""The ``.in`` and ``.ans`` files of one graded case (or its first scans), checked against its expected outputs.

The input is the case's map parameters and its course log
(``mapkit.kattis.case_input``); the answer is the report the vectorized reference
(``mapkit/reference/vectorized_mapping.py``) writes on it through the judge's own ``main.py``
code. Before a case goes into a package, ``case_files`` checks that the
answer says what the case's ``expected/`` files say (the C-level map, the
E-level occupied cells, the inflated map and every scan's touched bounds)
and that the output validator gives the answer itself every point, so the
expected files stay the one source of truth.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import NamedTuple

import numpy as np

from mapkit.core.case import LOG_NAME
from mapkit.core.cells import OCCUPIED, UNKNOWN
from mapkit.core.expected import Expected
from mapkit.grader import config
from mapkit.grader.judge.suite import GradingCase, outputs_ready
from mapkit.kattis.case_input import CaseInputError, format_case_input, parse_case_input
from mapkit.kattis.judging import AnswerMaps, expected_from_answer
from mapkit.kattis.main import report_run
from mapkit.kattis.output_validator import validate
from mapkit.kattis.report_text import ReportError
from mapkit.reference.catalogue import BASE
from mapkit.reference.outputs import compute_expected
from mapkit.shipping.errors import BuildError
from mapping_assignment.submission import SubmissionError

__all__ = ["ACCEPTED_SOLUTION", "CaseFiles", "CaseFilesError", "case_files"]

# The judges' accepted submission, and what writes the answers: the reference's vectorized course-API solution.
ACCEPTED_SOLUTION = BASE


class CaseFilesError(BuildError):
    """A case cannot go into the package; the message names the case and what to do."""


class CaseFiles(NamedTuple):
    name: str
    description: str
    input_text: str  # the .in file
    answer_text: str  # the .ans file


def _differences(answer: AnswerMaps, expected: Expected) -> list[str]:
    problems = []
    if not np.isin(expected.e_map, [UNKNOWN, OCCUPIED]).all():
        problems.append("its E-level map holds cells other than unknown and occupied, which the answer cannot record")
    pairs = (
        ("C-level map", answer.c_map, expected.c_map),
        ("E-level occupied cells", answer.e_map == OCCUPIED, expected.e_map == OCCUPIED),
        ("inflated map", answer.inflated, expected.inflated),
    )
    for what, got, want in pairs:
        if got.shape != want.shape or not np.array_equal(got, want):
            problems.append(f"the answer's {what} differs from expected/")
    if answer.touched_bounds != list(expected.touched_bounds):
        scan = next(
            (i for i, (a, b) in enumerate(zip(answer.touched_bounds, expected.touched_bounds, strict=False)) if a != b),
            min(len(answer.touched_bounds), len(expected.touched_bounds)),
        )
        problems.append(f"the answer's update rectangles differ from expected/touched_bounds.json from scan {scan}")
    return problems


def _excerpt(case: GradingCase, scans: int) -> tuple[GradingCase, str]:
    """The first ``scans`` scans of ``case``, with the reference's outputs computed for them, and their log text."""
    lines = (case.case.path / LOG_NAME).read_text(encoding="utf-8").splitlines(keepends=True)[:scans]
    records = case.case.records[:scans]
    description = f"the first {len(records)} scans of {case.name}: {case.case.description}"
    short = case.case._replace(name=f"{case.name}_start", records=records, description=description)
    return case._replace(name=short.name, case=short, outputs=outputs_ready(compute_expected(short))), "".join(lines)


def case_files(case: GradingCase, scans: int | None = None, solution: Path = ACCEPTED_SOLUTION) -> CaseFiles:
    """The checked input and answer files of ``case``; ``CaseFilesError`` saying what disagrees.

    With ``scans``, of its first ``scans`` scans only (a sample short enough to
    print in the statement), named ``<case>_start``, checked against the
    reference's outputs computed for them (``mapkit.reference.outputs.compute_expected``).
    """
    where = f"case {case.name} ({case.case.path})"
    if scans is None:
        log_text = (case.case.path / LOG_NAME).read_text(encoding="utf-8")
    else:
        case, log_text = _excerpt(case, scans)
    try:
        input_text = format_case_input(case.case.params, log_text)
        parse_case_input(input_text, source=f"{case.name}.in", strict=True)
    except CaseInputError as error:
        raise CaseFilesError(f"{where}: {error}; regenerate it with make testcases") from None
    stream = io.StringIO()
    try:
        report_run(case.case, solution, stream)
    except SubmissionError as error:
        raise CaseFilesError(f"{where}: {solution.name} failed in {error.phase}:\n{error.details}") from None
    answer_text = stream.getvalue()
    try:
        answer = expected_from_answer(answer_text.encode("ascii"))
        points, message = validate(answer_text.encode("ascii"), answer_text.encode("ascii"))
    except ReportError as error:
        raise CaseFilesError(f"{where}: the answer is not a reference's report: {error}") from None
    problems = _differences(answer, case.expected)
    if points != config.POINTS_PER_CASE:
        problems.append(
            f"the output validator gives the answer {points} points, not {config.POINTS_PER_CASE}: {message}"
        )
    if problems:
        raise CaseFilesError(
            f"{where}: {'; '.join(problems)}. Regenerate the case (make testcases) or check {solution.name}"
        )
    return CaseFiles(case.name, case.case.description, input_text, answer_text)

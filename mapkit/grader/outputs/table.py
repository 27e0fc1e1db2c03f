"""The terminal table of a submission: its cases, its total, and what failed in each case that is not AC.

The total says what it is worth (``CaseSelection``): a grade only for the
course's cases, public and hidden; for the public cases alone, or cases
named one by one, how many cases the course grades and no grade. What a
case printed is shown as the grader summarised it (``CaseResult.output``).
"""

from __future__ import annotations

from typing import Literal, NamedTuple

from mapkit.core.safe_text import shown
from mapkit.grader import config
from mapkit.grader.judge.results import COURSE_LEVEL, CaseResult, SubmissionResult
from mapkit.grader.levels.level import points_text
from mapkit.grader.levels.registry import level_named

__all__ = ["COURSE_CASES", "CaseSelection", "format_submission", "format_summary_line", "sandbox_text"]


class CaseSelection(NamedTuple):
    """Which cases a run graded, so that its total says what it is worth.

    ``course``: the course's cases, public and hidden (a grade); ``public``
    or ``hidden``: one suite of them; ``given``: the cases named on the
    command line. ``course_cases`` and ``hidden_cases`` are what the course
    grades, for the others' line; None where this copy cannot tell (no
    hidden cases and no ``testcases/course_cases.json``).

    >>> CaseSelection("public", 6, 3).total_line("33/33")
    'public cases: 33/33; the course grades 6 cases, 3 of them hidden'
    >>> CaseSelection("public", None, None).total_line("33/33")
    "public cases: 33/33; no grade without the course's hidden cases"
    """

    kind: Literal["course", "public", "hidden", "given"]
    course_cases: int | None = 0
    hidden_cases: int | None = 0

    @property
    def graded(self) -> bool:
        """Whether the total is a grade."""
        return self.kind == "course"

    @property
    def label(self) -> str:
        return {"course": "total", "public": "public cases", "hidden": "hidden cases"}.get(self.kind, "cases given")

    def total_line(self, points: str) -> str:
        """The line that says what a total of ``points`` is (every kind but ``course``, whose line is its grade)."""
        if self.course_cases is None or self.hidden_cases is None:
            # How many cases the course grades is not known here, so the line says only why it is no grade.
            reasons = {
                "public": "no grade without the course's hidden cases",
                "given": "no grade from a part of the cases",
            }
            return f"{self.label}: {points}; {reasons.get(self.kind, 'no grade')}"
        cases = "1 case" if self.course_cases == 1 else f"{self.course_cases} cases"
        course = f"the course grades {cases}, {self.hidden_cases} of them hidden"
        if self.kind == "given":
            return f"{self.label}: {points}; no grade from a part of the cases ({course})"
        return f"{self.label}: {points}; {course}"


COURSE_CASES = CaseSelection("course")


def sandbox_text(isolation: dict[str, object]) -> str:
    """The table's footer line: which sandbox mode ran, and what held."""
    if not isolation:
        return "sandbox: no run started"
    if "mode" not in isolation:
        return "sandbox: " + "; ".join(f"{key} {value}" for key, value in isolation.items())
    parts = [f"{isolation.get('mode')}"]
    for key in ("user", "namespaces", "files", "memory"):
        if key in isolation:
            parts.append(f"{key} {isolation[key]}")
    if isolation.get("limits", "all set") != "all set":
        parts.append(f"resource limits {isolation.get('limits')}")
    return "sandbox: " + "; ".join(parts)


def _output_lines(output: str) -> list[str]:
    """The output as the table shows it; a record of an older grader may hold more lines, which are counted."""
    lines = output.splitlines()
    limit = config.OUTPUT_LINES_SHOWN + 1  # a summary's header and its lines, or all of a short output
    if len(lines) > limit:
        lines = [
            f"... {len(lines) - config.OUTPUT_TAIL_LINES} earlier lines not shown",
            *lines[-config.OUTPUT_TAIL_LINES :],
        ]
    return lines


def _case_notes(case: CaseResult) -> list[str]:
    """What a case that did not get every point says: its verdict, message, details and output."""
    lines = [f"{case.name}: {case.verdict.value} ({case.verdict.meaning})"]
    lines.extend(f"  {text}" for text in case.message.splitlines() if text.strip())
    lines.extend(f"  {text}" for text in case.detail_lines())
    if case.output.strip():
        lines.append("  output:")
        lines.extend(f"    | {text}" for text in _output_lines(case.output))
    return lines


def _extension_lines(result: SubmissionResult, width: int) -> list[str]:
    """Each other level's rows under the table, under its title, with its own total line."""
    lines = []
    for name in result.extension_levels:
        level, cases = level_named(name), result.level_cases(name)
        level_width = max([width, *(len(case.name) for case in cases)])
        lines += [f"  {level.title}", level.table_heading(level_width)]
        lines += [level.table_row(case, level_width) for case in cases]
        total = f"{points_text(result.level_total(name))}/{result.level_max(name)}"
        lines.append(level.table_total(f"{name} total", total, level_width))
    return lines


def format_submission(
    result: SubmissionResult, verbose_sandbox: bool = True, selection: CaseSelection = COURSE_CASES
) -> str:
    """The terminal table of a submission, its total (and grade, for the course's cases), each other level's own
    rows, then what failed (and what a level shows even at full points, as the noise level its F1)."""
    course = level_named(COURSE_LEVEL)
    width = max([20, *(len(case.name) for case in result.cases)])
    heading = f"{shown(result.submission)}: {shown(result.path)}"  # the student's names, escaped
    lines = [heading + (" (unchanged since the last run)" if result.reused else "")]
    if result.cases:
        lines.append(course.table_heading(width))
        lines.extend(course.table_row(case, width) for case in result.cases)
        total = f"{result.total}/{result.max}"
        grade = f"   grade {result.grade}" if selection.graded else ""
        lines.append(course.table_total(selection.label, total, width) + grade)
        if not selection.graded:
            lines.append(selection.total_line(total))
    lines.extend(_extension_lines(result, width))
    for case in result.all_cases:
        if level_named(case.level).shows_notes(case):
            lines.extend(_case_notes(case))
    if verbose_sandbox:
        lines.append(sandbox_text(result.sandbox))
    return "\n".join(lines)


def format_summary_line(result: SubmissionResult, selection: CaseSelection = COURSE_CASES) -> str:
    """One line per student, for a class: the course's total and verdicts, then each other level's."""
    verdicts = " ".join(case.verdict.value for case in result.cases)
    note = " (unchanged)" if result.reused else ""
    grade = f"grade {result.grade}" if selection.graded else selection.label
    others = "".join(
        f"  {name} {points_text(result.level_total(name))}/{result.level_max(name)} "
        + " ".join(case.verdict.value for case in result.level_cases(name))
        for name in result.extension_levels
    )
    return f"{shown(result.submission):<24} {result.total:>4}/{result.max:<4} {grade}  {verdicts}{others}{note}"

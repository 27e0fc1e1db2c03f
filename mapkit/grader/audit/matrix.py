"""Grade every mistake of the catalogue on every case, exactly as grading does: the audit's matrix.

Each entry's submission is written to a folder of its own and the whole
catalogue is graded as one class (``mapkit.grader.batch.grade_class``): the same
sandbox, limits and scoring a student's submission gets, hidden cases
included (the catalogue is the staff's own code, so hidden cases run even
where no sandbox can). The control row, the base solution unchanged, must
score every point on every case, or the matrix says nothing.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Literal, NamedTuple

from mapkit.grader import config
from mapkit.grader.audit.catalogue import CONTROL, Entry, Level
from mapkit.grader.audit.errors import AuditError
from mapkit.grader.batch import grade_class, secret_paths_for
from mapkit.grader.judge.grading import GradeSettings
from mapkit.grader.judge.results import CaseResult, SubmissionResult
from mapkit.grader.judge.submissions import find_submissions
from mapkit.grader.judge.suite import ComputeExpected, SuiteError, find_case_paths, load_cases, suite_folders
from mapkit.grader.levels.course import course_facts
from mapkit.grader.sandbox.jail import SandboxMode, choose_mode, requested_mode
from mapkit.grader.sandbox.limits import Limits
from mapkit.grader.sandbox.run import PACKAGE_ROOT, refuse_readable_secrets

__all__ = ["CaseColumn", "Loss", "Matrix", "Outcome", "Row", "audit_case_paths", "run_matrix"]

# What a run cost: nothing, the C point alone, or the E points (and with them the C point).
Loss = Literal["", "C", "E"]


class CaseColumn(NamedTuple):
    name: str
    suite: str  # the folder the case is in (public, hidden, ...)
    hidden: bool


class Outcome(NamedTuple):
    """What one entry scored on one case."""

    verdict: str
    points: int
    max_points: int
    loss: Loss
    cpu_s: float
    message: str  # the result's first line

    @property
    def lost(self) -> int:
        return self.max_points - self.points


class Row(NamedTuple):
    name: str
    description: str
    step: str
    costs: Level | None  # None for the control
    outcomes: tuple[Outcome, ...]  # one per case, in the matrix's order

    def caught_by(self, cases: Sequence[CaseColumn]) -> tuple[str, ...]:
        """The names of the cases on which this entry lost points."""
        return tuple(case.name for case, outcome in zip(cases, self.outcomes, strict=True) if outcome.lost)


class Matrix(NamedTuple):
    cases: tuple[CaseColumn, ...]
    control: Row  # the base solution itself
    rows: tuple[Row, ...]  # one per mistake, in the catalogue's order
    sandbox: str  # the mode the runs used
    seconds: float  # wall time of the grading


def _loss(result: CaseResult) -> Loss:
    facts = course_facts(result)
    if facts.e < config.E_POINTS:
        return "E"
    return "C" if facts.c < config.C_POINTS else ""


def _outcome(result: CaseResult) -> Outcome:
    first_line = result.message.strip().splitlines()[0] if result.message.strip() else ""
    return Outcome(
        result.verdict.value, int(result.points), result.max_points, _loss(result), round(result.cpu_s, 3), first_line
    )


def audit_case_paths(paths: Sequence[Path]) -> list[Path]:
    """The case directories ``paths`` name: a case, a suite folder of cases, or a ``testcases/`` of suites.

    A ``testcases/`` gives its course suites (public, then hidden); the noise
    level's cases are graded against a truth, not by the E/C rules the
    catalogue is about, and are not audited.
    """
    course_suites = suite_folders("all", noise=False)
    found: list[Path] = []
    for path in paths:
        try:
            if path.is_dir() and any((path / suite).is_dir() for suite in course_suites):
                found.extend(find_case_paths(None, "all", path, noise=False))
            else:
                found.extend(find_case_paths([path], "all", path.parent))
        except SuiteError as error:
            raise AuditError(
                f"{path}: neither a case directory (with case.txt), a folder of them, nor a testcases/ folder "
                f"of public/ and hidden/ ({error})"
            ) from None
    return found


def _settings(mode: SandboxMode, submissions_folder: Path, case_paths: Sequence[Path], limits: Limits) -> GradeSettings:
    secrets = secret_paths_for([], [], [submissions_folder, *case_paths])
    if mode is SandboxMode.DEDICATED_UID:
        refuse_readable_secrets(secrets)
    return GradeSettings(limits, True, mode, unsandboxed_hidden=True, replays=False)


def run_matrix(
    case_paths: Sequence[Path],
    entries: Sequence[Entry],
    jobs: int,
    sandbox: str | None = None,
    compute_expected: ComputeExpected | None = None,
    limits: Limits | None = None,
) -> Matrix:
    """Grade ``entries`` (the control first) on the cases at ``case_paths``; ``AuditError`` when it cannot.

    ``compute_expected`` (the reference's) gives a raw log its expected outputs; without it only case folders load.
    """
    if not entries or entries[0].name != CONTROL:
        raise AuditError("the audit's first entry must be the control, the base solution unchanged")
    try:
        cases = load_cases(case_paths, compute_expected)
    except SuiteError as error:
        raise AuditError(str(error)) from None
    noisy = [case.name for case in cases if case.noise is not None]
    if noisy:
        raise AuditError(f"{', '.join(noisy)}: cases of the noise level are not audited; leave them out")
    mode = choose_mode(sandbox or requested_mode(), PACKAGE_ROOT).mode  # type: ignore[arg-type]
    with tempfile.TemporaryDirectory(prefix="audit-") as scratch:
        folder = Path(scratch)
        for entry in entries:
            (folder / entry.name).mkdir()
            (folder / entry.name / "mapping.py").write_text(entry.text, encoding="utf-8")
        submissions = find_submissions([folder])
        settings = _settings(mode, folder, case_paths, limits if limits is not None else Limits())
        started = time.monotonic()
        results = grade_class(submissions, cases, settings, jobs)
        seconds = time.monotonic() - started
    by_name: dict[str, SubmissionResult] = {result.submission: result for result in results}
    columns = tuple(
        CaseColumn(case.name, case.case.path.parent.name if case.case.path.is_dir() else "", case.hidden)
        for case in cases
    )
    rows = []
    for entry in entries:
        outcomes = tuple(_outcome(result) for result in by_name[entry.name].cases)
        rows.append(Row(entry.name, entry.description, entry.step, entry.costs, outcomes))
    control = rows[0]
    failed = [case.name for case, outcome in zip(columns, control.outcomes, strict=True) if outcome.lost]
    if failed:
        first = next(outcome for outcome in control.outcomes if outcome.lost)
        raise AuditError(
            f"the base solution itself loses points on {', '.join(failed)} ({first.verdict}: {first.message}); "
            "the cases or the limits are wrong, so no mistake can be judged on them"
        )
    return Matrix(columns, control, tuple(rows[1:]), mode.value, round(seconds, 1))

"""The grader's records: the JSON record of each submission and the class's CSV gradebook.

``record`` builds a submission's record, ``write_json`` writes one or a
list of them, and ``read_record`` reads one back, so that a rerun can
reuse it; ``gradebook_text`` and ``write_gradebook`` make the gradebook.
What every key and column means is written once, in ``docs/formats.md``;
``tests/test_docs.py`` fails when this module writes a key that page does
not name, or the page names one it does not write, so a key is added in
both at once. Keys are only ever added within ``SCHEMA`` 1.

Gradescope's ``results.json`` is written by ``mapkit.grader.outputs.gradescope_results``.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mapkit.core.atomic_write import write_text_atomically
from mapkit.core.safe_text import csv_cell, safe_file_name
from mapkit.core.verdict import Verdict
from mapkit.grader.judge.results import CaseResult, CheckName, Detail, NoiseCaseResult, SubmissionResult
from mapkit.grader.judge.scoring import Checks
from mapkit.grader.levels.noise_score import NoiseScore, points_text

__all__ = [
    "SCHEMA",
    "file_name_for",
    "gradebook_text",
    "read_record",
    "record",
    "write_gradebook",
    "write_json",
]

SCHEMA = 1


def file_name_for(student: str) -> str:
    """A file name for ``student`` that stays inside its folder, never shared with another student's.

    >>> file_name_for("../alice smith")[:16], file_name_for("bob")
    ('_.._alice_smith_', 'bob')
    """
    return safe_file_name(student)


def _case_record(case: CaseResult) -> dict[str, Any]:
    return {
        "name": case.name,
        "hidden": case.hidden,
        "verdict": case.verdict.value,
        "e": case.e,
        "c": case.c,
        "points": case.points,
        "max_points": case.max_points,
        "checks": case.checks._asdict(),
        "cpu_s": case.cpu_s,
        "wall_s": case.wall_s,
        "message": case.message,
        "details": list(case.detail_lines()),
        "details_by_check": {name.value: list(case.check_lines(name)) for name in CheckName},
        "output": case.output,
    }


def _noise_record(case: NoiseCaseResult) -> dict[str, Any]:
    return {
        "name": case.name,
        "hidden": case.hidden,
        "verdict": case.verdict.value,
        "points": case.points,
        "max_points": case.max_points,
        "taken": case.taken,
        "updates_valid": case.updates_valid,
        "scores": case.score._asdict() if case.score is not None else None,
        "cpu_s": case.cpu_s,
        "wall_s": case.wall_s,
        "message": case.message,
        "details": list(case.details),
        "output": case.output,
    }


def record(result: SubmissionResult) -> dict[str, Any]:
    """The JSON record of ``result``."""
    document = {
        "schema": SCHEMA,
        "submission": result.submission,
        "path": result.path,
        "total": result.total,
        "max": result.max,
        "grade": result.grade,
        "key": result.key,
        "sandbox": result.sandbox,
        "cases": [_case_record(case) for case in result.cases],
    }
    if result.noise:
        document["noise_total"] = result.noise_total
        document["noise_max"] = result.noise_max
        document["noise_cases"] = [_noise_record(case) for case in result.noise]
    return document


def _details_from(data: dict[str, Any]) -> tuple[Detail, ...]:
    """The details of a case's record, in the order of ``CheckName``.

    ``KeyError`` for a record written before details were kept by check, and
    ``ValueError`` for a check this grader lacks: that submission is regraded.
    """
    keyed = data["details_by_check"]
    lines = {CheckName(name): texts for name, texts in keyed.items()}
    return tuple(Detail(name, str(text)) for name in CheckName for text in lines.get(name, ()))


def _case_from(data: dict[str, Any]) -> CaseResult:
    checks = data["checks"]
    return CaseResult(
        name=str(data["name"]),
        hidden=bool(data["hidden"]),
        verdict=Verdict(data["verdict"]),
        e=int(data["e"]),
        c=int(data["c"]),
        points=int(data["points"]),
        max_points=int(data["max_points"]),
        checks=Checks(checks["map"], checks["updates"], checks["inflated"]),
        cpu_s=float(data["cpu_s"]),
        wall_s=float(data["wall_s"]),
        message=str(data["message"]),
        details=_details_from(data),
        output=str(data["output"]),
    )


def _noise_case_from(data: dict[str, Any]) -> NoiseCaseResult:
    scores = data["scores"]
    updates_valid = data["updates_valid"]
    return NoiseCaseResult(
        name=str(data["name"]),
        hidden=bool(data["hidden"]),
        verdict=Verdict(data["verdict"]),
        points=float(data["points"]),
        max_points=int(data["max_points"]),
        taken=bool(data["taken"]),
        score=NoiseScore(**scores) if scores is not None else None,
        updates_valid=bool(updates_valid) if updates_valid is not None else None,
        cpu_s=float(data["cpu_s"]),
        wall_s=float(data["wall_s"]),
        message=str(data["message"]),
        details=tuple(str(text) for text in data["details"]),
        output=str(data["output"]),
    )


def read_record(path: Path) -> SubmissionResult | None:
    """The result stored at ``path``, or None when there is none or it is not a record of this schema."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if data.get("schema") != SCHEMA:
            return None
        cases = tuple(_case_from(case) for case in data["cases"])
        noise = tuple(_noise_case_from(case) for case in data.get("noise_cases", ()))
        return SubmissionResult(
            str(data["submission"]),
            str(data["path"]),
            str(data["key"]),
            cases,
            dict(data["sandbox"]),
            reused=True,
            noise=noise,
        )
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def write_json(path: Path, results: Sequence[SubmissionResult]) -> None:
    """One record for one submission, a list of records for several."""
    document: Any = record(results[0]) if len(results) == 1 else [record(result) for result in results]
    write_text_atomically(path, json.dumps(document, indent=2) + "\n")


def gradebook_text(results: Sequence[SubmissionResult]) -> str:
    """The CSV gradebook; the noise level's columns come after ``grade``, and only when a noisy case was graded."""
    names: list[str] = []
    noisy: list[str] = []
    for result in results:
        names.extend(case.name for case in result.cases if case.name not in names)
        noisy.extend(case.name for case in result.noise if case.name not in noisy)
    noise_header = [*(f"{name} (noise)" for name in noisy), "noise_total", "noise_max"] if noisy else []
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([csv_cell(cell) for cell in ["student", *names, "total", "max", "grade", *noise_header]])
    for result in results:
        points = {case.name: case.points for case in result.cases}
        row: list[object] = [result.submission, *(points.get(name, "") for name in names)]
        row += [result.total, result.max, result.grade]
        if noisy:
            noise_points = {case.name: points_text(case.points) for case in result.noise}
            row += [*(noise_points.get(name, "") for name in noisy), points_text(result.noise_total), result.noise_max]
        writer.writerow([csv_cell(cell) for cell in row])  # a student's name is no formula
    return buffer.getvalue()


def write_gradebook(path: Path, results: Sequence[SubmissionResult]) -> None:
    write_text_atomically(path, gradebook_text(results))

"""The audit's two files: ``audit.md`` for people, ``audit.json`` for programs, both from one matrix.

In the matrix a cell is the points the mistake lost on the case: all of
them (the E points went, and the C point with them), the C point alone,
or ``·`` (none: the case does not catch it); a run that did not finish
shows its verdict too (``RTE``, ``TLE``...). Cases are columns, named
``P1``... (public) and ``H1``... (hidden) with a legend.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

from mapkit.core.atomic_write import write_text_atomically
from mapkit.grader import config
from mapkit.grader.audit.findings import Findings
from mapkit.grader.audit.matrix import CaseColumn, Matrix, Outcome, Row

__all__ = ["AUDIT_JSON", "AUDIT_MD", "SCHEMA", "audit_document", "column_labels", "matrix_lines", "write_audit"]

AUDIT_MD = "audit.md"
AUDIT_JSON = "audit.json"
SCHEMA = 1


def column_labels(cases: Sequence[CaseColumn]) -> list[str]:
    """``P1``, ``P2``... for the public cases and ``H1``... for the hidden ones, in the matrix's order."""
    counts = {True: 0, False: 0}
    labels = []
    for case in cases:
        counts[case.hidden] += 1
        labels.append(f"{'H' if case.hidden else 'P'}{counts[case.hidden]}")
    return labels


def _cell(outcome: Outcome) -> str:
    if not outcome.lost:
        return "·"
    return str(outcome.lost) if outcome.verdict in ("AC", "WA") else f"{outcome.lost} {outcome.verdict}"


def matrix_lines(matrix: Matrix) -> list[str]:
    """The matrix as a Markdown table: a row per mistake, a column per case, then the case legend."""
    labels = column_labels(matrix.cases)
    lines = [
        "| mistake | level | " + " | ".join(labels) + " |",
        "| --- | --- | " + " | ".join("---" for _ in labels) + " |",
    ]
    for row in matrix.rows:
        lines.append(f"| `{row.name}` | {row.costs} | " + " | ".join(_cell(o) for o in row.outcomes) + " |")
    lines.append("")
    lines += [f"- {label}: {case.suite}/{case.name}" for label, case in zip(labels, matrix.cases, strict=True)]
    return lines


def _names(names: Sequence[str]) -> str:
    return ", ".join(f"`{name}`" for name in names) if names else "none"


def _findings_lines(findings: Findings) -> list[str]:
    share = "no public case" if findings.public_share is None else f"{findings.public_share:.0%}"
    lines = [
        f"- Verdict: **{'FAILED' if findings.failed else 'passed'}**.",
        f"- Not caught by any case (the audit fails on these): {_names(findings.uncaught)}.",
        f"- Caught by the public cases: {share} of {findings.mistakes} mistakes "
        f"(at least {config.AUDIT_MIN_PUBLIC_SHARE:.0%} needed).",
        f"- Caught by hidden cases only (no public feedback): {_names(findings.hidden_only)}.",
        f"- Cases that catch nothing the others do not: {_names(findings.redundant_cases)}.",
    ]
    if findings.wrong_level:
        lines.append("- Costing another level than their own:")
        lines += [f"  - `{name}`: {problem}" for name, problem in findings.wrong_level]
    else:
        lines.append("- Costing another level than their own: none.")
    return lines


def _description_lines(rows: Sequence[Row]) -> list[str]:
    return [f"- `{row.name}` ({row.step}; must cost {row.costs}): {row.description}" for row in rows]


def audit_markdown(matrix: Matrix, findings: Findings, timed: bool = True) -> str:
    """``audit.md``; without ``timed`` nothing in it depends on the machine (a new term's files are reproducible)."""
    took = f" in {matrix.seconds:g} s" if timed else ""
    lines = [
        "# Audit of the graded cases",
        "",
        f"{findings.mistakes} known mistakes of the catalogue (`mapkit/reference/catalogue.py`) graded on "
        f"{len(matrix.cases)} cases through the {matrix.sandbox} sandbox{took}; the base "
        "solution itself scores every point on every case. A cell is the points a mistake lost on a case "
        f"({config.POINTS_PER_CASE}: the E points and with them the C point; {config.C_POINTS}: the C point "
        "alone; · none), and the verdict when the run did not finish.",
        "",
        "## Findings",
        "",
        *_findings_lines(findings),
        "",
        "## Matrix",
        "",
        *matrix_lines(matrix),
        "",
        "## The mistakes",
        "",
        *_description_lines(matrix.rows),
    ]
    return "\n".join(lines) + "\n"


def _outcome_json(case: CaseColumn, outcome: Outcome, timed: bool) -> dict[str, object]:
    fields: dict[str, object] = {
        "case": case.name,
        "verdict": outcome.verdict,
        "points": outcome.points,
        "max_points": outcome.max_points,
        "lost": outcome.lost,
        "loss": outcome.loss or None,
        "cpu_s": outcome.cpu_s,
        "message": outcome.message,
    }
    if not timed:
        del fields["cpu_s"]
    return fields


def audit_document(matrix: Matrix, findings: Findings, timed: bool = True) -> dict[str, object]:
    """The JSON form of the audit (``SCHEMA``): cases, one row per mistake with its outcome per case, findings.

    Without ``timed`` it holds no time (``seconds`` is None, no ``cpu_s``).
    """
    return {
        "schema": SCHEMA,
        "sandbox": matrix.sandbox,
        "seconds": matrix.seconds if timed else None,
        "cases": [{"name": case.name, "suite": case.suite, "hidden": case.hidden} for case in matrix.cases],
        "mistakes": [
            {
                "name": row.name,
                "description": row.description,
                "step": row.step,
                "costs": row.costs,
                "caught_by": list(row.caught_by(matrix.cases)),
                "outcomes": [_outcome_json(case, o, timed) for case, o in zip(matrix.cases, row.outcomes, strict=True)],
            }
            for row in matrix.rows
        ],
        "findings": {
            "failed": findings.failed,
            "uncaught": list(findings.uncaught),
            "hidden_only": list(findings.hidden_only),
            "redundant_cases": list(findings.redundant_cases),
            "wrong_level": [{"mistake": name, "problem": problem} for name, problem in findings.wrong_level],
            "public_share": findings.public_share,
            "min_public_share": config.AUDIT_MIN_PUBLIC_SHARE,
        },
    }


def write_audit(folder: Path, matrix: Matrix, findings: Findings, timed: bool = True) -> tuple[Path, Path]:
    """Write ``audit.md`` and ``audit.json`` into ``folder`` (created), each atomically; ``timed``: as above."""
    folder.mkdir(parents=True, exist_ok=True)
    markdown, document = folder / AUDIT_MD, folder / AUDIT_JSON
    write_text_atomically(markdown, audit_markdown(matrix, findings, timed))
    write_text_atomically(document, json.dumps(audit_document(matrix, findings, timed), indent=2) + "\n")
    return markdown, document

"""``python -m mapkit.grader audit [--cases DIR ...] [--jobs N] [--out DIR] [--mistakes NAME ...]``.

Grades every mistake of the catalogue on the cases (default: the course's
public and hidden cases under ``testcases/``), prints the matrix and the
findings, and writes ``audit.md`` and ``audit.json`` into ``--out``.
Exit code 0 when the case set passes, 1 when a mistake gets through or the
public cases catch too little of the catalogue, 2 when the audit cannot run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mapkit.grader.audit.catalogue import load_entries
from mapkit.grader.audit.errors import AuditError
from mapkit.grader.audit.findings import find_findings
from mapkit.grader.audit.matrix import audit_case_paths, run_matrix
from mapkit.grader.audit.report import audit_markdown, write_audit
from mapkit.grader.judge.suite import ComputeExpected

__all__ = ["run_audit_command"]


def run_audit_command(
    args: argparse.Namespace, testcases: Path, sandbox: str | None, compute_expected: ComputeExpected
) -> int:
    """Run the audit the parsed ``args`` ask for (``--cases``, ``--out``, ``--mistakes``, ``--jobs``); its exit code.

    ``compute_expected`` gives a raw log among the cases its expected outputs.
    """
    try:
        entries = load_entries(args.mistakes)
        case_paths = audit_case_paths(args.cases or [testcases])
        matrix = run_matrix(case_paths, entries, args.jobs, sandbox, compute_expected)
    except AuditError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    findings = find_findings(matrix.cases, matrix.rows)
    markdown, document = write_audit(args.out, matrix, findings)
    print(audit_markdown(matrix, findings), end="")
    print(f"written: {markdown} and {document}")
    return 1 if findings.failed else 0

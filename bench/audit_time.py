"""How long ``python -m mapkit.grader audit`` takes on the shipped cases: the whole process, as staff wait for it.

One run (the audit grades every mistake on every case, a few minutes): the
figure is its wall time from before the interpreter starts to its exit,
with the number of runs it graded and whether the case set passed. The
quick bench audits three mistakes on one public case.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path
from typing import NamedTuple

from .errors import BenchError
from .inputs import REPO

__all__ = ["QUICK_CASE", "QUICK_MISTAKES", "AuditTime", "AuditTimeError", "measure_audit_time"]

QUICK_CASE = "public/square_room"
QUICK_MISTAKES = ("round_cells", "rectangle_one_short", "square_inflation")
_TAIL_CHARACTERS = 2000


class AuditTimeError(BenchError, RuntimeError):
    """The audit could not run; the message holds its command and the end of its error output."""


class AuditTime(NamedTuple):
    wall_s: float
    mistakes: int
    cases: int
    passed: bool  # the audited set catches every mistake (and enough of them publicly)
    sandbox: str


def measure_audit_time(testcases: Path, scratch: Path, quick: bool) -> AuditTime:
    """Run the audit of ``testcases`` (quick: three mistakes on one case) once, in a fresh interpreter."""
    out = scratch / "audit"
    command = [sys.executable, "-m", "mapkit.grader", "audit", "--out", str(out), "--jobs", "2"]
    if quick:
        command += ["--cases", str(testcases / QUICK_CASE), "--mistakes", *QUICK_MISTAKES]
    else:
        command += ["--cases", str(testcases)]
    started = time.perf_counter()
    finished = subprocess.run(command, cwd=REPO, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - started
    document_path = out / "audit.json"
    if finished.returncode not in (0, 1) or not document_path.is_file():
        raise AuditTimeError(
            f"`{' '.join(command)}` exited with code {finished.returncode}; its error output ends with:\n"
            f"{finished.stderr[-_TAIL_CHARACTERS:]}\nrun the command by hand to see what is wrong"
        )
    document = json.loads(document_path.read_text(encoding="utf-8"))
    passed = not document["findings"]["failed"]
    return AuditTime(wall, len(document["mistakes"]), len(document["cases"]), passed, document["sandbox"])

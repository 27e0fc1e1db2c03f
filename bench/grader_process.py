"""Run ``python -m mapkit.grader grade ...`` in a fresh interpreter, timed, and read back what it wrote.

The wall time runs from before the interpreter starts to after it exits, so
it holds everything a member of staff waits for: start-up, reading the
cases, every sandboxed run, scoring and the report.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

from .errors import BenchError
from .inputs import REPO

__all__ = ["GraderProcess", "GraderProcessError", "run_grader"]

_TAIL_CHARACTERS = 2000


class GraderProcessError(BenchError, RuntimeError):
    """The grader did not run to the end; the message holds its command and the end of its error output."""


class GraderProcess(NamedTuple):
    wall_s: float
    records: list[dict[str, Any]]  # the --json records, one per submission
    usage: dict[str, Any]  # see bench.rusage_probe


def run_grader(arguments: Sequence[str], scratch: Path, name: str) -> GraderProcess:
    """Grade with ``arguments`` (after ``grade``); files go to ``scratch/name.*``."""
    records_path = scratch / f"{name}.records.json"
    usage_path = scratch / f"{name}.usage.json"
    command = [
        sys.executable,
        "-m",
        "bench.rusage_probe",
        str(usage_path),
        "grade",
        *arguments,
        "--json",
        str(records_path),
    ]
    started = time.perf_counter()
    finished = subprocess.run(command, cwd=REPO, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - started
    if finished.returncode != 0 or not records_path.is_file() or not usage_path.is_file():
        raise GraderProcessError(
            f"`{' '.join(command)}` exited with code {finished.returncode}; its error output ends with:\n"
            f"{finished.stderr[-_TAIL_CHARACTERS:]}\nrun the command by hand to see what is wrong"
        )
    records = json.loads(records_path.read_text(encoding="utf-8"))
    usage = json.loads(usage_path.read_text(encoding="utf-8"))
    return GraderProcess(wall, records if isinstance(records, list) else [records], usage)

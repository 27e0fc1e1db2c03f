"""The grader on the course's own data: a whole recorded stage, given as its raw log, graded AC.

The submission is the vectorized course-API solution: what is tested is the grader's path from a raw log
(the staff's reference computes the expected outputs) to the verdict; that the readable reference
reproduces the stage is ``tests/test_official_parity.py``'s.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import VECTORIZED
from mapkit.grader import cli
from mapkit.grader.config import POINTS_PER_CASE
from mapkit.grader.staff import staff_tools


def main(argv: list[str]) -> int:
    """The grader's command line as ``python -m mapkit.grader`` runs it in this checkout: with the staff's tools."""
    return cli.main(argv, staff=staff_tools())


@pytest.mark.slow
def test_a_correct_solution_passes_an_official_stage_as_a_raw_log(official: Path, tmp_path: Path) -> None:
    record = tmp_path / "record.json"
    assert (
        main(["grade", str(VECTORIZED), "--cases", str(official / "txt" / "stage_1.txt"), "--json", str(record)]) == 0
    )
    document = json.loads(record.read_text())
    [case] = document["cases"]
    assert (case["name"], case["verdict"], case["points"]) == ("stage_1", "AC", POINTS_PER_CASE)
    assert case["checks"] == {"map": True, "updates": True, "inflated": True}

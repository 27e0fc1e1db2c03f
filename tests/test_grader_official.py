"""The grader on the course's own data: the reference solution passes a whole recorded stage."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import REFERENCE
from mapkit.grader import cli
from mapkit.grader.config import POINTS_PER_CASE
from mapkit.grader.staff import staff_tools


def main(argv: list[str]) -> int:
    """The grader's command line as ``python -m mapkit.grader`` runs it in this checkout: with the staff's tools."""
    return cli.main(argv, staff=staff_tools())


@pytest.mark.slow
def test_reference_passes_an_official_stage_as_a_raw_log(official: Path, tmp_path: Path) -> None:
    record = tmp_path / "record.json"
    assert main(["grade", str(REFERENCE), "--cases", str(official / "txt" / "stage_1.txt"), "--json", str(record)]) == 0
    document = json.loads(record.read_text())
    [case] = document["cases"]
    assert (case["name"], case["verdict"], case["points"]) == ("stage_1", "AC", POINTS_PER_CASE)
    assert case["checks"] == {"map": True, "updates": True, "inflated": True}

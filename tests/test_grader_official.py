"""The grader on the course's own data: the reference solution passes a whole recorded stage."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import REFERENCE
from mapkit.grader.cli import main
from mapkit.grader.config import POINTS_PER_CASE


@pytest.mark.slow
def test_reference_passes_an_official_stage_as_a_raw_log(official: Path, tmp_path: Path) -> None:
    record = tmp_path / "record.json"
    assert main(["grade", str(REFERENCE), "--cases", str(official / "txt" / "stage_1.txt"), "--json", str(record)]) == 0
    document = json.loads(record.read_text())
    [case] = document["cases"]
    assert (case["name"], case["verdict"], case["points"]) == ("stage_1", "AC", POINTS_PER_CASE)
    assert case["checks"] == {"map": True, "updates": True, "inflated": True}

"""The student's commands: a case by its name, the first N scans, and no stale maps after a failed run."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from grader_cases import TEST_LIMITS, reference_variant, small_records, write_case

from conftest import REFERENCE, REPO
from mapkit.core.case import CaseError, find_case
from mapkit.core.render import read_map_png
from mapkit.grader.cli import main as grader_main
from mapkit.grader.config import POINTS_PER_CASE
from mapping_assignment.run_command import PARTIAL_MAP
from mapping_assignment.run_command import main as run_main


@pytest.fixture
def testcases(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A folder with two public cases and a hidden one, as the working directory's testcases/."""
    for suite, name in (("public", "turning"), ("public", "turning_more"), ("hidden", "secret")):
        write_case(tmp_path / "testcases" / suite / name, small_records(4))
    monkeypatch.chdir(tmp_path)
    return tmp_path / "testcases"


def test_a_public_case_is_found_by_its_name(testcases: Path) -> None:
    assert find_case("turning") == Path("testcases/public/turning")
    assert find_case(testcases / "hidden" / "secret") == testcases / "hidden" / "secret"  # a path stays a path


def test_an_unknown_case_lists_the_public_ones_and_never_a_hidden_one(testcases: Path) -> None:
    with pytest.raises(CaseError) as raised:
        find_case("turnin")
    assert "turnin: no such case; the public cases are: turning, turning_more" in str(raised.value)
    assert "secret" not in str(raised.value)
    with pytest.raises(CaseError, match="the public cases are"):
        find_case("secret")


def test_run_takes_a_case_name_and_only_its_first_scans(testcases: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run_main(["turning", "--mapping", str(REFERENCE), "--scans", "2", "--out", "maps"]) == 0
    assert "turning: 2 scans in" in capsys.readouterr().out
    assert run_main(["turnin", "--mapping", str(REFERENCE)]) == 2
    assert "the public cases are: turning, turning_more" in capsys.readouterr().err


def test_a_failed_run_removes_the_earlier_maps_and_leaves_the_partial_one(
    testcases: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "maps"
    assert run_main(["turning", "--mapping", str(REFERENCE), "--out", str(out)]) == 0
    assert (out / "map.png").is_file() and (out / "inflated_map.png").is_file()
    crashing = reference_variant(
        tmp_path / "crash",
        "mapping.py",
        {"        return grid_map, update": "        assert pose.header.seq < 2\n        return grid_map, update"},
    )
    capsys.readouterr()
    assert run_main(["turning", "--mapping", str(crashing), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert not (out / "map.png").exists() and not (out / "inflated_map.png").exists()
    partial = read_map_png(out / PARTIAL_MAP)
    assert partial.shape == (60, 60) and (partial != -1).any()
    assert f"partial map, after scan 0 (the last that worked): {out / PARTIAL_MAP}" in err
    assert "add --scans 1 (make run SCANS=1)" in err
    assert run_main(["turning", "--mapping", str(REFERENCE), "--out", str(out)]) == 0
    assert not (out / PARTIAL_MAP).exists()  # a good run leaves no partial map of an older one


def test_grading_one_case_by_its_name_prints_no_grade(testcases: Path, capsys: pytest.CaptureFixture[str]) -> None:
    limits = ["--cpu-limit", str(TEST_LIMITS.cpu_s), "--jobs", "1"]
    assert grader_main(["grade", str(REFERENCE), "--cases", "turning", *limits]) == 0
    out = capsys.readouterr().out
    assert "turning " in out and "turning_more" not in out
    every_point = f"{POINTS_PER_CASE}/{POINTS_PER_CASE}"
    assert f"cases given: {every_point}; no grade from a part of the cases" in out and "grade C" not in out


def test_make_test_with_a_case_grades_that_case_alone() -> None:
    # A make of its own: not the variables or directory messages of a make check this may run under.
    environment = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL", "CASE")}

    def recipe(*arguments: str) -> str:
        command = ["make", "-n", "--no-print-directory", *arguments]
        done = subprocess.run(command, cwd=REPO, capture_output=True, text=True, check=True, env=environment)
        return done.stdout.splitlines()[-1]

    assert recipe("test", "CASE=square_room").endswith("--cases square_room")
    assert recipe("test").endswith("--suite public")
    assert "--scans 7" in recipe("run", "CASE=square_room", "SCANS=7")
    kit = (REPO / "mapkit" / "student_kit" / "kit_files" / "Makefile").read_text(encoding="utf-8")
    assert "$(if $(filter command line environment,$(origin CASE)),--cases $(CASE),--suite public)" in kit
    assert "$(if $(SCANS),--scans $(SCANS))" in kit

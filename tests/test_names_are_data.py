"""Student-controlled names reach staff harmless: escaped on screen, no formula in the gradebook, no path out.

A class whose folder names carry terminal escapes and spreadsheet
formulas, and a submission file named ``...py`` (stem ``..``), graded with
every output; each output is checked for the property itself: no raw
control character printed, no cell a spreadsheet would evaluate, no file
written outside the folders given.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

import pytest
from grader_cases import write_suite

from conftest import STUB
from mapkit.core.safe_text import csv_cell, safe_file_name, shown
from mapkit.grader.cli import main

ESCAPES = "evil\x1b[2J\x1b]0;owned\x07\r"
FORMULAS = ('=HYPERLINK("http:example.com","y")', "+cmd|' -C calc'!A0", "-2+3", "@SUM(A1)")  # folder names: no /


def _files_under(folder: Path) -> set[Path]:
    return {path for path in folder.rglob("*")}


@pytest.fixture
def hostile_class(tmp_path: Path) -> Path:
    folder = tmp_path / "class"
    for name in (ESCAPES, *FORMULAS):
        (folder / name).mkdir(parents=True)
        (folder / name / "mapping.py").write_bytes(STUB.read_bytes())
    return folder


@pytest.mark.slow
def test_a_class_with_escapes_and_formulas_in_its_names_prints_and_writes_them_harmless(
    tmp_path: Path, hostile_class: Path, capsys: pytest.CaptureFixture
) -> None:
    cases = write_suite(tmp_path / "testcases", public=1, hidden=0) / "public" / "public_1"
    outputs = tmp_path / "outputs"
    arguments = ["grade", str(hostile_class), "--cases", str(cases), "--sandbox", "unsandboxed", "--jobs", "1"]
    arguments += ["--gradebook", str(outputs / "gradebook.csv"), "--out", str(outputs / "records")]
    arguments += ["--feedback", str(outputs / "feedback")]
    before = _files_under(tmp_path) - _files_under(outputs)
    assert main(arguments) == 0
    printed = capsys.readouterr()
    for stream in (printed.out, printed.err):
        assert "\x1b" not in stream and "\x07" not in stream and "\r" not in stream
    assert shown(ESCAPES) in printed.out
    rows = list(csv.reader(io.StringIO((outputs / "gradebook.csv").read_text(encoding="utf-8"))))
    students = [row[0] for row in rows[1:]]
    assert len(students) == 5
    for cell in (cell for row in rows for cell in row):
        assert not cell.startswith(("=", "+", "-", "@", "\t", "\r")), cell
        assert "\x1b" not in cell
    assert {f"'{name}" for name in FORMULAS} <= set(students)
    # Nothing was written outside the output folders, and every folder name there is a safe one.
    assert _files_under(tmp_path) - _files_under(outputs) - {outputs} == before
    for path in _files_under(outputs):
        assert all(part == safe_file_name(part) for part in path.relative_to(outputs).parts), path


def test_a_file_named_dot_dot_dot_py_keeps_its_feedback_inside_the_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    cases = write_suite(tmp_path / "testcases", public=1, hidden=0) / "public" / "public_1"
    submission = tmp_path / "sub" / "...py"
    submission.parent.mkdir()
    submission.write_bytes(STUB.read_bytes())
    feedback = tmp_path / "out" / "feedback"
    feedback.mkdir(parents=True)
    arguments = ["grade", str(submission), "--cases", str(cases), "--sandbox", "unsandboxed"]
    assert main([*arguments, "--feedback", str(feedback)]) == 0
    capsys.readouterr()
    assert sorted(os.listdir(tmp_path / "out")) == ["feedback"]  # nothing beside it, as OUT/.. would have been
    [folder] = feedback.iterdir()
    assert folder.name.startswith("_.._") and (folder / "public_1" / "replay.html").is_file()


def test_the_helpers_quote_formulas_and_escape_controls() -> None:
    assert csv_cell("\tx") == "'\\tx" and csv_cell("\r=1") == "'\\r=1" and csv_cell("ok") == "ok"
    assert shown("a\u202eb") == "a\\u202eb"
    assert safe_file_name(".") != safe_file_name("..") and "/" not in safe_file_name("../../etc")
    assert safe_file_name("a b") != safe_file_name("a_b")

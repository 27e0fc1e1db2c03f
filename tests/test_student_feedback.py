"""Every student gets a feedback folder, whatever the verdicts, and a resumed run writes it too.

A class of four on one public and one hidden small case: a correct
solution, one that raises, a folder with no mapping.py, and one whose name
is HTML. Each gets ``feedback.txt`` and ``index.html``; a rerun that
reuses every record writes them again; a fixed submission keeps no
picture of its old failure.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from grader_cases import reference_variant, write_suite
from replay_cases import ROUND_FOR_INT

from conftest import STUB, VECTORIZED
from mapkit.grader.cli import main
from mapkit.grader.outputs.student_page import FEEDBACK_PAGE, FEEDBACK_TEXT
from mapkit.grader.staff import staff_tools

LIMITS = ["--cpu-limit", "5", "--wall-limit", "10", "--jobs", "2"]
HTML_NAME = "<b>eve&co"


def grade(*args: object) -> int:
    return main(["grade", *(str(arg) for arg in args), *LIMITS], staff=staff_tools())


@pytest.fixture
def suite(tmp_path: Path) -> Path:
    return write_suite(tmp_path / "testcases", public=1, hidden=1)


def a_class(root: Path) -> Path:
    for name in ("alice", HTML_NAME):
        (root / name).mkdir(parents=True)
        shutil.copy(VECTORIZED, root / name / "mapping.py")
    raising = STUB.read_text(encoding="utf-8").replace("        return grid_map, update", "        1 / 0")
    (root / "bob").mkdir()
    (root / "bob" / "mapping.py").write_text(raising, encoding="utf-8")
    (root / "carol").mkdir()
    (root / "carol" / "notes.txt").write_text("I did not finish\n", encoding="utf-8")
    return root


def folders(feedback: Path) -> dict[str, Path]:
    """Each student's folder by the name its feedback.txt heads with."""
    found = {}
    for text in feedback.glob(f"*/{FEEDBACK_TEXT}"):
        found[text.read_text(encoding="utf-8").split(":", 1)[0]] = text.parent
    return found


@pytest.mark.slow
def test_every_student_gets_a_text_and_a_page_whatever_the_verdicts(suite: Path, tmp_path: Path, capsys) -> None:
    students, feedback = a_class(tmp_path / "class"), tmp_path / "feedback"
    assert grade(students, "--testcases", suite, "--feedback", feedback) == 0
    printed = capsys.readouterr().out
    by_name = folders(feedback)
    assert sorted(by_name) == sorted(["alice", "bob", "carol", HTML_NAME])
    for folder in by_name.values():
        assert (folder / FEEDBACK_PAGE).is_file() and folder.parent == feedback
    bob = (by_name["bob"] / FEEDBACK_TEXT).read_text(encoding="utf-8")
    assert "ZeroDivisionError" in bob and "public_1: RTE" in bob and "grade F" in bob
    assert "hidden case: only the verdict and points are shown" in bob and "hidden_1: RTE" in bob
    carol = (by_name["carol"] / FEEDBACK_TEXT).read_text(encoding="utf-8")
    assert "RTE" in carol and "mapping.py" in carol
    alice = (by_name["alice"] / FEEDBACK_TEXT).read_text(encoding="utf-8")
    assert "grade C" in alice
    page = next((folder / FEEDBACK_PAGE).read_text(encoding="utf-8") for folder in by_name.values()
                if "eve" in folder.name)  # fmt: skip
    assert "<b>eve" not in page and "&lt;b&gt;eve&amp;co" in page
    assert printed.count(f"/{FEEDBACK_PAGE} (") == 4


@pytest.mark.slow
def test_a_resumed_run_writes_every_students_feedback_and_drops_stale_pictures(
    suite: Path, tmp_path: Path, capsys
) -> None:
    students, feedback, records = tmp_path / "class", tmp_path / "feedback", tmp_path / "records"
    (students / "dan").mkdir(parents=True)
    wrong = reference_variant(students / "dan", "mapping.py", ROUND_FOR_INT)
    assert grade(students, "--testcases", suite, "--feedback", feedback, "--out", records) == 0
    dan = feedback / "dan"
    assert list(dan.glob("public_1/*.png")) and (dan / "public_1" / "replay.html").is_file()
    # A fresh folder, as if the run that wrote the records had stopped before its feedback: the records are reused.
    capsys.readouterr()
    again = tmp_path / "feedback_again"
    assert grade(students, "--testcases", suite, "--feedback", again, "--out", records) == 0
    printed = capsys.readouterr().out
    assert f"dan: feedback in {again / 'dan'}/{FEEDBACK_PAGE} (unchanged; also {FEEDBACK_TEXT})" in printed
    assert "WA" in (again / "dan" / FEEDBACK_TEXT).read_text(encoding="utf-8")
    assert (again / "dan" / FEEDBACK_PAGE).is_file()
    shutil.copy(VECTORIZED, wrong)  # fixed: graded anew, and the pictures of its old failure go
    assert grade(students, "--testcases", suite, "--feedback", feedback, "--out", records) == 0
    assert list(dan.glob("*/*.png")) == [] and list(dan.glob("*/replay.html")) == []
    assert "grade C" in (dan / FEEDBACK_TEXT).read_text(encoding="utf-8")

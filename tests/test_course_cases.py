"""The number of cases comes from the case set and the points from ``mapkit/grader/config.py``, never from a literal.

A course may grade another number of cases: the student kit's total, the
grader's totals and grades, and the numbers the documents quote all follow
``testcases/`` and the rules (``E_POINTS``, ``C_POINTS``, ``POINTS_PER_CASE``,
``GRADE_THRESHOLDS``).
"""

from __future__ import annotations

import json
import re
import shutil
import zipfile
from collections.abc import Callable
from pathlib import Path

import pytest
from grader_cases import reference_variant, small_records, write_case, write_suite

from conftest import REFERENCE, REPO, STUB
from mapkit.grader import config
from mapkit.grader.cli import main
from mapkit.grader.course_cases import (
    COURSE_CASES_NAME,
    CourseCasesError,
    course_cases_text,
    hidden_case_count,
    parse_course_cases,
)
from mapkit.grader.judge.suite import count_cases
from mapkit.student_kit.build import COURSE_CASES_FILE, build_kit

TESTCASES = REPO / "testcases"
LIMITS = ["--cpu-limit", "5", "--wall-limit", "10", "--jobs", "2"]
KIT = "mapping_assignment_kit"


def grade(*args: object) -> int:
    return main(["grade", *(str(arg) for arg in args), *LIMITS])


def course_line(cases: int, hidden: int) -> str:
    return f"the course grades {cases} cases, {hidden} of them hidden"


# --- the grader, on a case set of another size -----------------------------------------------------------------


@pytest.fixture(scope="module")
def five_cases(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """testcases/ with 2 public and 3 hidden small cases."""
    return write_suite(tmp_path_factory.mktemp("testcases"), public=2, hidden=3)


def test_totals_and_grades_over_five_cases_follow_the_rules(five_cases: Path, tmp_path: Path, capsys) -> None:
    cases = 5
    every_point, every_e_point = config.POINTS_PER_CASE * cases, config.E_POINTS * cases
    assert grade(REFERENCE, "--testcases", five_cases, "--json", tmp_path / "reference.json") == 0
    document = json.loads((tmp_path / "reference.json").read_text(encoding="utf-8"))
    assert (document["total"], document["max"], document["grade"]) == (every_point, every_point, "C")
    assert len(document["cases"]) == cases and f"{every_point}/{every_point}   grade C" in capsys.readouterr().out
    e_level = reference_variant(
        tmp_path, "e_level.py", {'e_level_only = self.__optional == "E"': "e_level_only = True"}
    )
    assert grade(e_level, "--testcases", five_cases, "--json", tmp_path / "e_level.json") == 0
    document = json.loads((tmp_path / "e_level.json").read_text(encoding="utf-8"))
    assert (document["total"], document["max"], document["grade"]) == (every_e_point, every_point, "E")
    assert config.grade_for(every_e_point, cases) == "E" and config.grade_for(every_e_point - 1, cases) == "F"


def test_public_total_names_the_course_cases_of_the_case_set(five_cases: Path, capsys) -> None:
    assert grade(REFERENCE, "--testcases", five_cases, "--suite", "public") == 0
    full = config.POINTS_PER_CASE * 2
    assert f"public cases: {full}/{full}; {course_line(5, 3)}" in capsys.readouterr().out


# --- testcases/course_cases.json, where the hidden cases are not --------------------------------------------------


@pytest.fixture(scope="module")
def public_only(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """testcases/ as the student kit has it: one public case and no hidden folder."""
    root = tmp_path_factory.mktemp("kit_testcases")
    write_case(root / "public" / "public_1", small_records(3))
    return root


def copy_of(public_only: Path, tmp_path: Path) -> Path:
    return shutil.copytree(public_only, tmp_path / "testcases")


def test_hidden_cases_are_counted_from_course_cases_json(public_only: Path, tmp_path: Path, capsys) -> None:
    testcases = copy_of(public_only, tmp_path)
    (testcases / COURSE_CASES_NAME).write_text(course_cases_text({"hidden": 6, "noise_hidden": 2}), encoding="utf-8")
    assert grade(STUB, "--testcases", testcases, "--suite", "public") == 0
    captured = capsys.readouterr()
    assert f"public cases: 0/{config.POINTS_PER_CASE}; {course_line(7, 6)}" in captured.out
    assert "warning" not in captured.err


def test_a_course_without_hidden_cases_grades_its_public_ones(public_only: Path, tmp_path: Path, capsys) -> None:
    testcases = copy_of(public_only, tmp_path)
    (testcases / COURSE_CASES_NAME).write_text(course_cases_text({"hidden": 0, "noise_hidden": 0}), encoding="utf-8")
    assert grade(REFERENCE, "--testcases", testcases, "--suite", "public") == 0
    out = capsys.readouterr().out
    assert f"{config.POINTS_PER_CASE}/{config.POINTS_PER_CASE}   grade C" in out and "public cases:" not in out


def test_without_course_cases_json_the_total_says_no_grade_only(public_only: Path, tmp_path: Path, capsys) -> None:
    testcases = copy_of(public_only, tmp_path)
    assert grade(STUB, "--testcases", testcases, "--suite", "public") == 0
    captured = capsys.readouterr()
    assert f"public cases: 0/{config.POINTS_PER_CASE}; no grade without the course's hidden cases" in captured.out
    assert "the course grades" not in captured.out and "warning" not in captured.err


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ('{"hidden_cases": {"hidden": -1}}', "field hidden_cases.hidden must be a whole number >= 0"),
        ('{"hidden_cases": {"hidden": true}}', "field hidden_cases.hidden must be a whole number >= 0"),
        ('{"hidden_cases": {"noise_hidden": 3}}', "field hidden_cases.hidden is missing"),
        ('{"hidden": 4}', "field hidden_cases is missing"),
        ('{"hidden_cases": [4]}', "field hidden_cases must be an object"),
        ("{hidden: 4", "1: not valid JSON"),
    ],
)
def test_a_bad_course_cases_json_is_named_and_grading_goes_on(
    public_only: Path, tmp_path: Path, capsys, text: str, field: str
) -> None:
    testcases = copy_of(public_only, tmp_path)
    path = testcases / COURSE_CASES_NAME
    path.write_text(text, encoding="utf-8")
    assert grade(STUB, "--testcases", testcases, "--suite", "public") == 0
    captured = capsys.readouterr()
    assert f"warning: {path}:" in captured.err and field in captured.err, captured.err
    assert f"public cases: 0/{config.POINTS_PER_CASE}; no grade without the course's hidden cases" in captured.out


def test_a_hidden_folder_wins_over_course_cases_json(five_cases: Path, tmp_path: Path) -> None:
    testcases = shutil.copytree(five_cases, tmp_path / "testcases")
    (testcases / COURSE_CASES_NAME).write_text(course_cases_text({"hidden": 9}), encoding="utf-8")
    assert hidden_case_count(testcases, "hidden") == 3  # the cases themselves, where they are
    (testcases / "hidden").rename(testcases / "elsewhere")
    assert hidden_case_count(testcases, "hidden") == 9
    with pytest.raises(CourseCasesError, match=r"field hidden_cases\.noise_hidden is missing"):
        hidden_case_count(testcases, "noise_hidden")
    (testcases / COURSE_CASES_NAME).unlink()
    assert hidden_case_count(testcases, "hidden") is None


def test_course_cases_text_round_trips_and_holds_numbers_only() -> None:
    text = course_cases_text({"noise_hidden": 3, "hidden": 4})
    assert parse_course_cases(text, "x.json") == {"hidden": 4, "noise_hidden": 3}
    assert text.index('"hidden"') < text.index('"noise_hidden"')  # sorted: the same counts give the same bytes


# --- the student kit, built from a case set of another size ------------------------------------------------------


def repository_with_three_hidden_cases(tmp_path: Path) -> Path:
    """A copy of the repository's code with 2 public and 3 hidden cases, and 1 public and 2 hidden noisy ones."""
    repo = tmp_path / "repo"
    ignore = shutil.ignore_patterns("__pycache__")
    for folder in ("mapping_assignment", "mapkit"):
        shutil.copytree(REPO / folder, repo / folder, ignore=ignore)
    for name in ("square_room", "odd_ranges_half_turn"):  # the two shortest public cases
        shutil.copytree(TESTCASES / "public" / name, repo / "testcases" / "public" / name)
    noisy = sorted(path for path in (TESTCASES / "noise_public").iterdir() if (path / "case.txt").is_file())[0]
    shutil.copytree(noisy, repo / "testcases" / "noise_public" / noisy.name)
    for number in range(1, 4):
        write_case(repo / "testcases" / "hidden" / f"withheld_run_{number}", small_records(3 + number))
    for number in range(1, 3):
        write_case(repo / "testcases" / "noise_hidden" / f"withheld_noisy_run_{number}", small_records(3))
    return repo


@pytest.mark.slow
def test_kit_of_another_case_set_ships_its_counts_and_reports_them(tmp_path: Path, capsys) -> None:
    repo = repository_with_three_hidden_cases(tmp_path)
    report = build_kit("given", tmp_path / "kit.zip", repo)
    with zipfile.ZipFile(report.path) as opened:
        files = {name.removeprefix(f"{KIT}/"): opened.read(name) for name in opened.namelist()}
    assert parse_course_cases(files[COURSE_CASES_FILE].decode("utf-8"), COURSE_CASES_FILE) == {
        "hidden": 3,
        "noise_hidden": 2,
    }
    assert not [name for name in files if "withheld_" in name or b"withheld_" in files[name]]  # numbers, never names
    readme = " ".join(files["README.md"].decode("utf-8").split())
    public_max = config.POINTS_PER_CASE * 2
    assert "graded on 5 cases: the 2 public cases of this kit and 3 hidden cases" in readme
    assert f"public cases: {public_max}/{public_max}; {course_line(5, 3)}" in readme
    assert f"The grade over all 5 cases ({config.POINTS_PER_CASE * 5} points)" in readme
    assert f"C needs at least {config.POINTS_PER_CASE * 5} (every point)" in readme
    assert f"E needs at least {config.E_POINTS * 5} (every E point)" in readme
    assert "runs on the 3 noisy cases (1 public, 2 hidden)" in readme

    with zipfile.ZipFile(report.path) as opened:
        opened.extractall(tmp_path / "unzipped")
    kit = tmp_path / "unzipped" / KIT
    assert not (kit / "testcases" / "hidden").exists() and (kit / "mapkit" / "grader" / "course_cases.py").is_file()
    # The kit's grader is this one's copy (test_student_kit runs it as make test does); here it reads the kit's cases.
    assert grade(STUB, "--testcases", kit / "testcases", "--suite", "public") == 0
    assert f"public cases: 0/{public_max}; {course_line(5, 3)}" in capsys.readouterr().out


@pytest.mark.slow
def test_the_shipped_kit_counts_are_the_repositorys(shipped_kit: Callable[[str, str], Path]) -> None:
    with zipfile.ZipFile(shipped_kit("given", "course")) as opened:
        text = opened.read(f"{KIT}/{COURSE_CASES_FILE}").decode("utf-8")
    wanted = {suite: count_cases(TESTCASES / suite) for suite in config.HIDDEN_SUITES}
    assert parse_course_cases(text, COURSE_CASES_FILE) == wanted


# --- the documents quote the shipped case set's numbers -----------------------------------------------------------


def shipped_numbers() -> dict[str, int]:
    public, hidden = count_cases(TESTCASES / "public"), count_cases(TESTCASES / "hidden")
    cases = public + hidden
    return {
        "public": public,
        "hidden": hidden,
        "cases": cases,
        "noisy": sum(count_cases(TESTCASES / suite) for suite in config.NOISE_SUITES),
        "public_max": config.POINTS_PER_CASE * public,
        "max": config.POINTS_PER_CASE * cases,
        "e_total": config.E_POINTS * cases,
    }


def one_line(path: Path) -> str:
    """The document's text with every run of white space one space, so a sentence may wrap anywhere."""
    return " ".join(path.read_text(encoding="utf-8").split())


def test_kattis_readme_and_statement_state_the_rules_not_the_totals() -> None:
    kattis = one_line(REPO / "mapkit" / "kattis" / "README.md")
    n = shipped_numbers()
    for total in (n["max"], n["e_total"]):
        assert not re.search(rf"\b{total}\b", kattis), f"mapkit/kattis/README.md quotes {total}: name the rule instead"
    assert "every point, `POINTS_PER_CASE` per case" in kattis and "every E point, `E_POINTS` per case" in kattis
    statement = (REPO / "mapkit" / "kattis" / "templates" / "problem.en.tex").read_text(encoding="utf-8")
    assert "{{GRADE_RULES}}" in statement and not re.search(r"\d+ (points|more)", statement)

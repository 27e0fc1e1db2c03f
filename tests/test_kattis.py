"""The Kattis problem package: its input and report formats, its validator, the real package, and verifyproblem."""

from __future__ import annotations

import importlib.util
import io
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from grader_cases import reference_variant, small_records, write_case, write_suite

from conftest import REFERENCE, REPO, STUB
from mapkit.core.case import load_case
from mapkit.core.course_log import write_log
from mapkit.core.run_facts import encode_phase
from mapkit.grader import config
from mapkit.grader.judge.suite import load_cases
from mapkit.kattis.case_input import CaseInputError, format_case_input, params_line, parse_case_input
from mapkit.kattis.judging import expected_from_answer
from mapkit.kattis.main import report_run
from mapkit.kattis.output_validator import REPORT_START, validate
from mapkit.kattis.report_text import MAGIC, ReportError, report_frames, report_text
from mapkit.shipping.errors import BuildError
from mapkit.shipping.kattis_build import build_package, grade_rules_text, main
from mapkit.shipping.kattis_cases import ACCEPTED_SOLUTION

# Every submission but the readable model answer, which alone would take over a minute of CPU
# on the course's cases; test_fast_and_readable_references_write_the_same_report covers it.
QUICK_SUBMISSIONS = "accepted/fast_reference|partially_accepted|wrong_answer"
FULL, E_ONLY = config.POINTS_PER_CASE, config.E_POINTS  # one case's every point, and its E points alone
CHECKED_PARTS = ["config", "data", "validators", "graders", "submissions"]


def report_of(case_dir: Path, submission: Path) -> str:
    [case] = load_cases([case_dir])
    stream = io.StringIO()
    report_run(case.case, submission.resolve(), stream)
    return stream.getvalue()


@pytest.fixture(scope="module")
def small_case(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_case(tmp_path_factory.mktemp("kattis_case") / "turning", small_records(6))


# verifyproblem's cases: a public case (a sample and a secret case) and the longest hidden one, which sets the
# time limit. The build runs the accepted solution and the validators on every case of testcases/ itself
# (``package``); verifyproblem on these two checks Kattis' side of them in a quarter of the time.
VERIFIED_CASES = ("public/square_room", "hidden/long_office_tour")


@pytest.fixture(scope="module")
def verified_package(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The package built from ``VERIFIED_CASES`` of the repository's own testcases/."""
    root = tmp_path_factory.mktemp("kattis_verified")
    for name in VERIFIED_CASES:
        if not (REPO / "testcases" / name).is_dir():
            pytest.skip(f"testcases/ holds no {name} to build the verified package from")
        shutil.copytree(REPO / "testcases" / name, root / "testcases" / name)
    return build_package(root / "mapping", root / "testcases").path


@pytest.fixture(scope="module")
def package(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The package built from the repository's own testcases/, once for this module."""
    if not (REPO / "testcases" / "hidden").is_dir():
        pytest.skip("testcases/ holds no hidden cases to build the package from")
    return build_package(tmp_path_factory.mktemp("kattis") / "mapping").path


def test_case_input_is_the_parameters_then_the_log(small_case: Path) -> None:
    case = load_case(small_case)
    text = format_case_input(case.params, (small_case / "case.txt").read_text())
    params, records = parse_case_input(text, strict=True)
    assert text.split("\n", 1)[0] == params_line(case.params)
    assert params == case.params and [r.line for r in records] == [r.line for r in case.records]


@pytest.mark.parametrize(
    ("edit", "complaint"),
    [
        (lambda t: t.replace('"width":60', '"width":060', 1), "as JSON"),
        (lambda t: t.replace('"width":60', '"width": 60', 1), "not spelled as params_line writes them"),
        (lambda t: t.replace('"radius":2', '"radius":-2', 1), "'radius' must be a whole number >= 0"),
        (lambda t: t.replace(", odom,", ",  odom,", 1), "(log):1: the log line is not spelled as write_log"),
        (lambda t: t + "\n", "no blank line"),
        (lambda t: t.split("\n", 1)[0] + "\n", "holds no scan"),
    ],
)
def test_case_input_refuses_anything_but_the_canonical_spelling(small_case: Path, edit, complaint: str) -> None:
    case = load_case(small_case)
    text = edit(format_case_input(case.params, (small_case / "case.txt").read_text()))
    with pytest.raises(CaseInputError, match=re.escape(complaint)):
        parse_case_input(text, source="x.in", strict=True)


def test_fast_and_readable_references_write_the_same_report(small_case: Path, tmp_path: Path) -> None:
    wide = write_case(tmp_path / "leaving", small_records(5, shift=1.2))  # beams and the robot leave the map
    for case_dir in (small_case, wide):
        assert report_of(case_dir, ACCEPTED_SOLUTION) == report_of(case_dir, REFERENCE)


def test_answer_holds_the_cases_expected_outputs(small_case: Path) -> None:
    [case] = load_cases([small_case])
    answer = expected_from_answer(report_of(small_case, REFERENCE).encode())
    assert np.array_equal(answer.c_map, case.expected.c_map)
    assert np.array_equal(answer.inflated, case.expected.inflated)
    assert np.array_equal(answer.e_map == -2, case.expected.e_map == -2)
    assert answer.touched_bounds == case.expected.touched_bounds


@pytest.mark.parametrize(
    ("name", "replacements", "points", "message"),
    [
        ("reference", {}, FULL, f"points {FULL} (E {E_ONLY}, C {config.C_POINTS})"),
        ("e_level", {'e_level_only = self.__optional == "E"': "e_level_only = True"}, E_ONLY, "map (C)"),
        (
            "whole_map",
            {
                "min_x = min(x for x, _ in written)": "min_x = 0",
                "max_x = max(x for x, _ in written)": "max_x = grid_map.get_width() - 1",
                "min_y = min(y for _, y in written)": "min_y = 0",
                "max_y = max(y for _, y in written)": "max_y = grid_map.get_height() - 1",
            },
            E_ONLY,
            "the rectangle reaches beyond the cells the reference wrote in this scan",
        ),
        (
            "unsigned_data",
            {"update.data = [grid_map[x, y]": "update.data = [int(grid_map[x, y]) % 256"},
            FULL,
            f"C {config.C_POINTS}",
        ),
        (
            "column_major_data",
            {
                "for y in range(min_y, max_y + 1) for x in range(min_x, max_x + 1)]": (
                    "for x in range(min_x, max_x + 1) for y in range(min_y, max_y + 1)]"
                )
            },
            E_ONLY,
            "data differs from the map after this scan",
        ),
        ("no_inflation", {"return grid_map\n": "return None\n"}, E_ONLY, "inflate_map returned None"),
        ("no_update", {"return grid_map, update": "return grid_map, None"}, E_ONLY, "returned None as the update"),
        (  # a map of another size after every scan: no point at all
            "smaller_map",
            {
                "from local.map_msgs import": "from grid_map import GridMap\nfrom local.map_msgs import",
                "        return grid_map, update": "        return GridMap('odom', 0.05, 9, 9, 0, 0, 0), update",
            },
            0,
            "occupied cells (E): 3600 cells differ",
        ),
    ],
)
def test_validator_scores_as_the_grader(small_case: Path, tmp_path: Path, name, replacements, points, message) -> None:
    submission = reference_variant(tmp_path, f"{name}.py", replacements) if replacements else REFERENCE
    answer = report_of(small_case, REFERENCE)
    got, text = validate(report_of(small_case, submission).encode(), answer.encode())
    assert (got, message in text) == (points, True), text


def test_stub_earns_no_point(small_case: Path) -> None:
    assert validate(report_of(small_case, STUB).encode(), report_of(small_case, REFERENCE).encode())[0] == 0


def first_changed_value_unchanged(frames: bytes) -> bytes:
    """Scan 0's frame with its first changed cell set to unknown, which it was before: a change of nothing."""
    start = frames.index(b'{"t":"scan","i":0,')
    end = frames.index(b"\n", start)
    changed = json.loads(frames[start:end])["changed"]
    at = end + 1 + 4 * changed  # after the header and the changed cells' int32 indices: their values
    return frames[:at] + bytes([255]) + frames[at + 1 :]


@pytest.mark.parametrize(
    ("edit", "complaint"),
    [
        (lambda f: f[: f.index(b'{"t":"done"')], "the report was cut short after 6 of 6 scans"),
        (lambda f: f.replace(b'{"t":"scan","i":1,', b'{"t":"scan","i":2,', 1), "arrived where scan 1 was due"),
        (
            lambda f: f.replace(b'"differing":0,"first":null', b'"differing":null,"first":null', 1),
            "could be compared with the map but was not",
        ),
        (lambda f: f + encode_phase("later"), "a frame came after the run's last frame"),
        (first_changed_value_unchanged, "a 'changed' cell did not change"),
    ],
    ids=["cut_short", "scans_out_of_order", "data_not_compared", "frame_after_the_end", "change_of_nothing"],
)
def test_validator_refuses_a_broken_or_forged_report(small_case: Path, edit, complaint: str) -> None:
    answer = report_of(small_case, REFERENCE).encode()
    forged = report_text(edit(report_frames(answer))).encode()
    points, text = validate(forged, answer)
    assert points == 0 and complaint in text, text


@pytest.mark.parametrize(
    ("edit", "complaint"),
    [
        (lambda t: t[: t.rindex(b"end ")], "cut short"),
        (lambda t: t.replace(b"\n", b"\n!", 2), "not base64"),
        (lambda t: t[: t.rindex(b"end ")] + b"end 3\n", "its last line says otherwise"),
    ],
    ids=["no_end_line", "not_base64", "wrong_length"],
)
def test_validator_refuses_text_that_is_not_a_report(small_case: Path, edit, complaint: str) -> None:
    answer = report_of(small_case, REFERENCE).encode()
    points, text = validate(edit(answer), answer)
    assert points == 0 and complaint in text, text


def test_broken_answer_file_is_a_judge_error(small_case: Path) -> None:
    answer = report_of(small_case, REFERENCE).encode()
    frames = report_frames(answer).replace(b'"differing":0,"first":null', b'"differing":1,"first":[0,5]', 1)
    with pytest.raises(ReportError, match="an answer must change cells in place"):
        validate(answer, report_text(frames).encode())


def test_quick_junk_check_agrees_with_the_format() -> None:
    assert MAGIC == REPORT_START


@pytest.mark.slow
def test_package_layout(package: Path) -> None:
    public = sorted(p.name for p in (REPO / "testcases/public").iterdir() if (p / "case.txt").is_file())
    hidden = sorted(p.name for p in (REPO / "testcases/hidden").iterdir() if (p / "case.txt").is_file())
    assert sorted(p.stem for p in (package / "data/sample").glob("*.in")) == [f"{name}_start" for name in public]
    assert sorted(p.stem for p in (package / "data/secret").glob("*.in")) == sorted(public + hidden)
    sample = (package / f"data/sample/{public[0]}_start.in").read_text()
    assert (package / f"data/secret/{public[0]}.in").read_text().startswith(sample) and sample.count("\n") == 2
    longest = max(len(line) for path in (package / "data").rglob("*.ans") for line in path.read_text().split("\n"))
    assert longest < 400  # the samples' answers are printed in the statement
    problem = (package / "problem.yaml").read_text()
    assert "type: scoring" in problem and "validation: custom score" in problem
    full_marks = config.POINTS_PER_CASE * (len(public) + len(hidden))
    assert f"range: 0 {full_marks}" in (package / "data/testdata.yaml").read_text()
    include = {str(p.relative_to(package / "include/python3")) for p in (package / "include/python3").rglob("*.py")}
    assert "main.py" in include and "mapping_assignment/runner.py" in include
    assert not any("reference" in path or "expected" in path for path in include)  # no solution beside students' code
    assert not [path for path in include if path.startswith("mapkit/grader/")]  # nor any of the grader's internals
    assert not list(package.rglob("__pycache__"))
    assert json.loads(sample.split("\n", 1)[0])["frame_id"]
    assert (package.parent / "languages.yaml").read_text().count(sys.executable) == 2


def run_packaged_main(package: Path, folder: Path, files: dict[str, str]) -> tuple[subprocess.CompletedProcess, Path]:
    """Run the package's main.py with the quick model answer's files and ``files`` on its smallest case."""
    shutil.copytree(package / "submissions/accepted/fast_reference", folder)
    (folder / "mapping.py").unlink()
    shutil.copytree(package / "include/python3", folder, dirs_exist_ok=True)
    for name, text in files.items():
        (folder / name).write_text(text)
    case = min((package / "data/secret").glob("*.in"), key=lambda p: p.stat().st_size)
    command = [sys.executable, "-B", "-E", "-s", str(folder / "main.py")]
    done = subprocess.run(command, input=case.read_bytes(), capture_output=True, check=False, cwd=folder.parent)
    return done, case


@pytest.mark.slow
def test_packaged_main_keeps_the_students_prints_off_the_report(package: Path, tmp_path: Path) -> None:
    start = "    def update_map(self, grid_map, pose, scan):\n"
    text = ACCEPTED_SOLUTION.read_text().replace(start, start + "        print('hi')\n")
    # Named student.py, not mapping.py: main.py takes the one .py file that defines class Mapping.
    done, case = run_packaged_main(package, tmp_path / "run", {"student.py": text})
    assert done.returncode == 0 and done.stdout == case.with_suffix(".ans").read_bytes()
    assert done.stderr.startswith(b"hi\n")


@pytest.mark.slow
def test_packaged_main_fails_when_the_submission_raises(package: Path, tmp_path: Path) -> None:
    text = STUB.read_text().replace("        return grid_map, update", "        1 / 0")
    done, _ = run_packaged_main(package, tmp_path / "run", {"mapping.py": text})
    assert done.returncode == 1 and b"ZeroDivisionError" in done.stderr and b"update_map on scan 0" in done.stderr


def verifyproblem(package: Path, *args: str) -> str:
    if importlib.util.find_spec("problemtools") is None:
        pytest.skip("problemtools is not installed (pip install problemtools, Python >= 3.11): it checks the package")
    command = [sys.executable, "-m", "problemtools.verifyproblem", "-j", "2", str(package), *args]
    done = subprocess.run(command, capture_output=True, text=True, check=False, cwd=package.parent)
    return done.stdout + done.stderr


@pytest.mark.slow
def test_verifyproblem_passes_with_no_error(verified_package: Path) -> None:
    package = verified_package
    out = verifyproblem(package, "-s", QUICK_SUBMISSIONS, "-p", *CHECKED_PARTS)
    assert re.search(r"mapping tested: 0 errors, \d+ warnings?", out), out
    rows = dict(re.findall(r"^ {3}(\w+) .* (\d+|-) +[\d.]+s *$", out, flags=re.M))
    cases = len(list((package / "data/secret").glob("*.in")))
    every_point, every_e_point = str(config.POINTS_PER_CASE * cases), str(config.E_POINTS * cases)
    wanted = {"fast_reference": every_point, "e_level": every_e_point, "whole_map_update": every_e_point, "stub": "0"}
    assert rows == wanted, out


@pytest.mark.slow
def test_verifyproblem_compiles_the_statement(verified_package: Path) -> None:
    if shutil.which("pdflatex") is None:
        pytest.skip("pdflatex is not installed (Debian: texlive-latex-extra and friends): problem2pdf needs it")
    out = verifyproblem(verified_package, "-p", "statement")
    assert "mapping tested: 0 errors" in out, out


@pytest.mark.slow
def test_failed_build_keeps_the_old_package(tmp_path: Path, capsys) -> None:
    suite = write_suite(tmp_path / "testcases", public=1, hidden=1)
    out = tmp_path / "dist" / "mapping"
    assert main(["--out", str(out), "--testcases", str(suite)]) == 0
    assert f"1 sample and 2 secret cases (max {2 * config.POINTS_PER_CASE} points)" in capsys.readouterr().out
    before = (out / "data/secret/hidden_1.ans").read_bytes()
    write_log(suite / "hidden/hidden_1/case.txt", small_records(4, shift=-0.3))  # expected/ no longer matches
    with pytest.raises(BuildError, match="case hidden_1"):
        build_package(out, suite)
    assert (out / "data/secret/hidden_1.ans").read_bytes() == before
    assert sorted(p.name for p in out.parent.iterdir()) == ["languages.yaml", "mapping"]


@pytest.mark.slow
def test_package_points_and_grades_follow_a_case_set_of_another_size(tmp_path: Path) -> None:
    # 2 public and 3 hidden cases: every total comes from the case set and the grader's config, none is written down.
    suite = write_suite(tmp_path / "testcases", public=2, hidden=3)
    summary = build_package(tmp_path / "dist" / "mapping", suite)
    cases = 5
    assert (len(summary.samples), len(summary.secret), summary.max_score) == (2, cases, config.POINTS_PER_CASE * cases)
    package = summary.path
    assert f"range: 0 {config.POINTS_PER_CASE * cases}\n" in (package / "data/testdata.yaml").read_text()
    secret = (package / "data/secret/testdata.yaml").read_text()
    assert secret.startswith(f"# secret: {cases} cases, 0 to {config.POINTS_PER_CASE * cases} points.")
    assert f"range: 0 {config.POINTS_PER_CASE * 2}\n" in (package / "data/sample/testdata.yaml").read_text()
    statement = (package / "problem_statement/problem.en.tex").read_text()
    assert f"There are {cases} scored test cases, each worth {config.POINTS_PER_CASE} points" in statement
    assert grade_rules_text(cases) in statement and "{{" not in statement
    # The course's rules: C needs every point, E every E point.
    assert f"At least {config.POINTS_PER_CASE * cases} points give grade C" in statement
    assert f"at least {config.E_POINTS * cases} grade E" in statement

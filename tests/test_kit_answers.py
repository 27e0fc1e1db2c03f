"""The student kit must not give the answer away: no working raytrace in the RAYTRACE=stub kit, two hint levels.

Each variant is built once for the whole run (``shipped_kit`` in conftest.py:
``build_kit`` in this process, a few seconds each, shared with the other
test files); the build of a repository copy with a planted raytrace runs
the command line, as ``make student-kit`` does.
"""

from __future__ import annotations

import ast
import json
import shutil
import subprocess
import sys
import textwrap
import zipfile
from collections.abc import Callable
from pathlib import Path

import pytest

from conftest import REFERENCE, REPO, STUB
from mapkit.student_kit.build import PROBE_SEGMENTS
from mapkit.student_kit.hint_levels import COURSE_DOCSTRINGS
from mapkit.student_kit.raytrace_cases import DEFAULT_SEGMENTS, segments
from mapkit.student_kit.raytrace_check import Traversal, parse_segments
from mapkit.student_kit.working_raytrace import candidates, working_raytraces
from mapping_assignment.submission import load_submission, make_mapping

KIT = "mapping_assignment_kit"
STUDENT = f"{KIT}/mapping_assignment/mapping.py"
SEGMENTS_FILE = f"{KIT}/mapping_assignment/raytrace_segments.json"
# The course's traversal written anew, with lines too short for the line check: only running it can find it.
RENAMED_RAYTRACE = """

def cells_on_line(a, b):
    x, y = a
    dx = abs(b[0] - x)
    dy = abs(b[1] - y)
    sx = 1 if b[0] > x else -1
    sy = 1 if b[1] > y else -1
    e = dx - dy
    out = []
    for _ in range(dx + dy):
        out.append((x, y))
        if e > 0:
            x += sx
            e -= 2 * dy
        else:
            if e == 0:
                out.append((x + sx, y))
            y += sy
            e += 2 * dx
    return out
"""
# Rules the course level must state, as the student file words them.
COURSE_RULES = (
    "scan.range_min < scan.ranges[i] < scan.range_max",
    "int() (truncation)",
    "bearing in the map frame first",
    "and only then its cosine and sine",
    "free cells of all the beams of a scan before any of its occupied cells",
    "dx * dx + dy * dy <= self.radius * self.radius",
    "row-major order",
    "empty update",
)
# What only the full level spells out: the formulas of the E level.
FULL_ONLY = ("robot_x + r * cos(bearing)", "x = int((point_x - origin_x) / resolution)", "Step by step:")


def _build(shipped_kit: Callable[[str, str], Path], raytrace: str, hints: str) -> dict[str, bytes]:
    with zipfile.ZipFile(shipped_kit(raytrace, hints)) as opened:
        return {name: opened.read(name) for name in opened.namelist()}


@pytest.fixture(scope="module")
def given_course(shipped_kit: Callable[[str, str], Path]) -> dict[str, bytes]:
    return _build(shipped_kit, "given", "course")


@pytest.fixture(scope="module")
def given_full(shipped_kit: Callable[[str, str], Path]) -> dict[str, bytes]:
    return _build(shipped_kit, "given", "full")


@pytest.fixture(scope="module")
def stub_course(shipped_kit: Callable[[str, str], Path]) -> dict[str, bytes]:
    return _build(shipped_kit, "stub", "course")


@pytest.fixture(scope="module")
def stub_full(shipped_kit: Callable[[str, str], Path]) -> dict[str, bytes]:
    return _build(shipped_kit, "stub", "full")


def _in_kit(files: dict[str, bytes]) -> dict[str, bytes]:
    return {name.removeprefix(f"{KIT}/"): content for name, content in files.items()}


def _traversals(files: dict[str, bytes]) -> list[Traversal]:
    return parse_segments(files[SEGMENTS_FILE].decode("utf-8"), Path(SEGMENTS_FILE))


def _docstring(source: str, name: str) -> str:
    tree = ast.parse(source)
    mapping = next(node for node in tree.body if isinstance(node, ast.ClassDef) and node.name == "Mapping")
    method = next(node for node in mapping.body if isinstance(node, ast.FunctionDef) and node.name == name)
    return ast.get_docstring(method, clean=False) or ""


@pytest.mark.slow
def test_the_stub_kits_check_ships_segments_as_data_with_the_course_cells(stub_course: dict[str, bytes]) -> None:
    check = stub_course[f"{KIT}/mapping_assignment/raytrace_check.py"].decode("utf-8")
    assert "def course_raytrace" not in check and "error = dx - dy" not in check
    assert json.loads(stub_course[SEGMENTS_FILE])["format"].startswith("raytrace segments")
    traversals = _traversals(stub_course)
    assert len(traversals) == DEFAULT_SEGMENTS
    assert [(t.start, t.end) for t in traversals] == segments()
    raytrace = make_mapping(load_submission(REFERENCE), 5).raytrace
    assert all(list(t.expected) == raytrace(t.start, t.end) for t in traversals)


@pytest.mark.slow
def test_no_function_of_either_stub_kit_passes_the_specification(
    stub_course: dict[str, bytes], stub_full: dict[str, bytes]
) -> None:
    for files in (stub_course, stub_full):
        kit = _in_kit(files)
        found = [c for path, text in kit.items() if path.endswith(".py") for c in candidates(path, text.decode())]
        assert len(found) > 50, "the probe must see the kit's two-argument functions"
        assert working_raytraces(kit, _traversals(files)) == []


@pytest.mark.slow
def test_the_probe_finds_a_raytrace_as_function_method_staticmethod_or_classmethod(
    stub_course: dict[str, bytes],
) -> None:
    kit = _in_kit(stub_course)
    method = textwrap.indent(
        RENAMED_RAYTRACE.strip().replace("def cells_on_line(a, b):", "def cells(self, a, b):"), "    "
    )
    planted = RENAMED_RAYTRACE + textwrap.dedent(
        """

        class Walks:
            @staticmethod
            def cells_static(a, b):
                return cells_on_line(a, b)

            @classmethod
            def cells_class(cls, a, b, *more):
                return cells_on_line(a, b)

            def __private(self, a, b):
                return cells_on_line(a, b)

        """
    )
    planted += method + "\n"
    kit["mapkit/grader/outputs/table.py"] += planted.encode("utf-8")
    leaks = working_raytraces(kit, _traversals(stub_course)[: PROBE_SEGMENTS + 5])
    named = sorted(leak.split(": ")[1].partition(" returns ")[0] for leak in leaks)
    assert named == sorted(
        ["cells_on_line", "Walks.cells", "Walks.cells_static", "Walks.cells_class", "Walks.__private"]
    ), leaks
    assert all(leak.startswith("mapkit/grader/outputs/table.py:") and "working raytrace" in leak for leak in leaks)


@pytest.mark.slow
def test_the_probe_survives_a_function_that_never_returns(stub_course: dict[str, bytes]) -> None:
    kit = _in_kit(stub_course)
    kit["mapkit/grader/outputs/table.py"] += b"\n\ndef spins(a, b):\n    while True:\n        pass\n"
    assert working_raytraces(kit, _traversals(stub_course)[:3]) == []


def _repository_copy(tmp_path: Path) -> Path:
    copy = tmp_path / "repo"
    ignore = shutil.ignore_patterns("__pycache__")
    for folder in ("mapping_assignment", "mapkit", "testcases"):
        shutil.copytree(REPO / folder, copy / folder, ignore=ignore)
    return copy


@pytest.mark.slow
def test_build_refuses_a_renamed_raytrace_naming_file_and_function(tmp_path: Path) -> None:
    repo = _repository_copy(tmp_path)
    feedback = repo / "mapkit" / "grader" / "outputs" / "feedback.py"
    original = feedback.read_text(encoding="utf-8")
    feedback.write_text(original + RENAMED_RAYTRACE, encoding="utf-8")
    line = len(original.splitlines()) + 3  # RENAMED_RAYTRACE begins with two empty lines
    # The check's own traversal of before, under its old name, is caught as well.
    check = repo / "mapkit" / "student_kit" / "raytrace_check.py"
    check.write_text(
        check.read_text(encoding="utf-8") + RENAMED_RAYTRACE.replace("cells_on_line", "course_raytrace"),
        encoding="utf-8",
    )
    out = tmp_path / "kit.zip"
    command = [
        sys.executable,
        "-m",
        "mapkit.student_kit.build",
        "--raytrace",
        "stub",
        "--repo",
        str(repo),
        "--out",
        str(out),
    ]
    finished = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=300, check=False)
    assert finished.returncode == 1, finished.stdout + finished.stderr
    assert f"mapkit/grader/outputs/feedback.py:{line}: cells_on_line returns the course's cells" in finished.stderr
    assert "mapping_assignment/raytrace_check.py:" in finished.stderr and ": course_raytrace returns" in finished.stderr
    assert "the RAYTRACE=stub kit must not ship one" in finished.stderr
    assert not out.exists()


@pytest.mark.slow
def test_course_hints_keep_the_course_wording_and_state_the_grading_rules(
    given_course: dict[str, bytes], stub_course: dict[str, bytes]
) -> None:
    for files in (given_course, stub_course):
        student = files[STUDENT].decode("utf-8")
        update = " ".join(_docstring(student, "update_map").split())
        inflate = " ".join(_docstring(student, "inflate_map").split())
        assert "For E: Update the grid_map with self.occupied_space." in update
        assert "Use the raytracing function found in this file" in update
        assert "Make sure to not overwrite something that you do not want to." in inflate
        for rule in COURSE_RULES:
            assert rule in update + inflate, rule
        for formula in FULL_ONLY:
            assert formula not in _docstring(student, "update_map") + _docstring(student, "inflate_map"), formula
        assert "You should use:" not in student  # the course's separate lists are one text now
        readme = files[f"{KIT}/README.md"].decode("utf-8")
        assert "**course** level" in readme and "**full** level" not in readme and "@@" not in readme
        assert "`int()`, which truncates" in readme and "row-major" in readme


@pytest.mark.slow
def test_full_hints_ship_the_repositorys_step_by_step_text(
    given_full: dict[str, bytes], stub_full: dict[str, bytes]
) -> None:
    assert given_full[STUDENT] == STUB.read_bytes()
    stub = stub_full[STUDENT].decode("utf-8")
    assert all(formula in stub for formula in FULL_ONLY) and "raise NotImplementedError(" in stub
    for files in (given_full, stub_full):
        readme = files[f"{KIT}/README.md"].decode("utf-8")
        assert "**full** level" in readme and "**course** level" not in readme and "@@" not in readme
        assert "one list of seven steps" in readme


@pytest.mark.slow
def test_the_course_texts_are_the_only_difference_between_the_levels(
    given_course: dict[str, bytes], given_full: dict[str, bytes]
) -> None:
    course, full = given_course[STUDENT].decode("utf-8"), given_full[STUDENT].decode("utf-8")
    for name, text in COURSE_DOCSTRINGS.items():
        assert ast.get_docstring(ast.parse(f'def f():\n    """{text}"""\n').body[0]) == text  # type: ignore[arg-type]
        assert _docstring(course, name) != _docstring(full, name)
    for name in ("raytrace", "add_to_map", "get_yaw", "is_in_bounds"):
        assert _docstring(course, name) == _docstring(full, name)
    assert "6 cells, not 4" in _docstring(full, "raytrace")
    assert {n for n in given_course if n != STUDENT} == {n for n in given_full if n != STUDENT}


def test_make_student_kit_passes_hints_to_the_build() -> None:
    finished = subprocess.run(
        ["make", "-n", "-C", str(REPO), "student-kit", "HINTS=full", "RAYTRACE=stub"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert finished.returncode == 0, finished.stderr
    assert "-m mapkit.student_kit.build --raytrace stub --hints full" in finished.stdout

"""The Gradescope autograder: the zip's contents and bytes, and run_autograder on a folder laid out like /autograder."""

from __future__ import annotations

import contextlib
import io
import json
import os
import secrets
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import pytest

from conftest import REPO, STUB
from mapkit.grader import config
from mapkit.grader.sandbox_check.probes import LEAK_PROBE, PROBE_STUB
from mapkit.gradescope import build
from mapkit.gradescope.autograde import SubmissionProblem, find_mapping_file
from mapkit.gradescope.build import build_autograder
from mapkit.shipping.errors import BuildError

RUN_TIMEOUT_S = 300  # a hung autograder fails the test instead of hanging CI
TEST_KEYS = {"name", "score", "max_score", "visibility", "output"}
VISIBILITIES = {"visible", "hidden", "after_due_date", "after_published"}

# A correct course-API solution, bit for bit the readable reference (tests/test_mistake_catalogue.py) and
# quick: sent as two files, its class in a module of its own that mapping.py imports.
MODEL_STUDENT = REPO / "mapkit" / "reference" / "vectorized_mapping.py"

SLEEPING_MAPPING = """\
import time


class Mapping:
    def __init__(self, unknown_space, free_space, c_space, occupied_space, radius, optional=None):
        pass

    def update_map(self, grid_map, pose, scan):
        time.sleep(600)

    def inflate_map(self, grid_map):
        return grid_map
"""


@pytest.fixture(scope="module")
def autograder_zip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_autograder(tmp_path_factory.mktemp("dist") / "gradescope_autograder.zip").path


def unpack(archive: Path, destination: Path) -> None:
    """Unzip as Gradescope does, modes included (zipfile alone drops them)."""
    with zipfile.ZipFile(archive) as opened:
        for info in opened.infolist():
            target = Path(opened.extract(info, destination))
            target.chmod((info.external_attr >> 16) & 0o777)


@pytest.fixture
def root(autograder_zip: Path, tmp_path: Path) -> Path:
    """A folder laid out like /autograder: source/ (the unzipped zip), submission/ (empty), results/."""
    root = tmp_path / "autograder"
    unpack(autograder_zip, root / "source")
    (root / "submission").mkdir()
    (root / "results").mkdir()
    return root


def run_autograder(root: Path, **variables: str) -> tuple[dict[str, Any], str]:
    """Run source/run_autograder on ``root``; results.json's document and what it printed."""
    environment = {key: value for key, value in os.environ.items() if not key.startswith("AUTOGRADER_")}
    environment.update({"AUTOGRADER_ROOT": str(root), "AUTOGRADER_PYTHON": sys.executable, **variables})
    finished = subprocess.run(
        [str(root / "source" / "run_autograder")],
        cwd=root,
        env=environment,
        capture_output=True,
        text=True,
        timeout=RUN_TIMEOUT_S,
        check=False,
    )
    assert finished.returncode == 0, finished.stdout + finished.stderr
    document = json.loads((root / "results" / "results.json").read_text())
    check_shape(document)
    return document, finished.stdout


def check_shape(document: dict[str, Any]) -> None:
    """The fields Gradescope's specification documents, with their types."""
    assert {"score", "tests", "visibility", "stdout_visibility"} <= set(document)
    assert isinstance(document["score"], int | float)
    assert document["visibility"] in VISIBILITIES and document["stdout_visibility"] in VISIBILITIES
    for test in document["tests"]:
        assert TEST_KEYS <= set(test), test
        assert isinstance(test["score"], int | float) and isinstance(test["max_score"], int | float)
        assert test["visibility"] in VISIBILITIES and isinstance(test["output"], str)
        assert test.get("status", "passed") in ("passed", "failed")


def case_names(suite: str) -> list[str]:
    return sorted(path.name for path in (REPO / "testcases" / suite).iterdir() if path.is_dir())


def expected_test_names() -> list[str]:
    return [f"{name} ({level})" for name in case_names("public") + case_names("hidden") for level in ("E", "C")]


def failure_test(document: dict[str, Any]) -> dict[str, Any]:
    assert document["score"] == 0 and len(document["tests"]) == 1
    test = document["tests"][0]
    assert (test["name"], test["visibility"], test["status"]) == ("Autograder", "visible", "failed")
    return test


# --- the zip -----------------------------------------------------------------


@pytest.mark.slow
def test_zip_has_both_scripts_executable_at_its_top_level(autograder_zip: Path) -> None:
    with zipfile.ZipFile(autograder_zip) as opened:
        infos = {info.filename: info for info in opened.infolist()}
    for name in ("setup.sh", "run_autograder"):
        assert (infos[name].external_attr >> 16) & 0o777 == 0o755, name
    assert all((info.external_attr >> 16) & 0o777 == 0o644 for name, info in infos.items() if "/" in name)
    assert infos["requirements.txt"].file_size > 0
    assert {"mapkit/grader/sandbox/child.py", "mapkit/gradescope/autograde.py", "mapping_assignment/runner.py"} <= set(
        infos
    )


@pytest.mark.slow
def test_zip_leaves_out_the_reference_solutions_and_the_builder(autograder_zip: Path) -> None:
    with zipfile.ZipFile(autograder_zip) as opened:
        names = opened.namelist()
    assert not [name for name in names if name.startswith("mapkit/reference") or "fast_reference" in name]
    assert "mapkit/reference/counting.py" not in names
    assert "mapkit/gradescope/build.py" not in names and not [name for name in names if "__pycache__" in name]
    assert not [name for name in names if name.startswith(("tests/", "scripts/"))]


@pytest.mark.slow
def test_zip_holds_every_case_file_of_both_suites(autograder_zip: Path) -> None:
    with zipfile.ZipFile(autograder_zip) as opened:
        zipped = {name: opened.read(name) for name in opened.namelist() if name.startswith("testcases/")}
    on_disk = {
        path.relative_to(REPO).as_posix(): path.read_bytes()
        for suite in ("public", "hidden")
        for path in (REPO / "testcases" / suite).rglob("*")
        if path.is_file()
    }
    assert zipped == on_disk
    assert any(name.endswith("/expected/touched_bounds.json") and "/hidden/" in name for name in zipped)


@pytest.fixture(scope="module")
def command_build(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """A second build, by the build command: the zip it wrote and what it printed."""
    out = tmp_path_factory.mktemp("command") / "out" / "gradescope_autograder.zip"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert build.main(["--out", str(out)]) == 0
    return out, printed.getvalue()


@pytest.mark.slow
def test_zip_bytes_are_the_same_on_every_build(autograder_zip: Path, command_build: tuple[Path, str]) -> None:
    again, _ = command_build
    assert again.read_bytes() == autograder_zip.read_bytes()
    with zipfile.ZipFile(again) as opened:
        names = opened.namelist()
        assert {info.date_time for info in opened.infolist()} == {(1980, 1, 1, 0, 0, 0)}
    assert names == sorted(names)


def test_build_without_expected_outputs_fails_and_leaves_no_zip(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    shutil.copytree(
        REPO / "mapkit" / "gradescope", repo / "mapkit" / "gradescope", ignore=shutil.ignore_patterns("__pycache__")
    )
    for package in ("mapping_assignment", "mapkit", "mapkit/grader"):
        (repo / package).mkdir(exist_ok=True)
        (repo / package / "__init__.py").write_text("")
    for suite in ("public", "hidden"):
        (repo / "testcases" / suite / "room").mkdir(parents=True)
        (repo / "testcases" / suite / "room" / "case.txt").write_text("")
    out = tmp_path / "dist" / "autograder.zip"
    with pytest.raises(BuildError, match=r"public/room: missing expected/e_map\.png.*run make testcases"):
        build_autograder(out, repo)
    assert not out.exists()


@pytest.mark.slow
def test_build_command_writes_the_zip_and_says_what_it_holds(command_build: tuple[Path, str]) -> None:
    out, printed = command_build
    assert zipfile.is_zipfile(out)
    assert f"wrote {out}" in printed


def test_zip_requirements_pin_the_runtime_packages_as_constraints_txt_does(autograder_zip: Path) -> None:
    with zipfile.ZipFile(autograder_zip) as opened:
        shipped = opened.read("requirements.txt").decode("utf-8")
    assert shipped == build.requirements_text()
    pinned = [line for line in shipped.splitlines() if not line.startswith("#")]
    assert pinned and all("==" in line for line in pinned)
    assert {build.normalized_name(line.split("==")[0]) for line in pinned} == {"numpy", "pillow"}


# --- finding the submission -----------------------------------------------------


def test_mapping_py_in_a_single_folder_is_found(tmp_path: Path) -> None:
    (tmp_path / "sub" / "mapping_assignment").mkdir(parents=True)
    (tmp_path / "sub" / "mapping_assignment" / "mapping.py").write_text("")
    (tmp_path / "sub" / "__MACOSX").mkdir()
    (tmp_path / "sub" / "__MACOSX" / "mapping.py").write_text("")
    assert find_mapping_file(tmp_path / "sub") == tmp_path / "sub" / "mapping_assignment" / "mapping.py"


def test_two_mapping_py_files_are_refused_by_name(tmp_path: Path) -> None:
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "mapping.py").write_text("")
    with pytest.raises(SubmissionProblem, match=r"2 files named mapping\.py \(a/mapping\.py, b/mapping\.py\)"):
        find_mapping_file(tmp_path)


def test_symbolic_link_is_no_mapping_py(tmp_path: Path) -> None:
    (tmp_path / "mapping.py").symlink_to(STUB)
    with pytest.raises(SubmissionProblem, match=r"mapping\.py is a symbolic link"):
        find_mapping_file(tmp_path)


# --- run_autograder ------------------------------------------------------------


@pytest.mark.slow
def test_stub_scores_zero_with_a_test_per_case_and_level(root: Path) -> None:
    shutil.copy(STUB, root / "submission" / "mapping.py")
    document, printed = run_autograder(root)
    assert f"grader from {root / 'source' / 'mapkit' / 'grader'}" in printed
    assert document["score"] == 0 and document["stdout_visibility"] == "hidden"
    assert [test["name"] for test in document["tests"]] == expected_test_names()
    hidden = {f"{name} ({level})" for name in case_names("hidden") for level in ("E", "C")}
    for test in document["tests"]:
        assert test["score"] == 0 and test["status"] == "failed"
        assert test["max_score"] == (config.E_POINTS if test["name"].endswith("(E)") else config.C_POINTS)
        assert test["visibility"] == ("after_published" if test["name"] in hidden else "visible")
        if test["name"] in hidden:
            assert "cells differ" not in test["output"] and "hidden case" in test["output"]
    public_c = document["tests"][1]
    assert "the final map, cell for cell: failed" in public_c["output"] and "cells differ" in public_c["output"]


@pytest.mark.slow
def test_fast_correct_solution_scores_every_point(root: Path) -> None:
    shutil.copy(MODEL_STUDENT, root / "submission" / "model_mapping.py")
    (root / "submission" / "mapping.py").write_text("from model_mapping import Mapping  # noqa: F401\n")
    document, printed = run_autograder(root)
    full_marks = config.POINTS_PER_CASE * len(case_names("public") + case_names("hidden"))
    assert document["score"] == full_marks, printed
    assert [test["name"] for test in document["tests"]] == expected_test_names()
    assert all(test["status"] == "passed" and test["score"] == test["max_score"] for test in document["tests"])
    assert f"Total {full_marks}/{full_marks} points: grade C." in document["output"]


@pytest.mark.slow
def test_syntax_error_is_one_visible_failure_with_its_line(root: Path) -> None:
    (root / "submission" / "mapping.py").write_text("class Mapping:\n    def update_map(self\n")
    document, _ = run_autograder(root)
    test = failure_test(document)
    assert "mapping.py, line 2: SyntaxError" in test["output"]
    assert "fix what the test below says" in document["output"]


@pytest.mark.slow
def test_missing_mapping_py_is_one_visible_failure_naming_what_was_sent(root: Path) -> None:
    (root / "submission" / "notes.txt").write_text("I ran out of time\n")
    document, _ = run_autograder(root)
    assert "has no mapping.py (it holds: notes.txt)" in failure_test(document)["output"]


@pytest.mark.slow
def test_corrupted_case_is_a_visible_grader_failure(root: Path) -> None:
    shutil.copy(STUB, root / "submission" / "mapping.py")
    hidden_case = case_names("hidden")[0]
    (root / "source" / "testcases" / "hidden" / hidden_case / "expected" / "touched_bounds.json").write_text("{")
    document, printed = run_autograder(root)
    test = failure_test(document)
    assert "The grader failed" in test["output"] and hidden_case not in test["output"]
    assert "course staff will look into it" in document["output"]
    assert hidden_case in printed  # the staff's log names the case


@pytest.mark.slow
def test_python_that_cannot_start_still_leaves_a_visible_failure(root: Path) -> None:
    shutil.copy(STUB, root / "submission" / "mapping.py")
    document, printed = run_autograder(root, AUTOGRADER_PYTHON=str(root / "no-such-python"))
    assert "could not start" in failure_test(document)["output"]
    assert "wrote no results.json" in printed


@pytest.mark.slow
def test_time_budget_stops_a_sleeping_submission_and_still_writes_every_test(root: Path) -> None:
    (root / "submission" / "mapping.py").write_text(SLEEPING_MAPPING)
    document, _ = run_autograder(root, AUTOGRADER_TIME_BUDGET="2")
    assert document["score"] == 0 and [test["name"] for test in document["tests"]] == expected_test_names()
    assert "autograder's 2 s for all cases ran out" in document["tests"][0]["output"]


@pytest.mark.slow
@pytest.mark.skipif(os.geteuid() != 0, reason="the dedicated-uid mode needs root")
def test_without_namespaces_each_run_has_a_dedicated_uid_and_the_hidden_cases_stay_unreadable(root: Path) -> None:
    """A container that refuses bubblewrap its namespaces, as $GRADER_SANDBOX forces here: file permissions."""
    (root / "submission" / "mapping.py").write_text(
        STUB.read_text() + f"\ntry:\n    open({str(root / 'source' / 'testcases' / 'hidden')!r} + '/x')\n"
        "except PermissionError:\n    print('hidden cases: permission denied')\nexcept OSError:\n    print('hidden!')\n"
    )
    environment = {key: value for key, value in os.environ.items() if not key.startswith("AUTOGRADER_")}
    environment.update(AUTOGRADER_ROOT=str(root), AUTOGRADER_PYTHON=sys.executable, GRADER_SANDBOX="dedicated-uid")
    finished = subprocess.run(
        [str(root / "source" / "run_autograder")],
        env=environment,
        capture_output=True,
        text=True,
        timeout=RUN_TIMEOUT_S,
        check=False,
    )
    assert "sandbox: dedicated-uid" in finished.stdout, finished.stdout + finished.stderr
    document = json.loads((root / "results" / "results.json").read_text())
    check_shape(document)
    assert len(document["tests"]) == 16
    assert "hidden cases: permission denied" in document["tests"][0]["output"]
    assert document["extra_data"]["sandbox"]["mode"] == "dedicated-uid"


DOCKER_BWRAP = """#!/bin/sh
echo "bwrap: No permissions to creating new namespace, likely because the kernel does not allow" \\
    "non-privileged user namespaces." >&2
exit 1
"""


@pytest.mark.slow
@pytest.mark.skipif(os.geteuid() != 0, reason="the dedicated-uid fallback needs root")
def test_where_bubblewrap_fails_as_in_docker_no_hidden_byte_reaches_a_visible_test(root: Path, tmp_path: Path) -> None:
    """The hidden runs push their case through the keyrings, /tmp, /dev/shm and the counters; public runs look."""
    fake = tmp_path / "docker_bin"
    fake.mkdir()
    (fake / "bwrap").write_text(DOCKER_BWRAP)
    (fake / "bwrap").chmod(0o755)
    marker = f"leak-{secrets.token_hex(6)}"
    hidden = case_names("hidden")
    (root / "submission" / "mapping.py").write_text(LEAK_PROBE.format(marker=marker, hidden=hidden) + PROBE_STUB)
    try:
        document, printed = run_autograder(root, PATH=f"{fake}:{os.environ.get('PATH', '/usr/bin:/bin')}")
    finally:
        for folder in ("/tmp", "/var/tmp", "/dev/shm"):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(os.path.join(folder, marker))
    assert "sandbox: dedicated-uid (bubblewrap cannot start a jail here" in printed, printed
    assert "LOOKED" in printed  # the staff's table: the public runs looked, and the hidden ones pushed
    shown_to_students = [document["output"], *(test["output"] for test in document["tests"])]
    visible = [test["output"] for test in document["tests"] if test["visibility"] == "visible"]
    assert any("LOOKED" in text for text in visible)
    for text in shown_to_students:
        assert marker not in text and "GOT" not in text
        assert not any(name in text for name in hidden), text

"""The README's commands are the contract: each is run here or by the test named for it."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO
from mapkit.core.cells import FREE, OCCUPIED
from mapkit.grader.config import POINTS_PER_CASE
from mapping_assignment.nav2_map import save_map
from scripts.simulate.map_server import load_map_server_map

README = REPO / "README.md"
PUBLIC_CASES = sum(1 for path in (REPO / "testcases" / "public").iterdir() if (path / "case.txt").is_file())
HIDDEN_CASES = sum(1 for path in (REPO / "testcases" / "hidden").iterdir() if (path / "case.txt").is_file())
PUBLIC_MAX = POINTS_PER_CASE * PUBLIC_CASES
PY = sys.executable

# Commands run by another test: (that test, the code it calls, which is what the Makefile target runs too).
COVERED_ELSEWHERE = {
    "make check": (".ci/run", "make check", "-m pytest"),
    "make grade": ("tests/test_grader_cli.py", "from mapkit.grader.cli import main", "-m mapkit.grader grade"),
    "make testcases": ("tests/test_testcases.py", "from scripts.make_testcases import", "-m scripts.make_testcases"),
    "make student-kit": (
        "tests/test_student_kit.py",
        '"-m", "mapkit.student_kit.build"',
        "-m mapkit.student_kit.build",
    ),
    "make gradescope": (
        "tests/test_gradescope.py",
        "from mapkit.gradescope.build import",
        "-m mapkit.gradescope.build",
    ),
    "make kattis": (
        "tests/test_kattis.py",
        "from mapkit.shipping.kattis_build import",
        "-m mapkit.shipping.kattis_build",
    ),
    "make kattis-check": ("tests/test_kattis.py", '"problemtools.verifyproblem"', "-m problemtools.verifyproblem"),
    "make bench": ("tests/test_bench.py", "from bench.run import main", "-m bench.run"),
    "make audit": ("tests/test_audit.py", 'main(["audit"', "-m mapkit.grader audit"),
    "make new-term": ("tests/test_new_term.py", "from scripts.new_term import", "-m scripts.new_term"),
    "make case": ("tests/test_make_case.py", "from scripts.make_case import", "-m scripts.make_case"),
    # Installing a new term's set: the command new_term prints, which its test checks.
    "rm -rf": ("tests/test_new_term.py", "install: rm -rf", ""),
    "sudo apt": (".ci/run", "apt-get install", ""),
}


def make_recipe(target: str) -> str:
    """The recipe lines of ``target`` in the Makefile, and of the targets it depends on."""
    text = (REPO / "Makefile").read_text(encoding="utf-8")
    match = re.search(rf"^{re.escape(target)}:([^\n]*)\n((?:\t[^\n]*\n)*)", text, flags=re.M)
    assert match, f"the Makefile has no target {target}"
    recipe = match.group(2)
    for dependency in match.group(1).split():
        if not dependency.startswith("$"):
            recipe += make_recipe(dependency)
    return recipe


def readme_commands() -> list[str]:
    """Every command of the README's ``sh`` blocks, without comments, continuation lines joined."""
    commands = []
    for block in re.findall(r"```sh\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S):
        text = re.sub(r"\n\s+(?=\[|-)", " ", block)  # an option list continued on the next line
        for line in text.splitlines():
            command = line.split("  #")[0].strip()
            if command:
                commands.append(command)
    return commands


def run(command: str, cwd=REPO) -> subprocess.CompletedProcess[str]:
    words = shlex.split(command.replace(".venv/bin/python", PY))
    # scripts/ is imported from the checkout, never installed: run elsewhere, the command finds it there.
    environment = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(words, cwd=cwd, env=environment, capture_output=True, text=True, timeout=300, check=False)


def test_every_readme_command_is_run_here_or_covered():
    for command in readme_commands():
        words = command.split()
        key = " ".join(words[:2])
        if key in COVERED_ELSEWHERE:
            test, calls, recipe = COVERED_ELSEWHERE[key]
            assert calls in (REPO / test).read_text(encoding="utf-8"), f"{test} no longer runs what {command} runs"
            if words[0] == "make":
                assert recipe in make_recipe(words[1]), f"make {words[1]} no longer runs {recipe}"
        else:
            assert command in RUN_HERE or command in ROS_SIDE or command.split(" [")[0] in DOCUMENTED_SYNTAX, command


RUN_HERE = [
    "make test",
    "make run",
    "make run CASE=testcases/public/odd_ranges_half_turn",
    ".venv/bin/python -m mapkit.grader grade mapping_assignment/mapping.py --suite public --feedback feedback",
    ".venv/bin/python -m scripts.simulate office -o run.txt --bag run.bag --seed 7",
    ".venv/bin/python -m scripts.bag2txt run.bag -o run2.txt",
    ".venv/bin/python -m mapkit.grader sandbox-check",
    "make run BAG=1 SAVE_MAP=1",
    ".venv/bin/python -m mapping_assignment testcases/public/square_room --bag run.bag",
    '.venv/bin/python -m scripts.simulate lab.yaml --waypoints="0,0 1,0.5" -o lab.txt',
    ".venv/bin/python -m mapkit.grader grade mapping_assignment/mapping.py --suite noise --feedback feedback",
]
# Commands for a machine with ROS 2, which this one cannot run: each opens the file named here, which
# test_readme_make_run_writes_the_files_ros_opens checks that `make run BAG=1 SAVE_MAP=1` writes.
ROS_SIDE = {
    "ros2 bag play maps/square_room/run": "maps/square_room/run/metadata.yaml",
    "ros2 run nav2_map_server map_server --ros-args -p yaml_filename:=maps/square_room/map.yaml": (
        "maps/square_room/map.yaml"
    ),
}
# Usage lines that show a command's options rather than one to type.
DOCUMENTED_SYNTAX = {".venv/bin/python -m mapkit.grader grade SUBMISSION..."}


@pytest.mark.parametrize("case", ["square_room", "odd_ranges_half_turn"])
def test_readme_make_run_draws_the_maps(case):
    command = "make run" if case == "square_room" else f"make run CASE=testcases/public/{case}"
    finished = run(command)
    assert finished.returncode == 0, finished.stderr
    assert f"maps in maps/{case}/" in finished.stdout
    assert (REPO / "maps" / case / "map.png").is_file()


def test_readme_sandbox_check_passes_here():
    finished = run(RUN_HERE[6])
    assert finished.returncode == 0, finished.stdout + finished.stderr
    assert "0 fail" in finished.stdout and "mode " in finished.stdout


def test_readme_make_test_grades_the_stub_on_the_public_cases():
    finished = run("make test")
    assert finished.returncode == 0, finished.stderr
    assert f"0/{PUBLIC_MAX}" in finished.stdout and "square_room" in finished.stdout


def test_readme_grade_with_feedback_on_the_stub(tmp_path):
    command = RUN_HERE[3].replace("--feedback feedback", f"--feedback {tmp_path / 'feedback'}")
    finished = run(command)
    assert finished.returncode == 0, finished.stderr
    course = f"the course grades {PUBLIC_CASES + HIDDEN_CASES} cases, {HIDDEN_CASES} of them hidden"
    assert f"public cases: 0/{PUBLIC_MAX}; {course}" in finished.stdout
    assert "grade F" not in finished.stdout  # the public cases alone are no grade
    folder = tmp_path / "feedback" / "mapping_assignment" / "square_room"
    assert (folder / "map_difference.png").is_file() and (folder / "map_difference_zoom.png").is_file()


def test_readme_simulate_then_bag2txt_gives_the_same_log(tmp_path):
    for command in RUN_HERE[4:6]:
        finished = run(command, cwd=tmp_path)
        assert finished.returncode == 0, finished.stderr
    assert (tmp_path / "run.txt").read_bytes() == (tmp_path / "run2.txt").read_bytes()


def test_readme_make_run_writes_the_files_ros_opens():
    for path in ROS_SIDE.values():
        (REPO / path).unlink(missing_ok=True)
    finished = run(RUN_HERE[7])
    assert finished.returncode == 0, finished.stderr
    assert "ROS 2 bag (mcap): maps/square_room/run (" in finished.stdout
    for command, path in ROS_SIDE.items():
        assert (REPO / path).is_file(), command
    assert (REPO / "maps" / "square_room" / "run" / "run.mcap").is_file()
    assert load_map_server_map(REPO / "maps" / "square_room" / "map.yaml").cells.shape == (300, 300)


def test_readme_ros1_bag_of_a_run(tmp_path):
    finished = run(RUN_HERE[8].replace("run.bag", str(tmp_path / "run.bag")))
    assert finished.returncode == 0, finished.stderr
    assert f"ROS 1 bag: {tmp_path / 'run.bag'} (" in finished.stdout
    assert (tmp_path / "run.bag").read_bytes().startswith(b"#ROSBAG V2.0\n")


def test_readme_simulate_in_a_map_server_map(tmp_path):
    room = np.full((60, 60), OCCUPIED, dtype=np.int8)
    room[1:-1, 1:-1] = FREE
    save_map(tmp_path / "lab", room, 0.05, (-1.0, -1.0, 0.0))
    finished = run(RUN_HERE[9], cwd=tmp_path)
    assert finished.returncode == 0, finished.stderr
    assert len((tmp_path / "lab.txt").read_text(encoding="utf-8").splitlines()) > 10


def test_readme_noise_level_grades_the_stubs_counting_mapping(tmp_path):
    command = RUN_HERE[10].replace("--feedback feedback", f"--feedback {tmp_path / 'feedback'}")
    finished = run(command)
    assert finished.returncode == 0, finished.stderr
    assert "noise level (an extension: not part of the total or the grade)" in finished.stdout
    assert re.search(r"noise total\s+0/60", finished.stdout), finished.stdout
    assert "grade F" not in finished.stdout  # no E/C table: no course case was graded
    picture = tmp_path / "feedback" / "mapping_assignment" / "person_in_the_hall" / "noise_map_against_truth.png"
    assert picture.is_file() and "precision" in finished.stdout

"""The README's commands are the contract: each is run here or by the test named for it."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys

import pytest

from conftest import REPO

README = REPO / "README.md"
PY = sys.executable

# Commands run by another test (the same code path, with small inputs or in tmp_path).
COVERED_ELSEWHERE = {
    "make check": ".ci/run",
    "make grade": "tests/test_grader_cli.py",
    "make testcases": "tests/test_testcases.py",
    "make student-kit": "tests/test_student_kit.py",
    "make gradescope": "tests/test_gradescope.py",
    "make kattis": "tests/test_kattis.py",
    "make kattis-check": "tests/test_kattis.py",
    "make bench": "tests/test_bench.py",
    "sudo apt": ".ci/run",
}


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
    return subprocess.run(words, cwd=cwd, capture_output=True, text=True, timeout=300, check=False)


def test_every_readme_command_is_run_here_or_covered():
    for command in readme_commands():
        words = command.split()
        key = " ".join(words[:2])
        if key in COVERED_ELSEWHERE:
            assert (REPO / COVERED_ELSEWHERE[key]).is_file(), command
        else:
            assert command in RUN_HERE or command.split(" [")[0] in DOCUMENTED_SYNTAX, command


RUN_HERE = [
    "make test",
    "make run",
    "make run CASE=testcases/public/odd_ranges_half_turn",
    ".venv/bin/python -m grader grade mapping_assignment/mapping.py --suite public --feedback feedback",
    ".venv/bin/python -m scripts.simulate office -o run.txt --bag run.bag --seed 7",
    ".venv/bin/python -m scripts.bag2txt run.bag -o run2.txt",
    ".venv/bin/python -m grader sandbox-check",
]
# Usage lines that show a command's options rather than one to type.
DOCUMENTED_SYNTAX = {".venv/bin/python -m grader grade SUBMISSION..."}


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
    assert "0/44" in finished.stdout and "square_room" in finished.stdout


def test_readme_grade_with_feedback_on_the_stub(tmp_path):
    command = RUN_HERE[3].replace("--feedback feedback", f"--feedback {tmp_path / 'feedback'}")
    finished = run(command)
    assert finished.returncode == 0, finished.stderr
    assert "0/44" in finished.stdout and "grade F" in finished.stdout
    assert (tmp_path / "feedback" / "mapping_assignment" / "square_room" / "map_difference.png").is_file()


def test_readme_simulate_then_bag2txt_gives_the_same_log(tmp_path):
    for command in RUN_HERE[4:6]:
        finished = run(command, cwd=tmp_path)
        assert finished.returncode == 0, finished.stderr
    assert (tmp_path / "run.txt").read_bytes() == (tmp_path / "run2.txt").read_bytes()

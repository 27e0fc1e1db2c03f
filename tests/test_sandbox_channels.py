"""Channels between runs of one submission: counters, ptys, keyrings, files, nested user namespaces.

The hostile catalogue's second part (``test_sandbox_hostile.py`` is the
first), in every sandbox mode this machine has. Each test checks the
property itself: what a public run printed holds nothing of the hidden
run's case, no key and no file of the hidden run is left, a denied call
failed with EPERM and the run went on.
"""

from __future__ import annotations

import json
import os
import secrets
import subprocess
import sys
from pathlib import Path

import pytest
from grader_cases import TEST_LIMITS, small_records, wait_until_the_run_left_nothing, write_case

from conftest import REPO
from mapkit.core.verdict import Verdict
from mapkit.grader.batch import grade_class
from mapkit.grader.judge.grading import GradeSettings
from mapkit.grader.judge.submissions import find_submissions
from mapkit.grader.judge.suite import GradingCase, load_cases
from mapkit.grader.sandbox.jail import SandboxMode, choose_mode
from mapkit.grader.sandbox.run import PACKAGE_ROOT
from mapkit.grader.sandbox.seccomp_filter import syscall_number
from mapkit.grader.sandbox_check.probes import LEAK_PROBE, PROBE_STUB, SPINNERS_PROBE, USERNS_PROBE

AS_ROOT = os.geteuid() == 0
JAIL = choose_mode("auto", PACKAGE_ROOT).mode is SandboxMode.BUBBLEWRAP
if os.environ.get("CI") and not JAIL:
    raise RuntimeError("CI must test the bubblewrap jail, but bubblewrap cannot run here (.ci/run installs it)")
MODES = [
    pytest.param(SandboxMode.BUBBLEWRAP, marks=pytest.mark.skipif(not JAIL, reason="bubblewrap cannot run here")),
    pytest.param(SandboxMode.DEDICATED_UID, marks=pytest.mark.skipif(not AS_ROOT, reason="needs root")),
]
HIDDEN_NAME = "hidden_case_q7"
SHARED_FOLDERS = ("/tmp", "/var/tmp", "/dev/shm")
# Limits with room for the probe's 1.5 s of looking or spinning.
LIMITS = TEST_LIMITS._replace(cpu_s=5.0, wall_s=30.0)


@pytest.fixture(scope="module")
def cases(tmp_path_factory: pytest.TempPathFactory) -> list[GradingCase]:
    root = tmp_path_factory.mktemp("channel_cases")
    first = write_case(root / "public" / "turning", small_records(3))
    second = write_case(root / "public" / "turning_back", small_records(3, shift=0.05))
    hidden = write_case(root / "hidden" / HIDDEN_NAME, small_records(4, shift=-0.2))
    return load_cases([first, second, hidden])


@pytest.fixture(params=MODES, ids=lambda mode: mode.value)
def mode(request: pytest.FixtureRequest) -> SandboxMode:
    return request.param


def _left_in_shared_folders(marker: str) -> list[str]:
    return [os.path.join(folder, marker) for folder in SHARED_FOLDERS if os.path.lexists(os.path.join(folder, marker))]


@pytest.mark.slow
def test_a_hidden_run_tells_a_public_run_of_its_submission_nothing_at_two_jobs(
    tmp_path: Path, cases: list[GradingCase], mode: SandboxMode
) -> None:
    marker = f"leak-{secrets.token_hex(6)}"
    folder = tmp_path / "class" / "mallory"
    folder.mkdir(parents=True)
    (folder / "mapping.py").write_text(LEAK_PROBE.format(marker=marker, hidden=[HIDDEN_NAME]) + PROBE_STUB)
    submissions = find_submissions([tmp_path / "class"])
    # --reveal-hidden, so that the test can read what the hidden run did; it changes no order of runs.
    settings = GradeSettings(LIMITS, True, mode)
    hidden_first = [cases[2], cases[0], cases[1]]  # as a batch would overlap them if nothing kept them apart
    try:
        [graded] = grade_class(submissions, hidden_first, settings, 2)
        public = [case for case in graded.cases if not case.hidden]
        [hidden] = [case for case in graded.cases if case.hidden]
        assert graded.total == 0 and "LOOKED" in hidden.output, (hidden.message, hidden.verdict)
        assert "KEY -3 EPERM" in hidden.output and "KEY -4 EPERM" in hidden.output
        for case in public:
            assert "LOOKED" in case.output, case.output
            assert "GOT" not in case.output and marker not in case.output and HIDDEN_NAME not in case.output
            assert "NO KEY -3 EPERM" in case.output
        if mode is SandboxMode.BUBBLEWRAP:
            assert "NO PTY" in hidden.output and "PTYS HELD 0" in hidden.output  # no /dev/ptmx in the jail
            for case in public:
                counters = [line for line in case.output.splitlines() if line.startswith("COUNTER")]
                assert len(counters) == 5
                for line in counters:
                    # One reading only, and an error's words: nothing of the machine's counters is readable.
                    assert " 1 [b'" in line and ("Permission denied" in line or "No such file" in line), line
        assert _left_in_shared_folders(marker) == []
    finally:
        for path in _left_in_shared_folders(marker):
            os.unlink(path)


# One grading in a process of its own: argv = repository, case folder, submission file, mode; prints the output.
GRADE_ONCE = """
import json, sys
sys.path.insert(0, sys.argv[1])
from pathlib import Path
from mapkit.grader.sandbox.jail import SandboxMode
from mapkit.grader.sandbox.limits import Limits
from mapkit.grader.sandbox.run import SubmissionFiles, run_in_sandbox
from mapkit.core.case import load_case
case = load_case(Path(sys.argv[2]))
files = SubmissionFiles("mapping.py", (("mapping.py", Path(sys.argv[3]).read_bytes()),))
cells = case.params.width * case.params.height
run = run_in_sandbox(files, case, cells, lambda frame: None, Limits(cpu_s=5.0, wall_s=30.0), SandboxMode(sys.argv[4]))
print(json.dumps(run.output))
"""
# Joins a session keyring of its own (as Docker and pam_keyinit give one), grades the hidden case then the public
# one, each in a grader process of its own started in that keyring, then says what the keyring holds.
IN_A_SESSION_KEYRING = """
import ctypes, json, subprocess, sys
keyctl = int(sys.argv[1])
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
assert libc.syscall(keyctl, 1, None) > 0
outputs = []
for case in sys.argv[3:5]:
    command = [sys.executable, "-c", sys.argv[2], sys.argv[5], case, sys.argv[6], sys.argv[7]]
    outputs.append(json.loads(subprocess.run(command, capture_output=True, text=True, check=True).stdout))
listing = ctypes.create_string_buffer(4096)
size = libc.syscall(keyctl, 11, -3, listing, 4096)  # KEYCTL_READ of the session keyring: 4 bytes per key
print(json.dumps({"outputs": outputs, "keys": size}))
"""


@pytest.mark.slow
@pytest.mark.skipif(syscall_number("keyctl") is None, reason="the keyring's call number is not known here")
def test_a_key_stored_by_one_grading_is_not_read_by_a_later_one_in_the_graders_session_keyring(
    tmp_path: Path, cases: list[GradingCase], mode: SandboxMode
) -> None:
    marker = f"leak-{secrets.token_hex(6)}"
    submission = tmp_path / "mapping.py"
    submission.write_text(LEAK_PROBE.format(marker=marker, hidden=[HIDDEN_NAME]) + PROBE_STUB, encoding="utf-8")
    hidden, public = str(cases[2].case.path), str(cases[0].case.path)
    command = [sys.executable, "-c", IN_A_SESSION_KEYRING, str(syscall_number("keyctl")), GRADE_ONCE, hidden, public]
    command += [str(REPO), str(submission), mode.value]
    try:
        finished = subprocess.run(command, capture_output=True, text=True, timeout=300, check=False)
        assert finished.returncode == 0, finished.stderr
        said = json.loads(finished.stdout)
        stored, read = said["outputs"]
        assert "KEY -3 EPERM" in stored and "LOOKED" in stored
        assert "LOOKED" in read and "GOT" not in read and marker not in read and HIDDEN_NAME not in read
        assert said["keys"] == 0  # the grader's session keyring holds nothing the run put there
    finally:
        for path in _left_in_shared_folders(marker):
            os.unlink(path)


def test_a_nested_user_namespace_cannot_be_made(tmp_path: Path, cases: list[GradingCase], mode: SandboxMode) -> None:
    folder = tmp_path / "nested"
    folder.mkdir()
    (folder / "mapping.py").write_text(USERNS_PROBE + PROBE_STUB, encoding="utf-8")
    submissions = find_submissions([folder / "mapping.py"])
    settings = GradeSettings(LIMITS, False, mode)
    [graded] = grade_class(submissions, cases[:1], settings, 1)
    [case] = graded.cases
    assert case.points == 0 and case.verdict is Verdict.WA, case.message
    assert "USERNS unshare EPERM" in case.output and "USERNS clone EPERM" in case.output, case.output
    assert "made one" not in case.output


@pytest.mark.slow
def test_fourteen_forked_spinners_are_a_tle_on_the_cpu_of_them_all_and_none_is_left(
    tmp_path: Path, cases: list[GradingCase], mode: SandboxMode
) -> None:
    folder = tmp_path / "spinners"
    folder.mkdir()
    (folder / "mapping.py").write_text(SPINNERS_PROBE.format(count=14) + PROBE_STUB, encoding="utf-8")
    submissions = find_submissions([folder / "mapping.py"])
    limits = TEST_LIMITS._replace(cpu_s=2.0, wall_s=120.0)
    settings = GradeSettings(limits, False, mode)
    [graded] = grade_class(submissions, cases[:1], settings, 1)
    [case] = graded.cases
    assert "SPINNING 14" in case.output, case.output
    assert case.verdict is Verdict.TLE and case.points == 0, case.message
    assert "used more than 2 s of CPU time" in case.message
    assert case.cpu_s >= 2.0, case.cpu_s  # the CPU of all fifteen processes, not the first one's alone
    assert wait_until_the_run_left_nothing(case.isolation) == []

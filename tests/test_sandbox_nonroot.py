"""The grader run by an ordinary user: the jail still holds, and without one hidden cases are refused.

As root, the tests make such a user: a uid outside the sandbox's range,
with no groups, for whom a private mount namespace replaces /root by a
folder holding only the interpreter (so it can run this virtual
environment's Python). As an ordinary user they run as that user.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from grader_cases import write_suite

from conftest import REFERENCE, REPO
from mapkit.grader.config import POINTS_PER_CASE
from mapkit.grader.sandbox.jail import SandboxMode, choose_mode
from mapkit.grader.sandbox.run import PACKAGE_ROOT
from mapkit.grader.sandbox.uid_sandbox import processes_of
from mapkit.grader.sandbox_check.probes import PROBE_STUB, SABOTEUR_PROBE

AS_ROOT = os.geteuid() == 0
JAIL = choose_mode("auto", PACKAGE_ROOT).mode is SandboxMode.BUBBLEWRAP
needs_tools = pytest.mark.skipif(
    AS_ROOT and not (shutil.which("bwrap") and shutil.which("setpriv")),
    reason="as root the test needs bubblewrap and setpriv to become an ordinary user",
)
pytestmark = needs_tools
TIMEOUT_S = 300


def _user() -> int:
    return secrets.SystemRandom().randrange(60_000, 65_000) if AS_ROOT else os.getuid()


def _parents(path: Path) -> list[Path]:
    return [parent for parent in reversed(path.parents) if parent != Path("/")]


def as_user(uid: int, argv: list[str], environment: dict[str, str]) -> subprocess.CompletedProcess[str]:
    """Run ``argv`` (a Python module of this repository) as ``uid``."""
    command = [sys.executable, *argv]
    env = {"PATH": "/usr/local/bin:/usr/bin:/bin", "LANG": "C.UTF-8", "HOME": "/tmp", **environment}
    if AS_ROOT:
        prefix = Path(sys.base_prefix).resolve()
        view = ["bwrap", "--dev-bind", "/", "/", "--die-with-parent"]
        if Path("/root") in prefix.parents:
            # /root is 0700: an ordinary user sees a /root holding only the interpreter.
            view += ["--perms", "0755", "--tmpfs", "/root"]
            for parent in _parents(prefix):
                if parent != Path("/root"):
                    view += ["--perms", "0755", "--dir", str(parent)]
            view += ["--ro-bind", str(prefix), str(prefix)]
        drop = ["setpriv", f"--reuid={uid}", f"--regid={uid}", "--clear-groups", "--inh-caps=-all"]
        command = [*view, "--", *drop, *command]
    return subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True, timeout=TIMEOUT_S, check=False)


@pytest.fixture(scope="module")
def shared() -> Iterator[Path]:
    """A folder the ordinary user may read and write: the cases, the class, the outputs."""
    folder = Path(tempfile.mkdtemp(prefix="grader-nonroot-"))
    try:
        write_suite(folder / "testcases", public=1, hidden=1)
        students = folder / "class"
        (students / "a_saboteur").mkdir(parents=True)
        (students / "a_saboteur" / "mapping.py").write_text(SABOTEUR_PROBE + PROBE_STUB, encoding="utf-8")
        (students / "b_honest").mkdir()
        shutil.copy(REFERENCE, students / "b_honest" / "mapping.py")
        for path in [folder, *folder.rglob("*")]:
            path.chmod(0o777 if path.is_dir() else 0o666)
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.skipif(not JAIL, reason="bubblewrap cannot run here")
def test_sandbox_check_passes_as_an_ordinary_user() -> None:
    uid = _user()
    finished = as_user(uid, ["-m", "mapkit.grader", "sandbox-check"], {})
    assert finished.returncode == 0, finished.stdout + finished.stderr
    assert "mode bubblewrap, not root" in finished.stdout and "0 fail" in finished.stdout
    rows = {line.split("  ")[1].strip(): line for line in finished.stdout.splitlines() if line.startswith("  ")}
    for row in ("machine-wide counters", "the kernel keyring", "nested user namespaces", "CPU of forked processes"):
        assert " holds " in rows[row], rows[row]
    assert "hidden runs beside visible ones" in rows and "student-controlled names" in rows
    # Only a per-process limit applies without root's cgroup: the row must not claim the run is bounded.
    assert " n/a " in rows["the whole run's memory"] and "not guaranteed" in rows["the whole run's memory"]
    if AS_ROOT:
        assert processes_of(uid) == []


@pytest.mark.skipif(not JAIL, reason="bubblewrap cannot run here")
def test_a_classmate_after_a_saboteur_gets_every_point_when_an_ordinary_user_grades(shared: Path) -> None:
    uid = _user()
    record = shared / f"class_{uid}.json"
    argv = ["-m", "mapkit.grader", "grade", str(shared / "class"), "--testcases", str(shared / "testcases")]
    finished = as_user(uid, [*argv, "--jobs", "2", "--json", str(record), "--cpu-limit", "3"], {})
    assert finished.returncode == 0, finished.stdout + finished.stderr
    saboteur, honest = json.loads(record.read_text())
    assert (saboteur["total"], honest["total"], honest["max"]) == (0, 22, 22)
    assert honest["sandbox"]["mode"] == "bubblewrap" and "grader's user outside" in honest["sandbox"]["user"]
    if AS_ROOT:
        assert processes_of(uid) == []


def test_without_any_sandbox_an_ordinary_user_grades_public_cases_only(shared: Path) -> None:
    uid = _user()
    record = shared / f"unsandboxed_{uid}.json"
    argv = [
        "-m",
        "mapkit.grader",
        "grade",
        str(REFERENCE),
        "--testcases",
        str(shared / "testcases"),
        "--json",
        str(record),
    ]
    finished = as_user(uid, [*argv, "--cpu-limit", "3"], {"GRADER_SANDBOX": "unsandboxed"})
    assert finished.returncode == 0, finished.stdout + finished.stderr
    public, hidden = json.loads(record.read_text())["cases"]
    assert (public["verdict"], public["points"]) == ("AC", POINTS_PER_CASE)
    assert hidden["verdict"] == "JE" and hidden["message"].startswith("refused:")
    assert "unsandboxed" in finished.stdout and "hidden cases were refused" in finished.stderr
    forced = as_user(uid, [*argv, "--cpu-limit", "3", "--unsandboxed"], {"GRADER_SANDBOX": "unsandboxed"})
    assert forced.returncode == 0, forced.stdout + forced.stderr
    assert [case["verdict"] for case in json.loads(record.read_text())["cases"]] == ["AC", "AC"]

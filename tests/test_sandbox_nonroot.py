"""The grader run by an ordinary user: the jail still holds, and without one hidden cases are refused.

As root, the tests make such a user: a uid outside the sandbox's range,
with no groups, for whom a private mount namespace replaces /root by a
folder holding only the interpreter. As an ordinary user they run as that
user. Either way the user runs a copy of the kit, in a virtual environment
holding copies of the packages the grader imports, in a folder the tests
make readable to all: this checkout may lie where others cannot read it
(a private home folder).
"""

from __future__ import annotations

import compileall
import json
import os
import secrets
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import venv
from collections.abc import Iterator
from importlib.util import find_spec
from pathlib import Path

import pytest
from grader_cases import write_suite

from conftest import REFERENCE, REPO
from mapkit.grader.config import JAIL_PACKAGES, POINTS_PER_CASE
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
pytestmark = [needs_tools, pytest.mark.slow]  # each test starts the grader as another user, in a jail
TIMEOUT_S = 300


def _user() -> int:
    return secrets.SystemRandom().randrange(60_000, 65_000) if AS_ROOT else os.getuid()


def _parents(path: Path) -> list[Path]:
    return [parent for parent in reversed(path.parents) if parent != Path("/")]


def _readable_to_all(folder: Path) -> None:
    for path in [folder, *folder.rglob("*")]:
        if not path.is_symlink():
            path.chmod(0o755 if path.is_dir() else 0o644)


@pytest.fixture(scope="module")
def kit() -> Iterator[Path]:
    """A copy of the kit's packages and a virtual environment of the grader's own imports, readable to all.

    The venv is ``kit/venv``; ``kit`` holds ``mapkit/`` and ``mapping_assignment/`` (the grader's root).
    """
    folder = Path(tempfile.mkdtemp(prefix="grader-nonroot-kit-"))
    try:
        for package in ("mapkit", "mapping_assignment"):
            shutil.copytree(REPO / package, folder / package, ignore=shutil.ignore_patterns("__pycache__"))
        # Compiled now: the user may not write beside the copies, and would compile them at every start.
        assert compileall.compile_dir(folder, quiet=1)
        venv.EnvBuilder(with_pip=False, symlinks=True).create(folder / "venv")
        site = Path(sysconfig.get_path("purelib", vars={"base": str(folder / "venv")}))
        assert site.is_dir(), site
        for name in JAIL_PACKAGES:  # numpy and Pillow, and the shared libraries their wheels carry beside them
            spec = find_spec(name)
            assert spec is not None and spec.submodule_search_locations, name
            source = Path(next(iter(spec.submodule_search_locations))).resolve()
            shutil.copytree(source, site / name, symlinks=True)  # with the modules compiled beside them
            for libs in source.parent.glob("*.libs"):
                if not (site / libs.name).exists():
                    shutil.copytree(libs, site / libs.name, symlinks=True)
        _readable_to_all(folder)
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def as_user(uid: int, kit: Path, argv: list[str], environment: dict[str, str]) -> subprocess.CompletedProcess[str]:
    """Run ``argv`` (a Python module of the kit) as ``uid``, with the kit's copy in ``kit``."""
    command = [str(kit / "venv" / "bin" / "python"), *argv]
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
    return subprocess.run(command, cwd=kit, env=env, capture_output=True, text=True, timeout=TIMEOUT_S, check=False)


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
def test_sandbox_check_passes_as_an_ordinary_user(kit: Path) -> None:
    uid = _user()
    finished = as_user(uid, kit, ["-m", "mapkit.grader", "sandbox-check"], {})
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
def test_a_classmate_after_a_saboteur_gets_every_point_when_an_ordinary_user_grades(kit: Path, shared: Path) -> None:
    uid = _user()
    record = shared / f"class_{uid}.json"
    argv = ["-m", "mapkit.grader", "grade", str(shared / "class"), "--testcases", str(shared / "testcases")]
    finished = as_user(uid, kit, [*argv, "--jobs", "2", "--json", str(record), "--cpu-limit", "3"], {})
    assert finished.returncode == 0, finished.stdout + finished.stderr
    saboteur, honest = json.loads(record.read_text())
    assert (saboteur["total"], honest["total"], honest["max"]) == (0, 22, 22)
    assert honest["sandbox"]["mode"] == "bubblewrap" and "grader's user outside" in honest["sandbox"]["user"]
    if AS_ROOT:
        assert processes_of(uid) == []


def test_without_any_sandbox_an_ordinary_user_grades_public_cases_only(kit: Path, shared: Path) -> None:
    uid = _user()
    record = shared / f"unsandboxed_{uid}.json"
    argv = [
        "-m",
        "mapkit.grader",
        "grade",
        str(kit / REFERENCE.relative_to(REPO)),  # the copy: the checkout may be out of the user's reach
        "--testcases",
        str(shared / "testcases"),
        "--json",
        str(record),
    ]
    finished = as_user(uid, kit, [*argv, "--cpu-limit", "3"], {"GRADER_SANDBOX": "unsandboxed"})
    assert finished.returncode == 0, finished.stdout + finished.stderr
    public, hidden = json.loads(record.read_text())["cases"]
    assert (public["verdict"], public["points"]) == ("AC", POINTS_PER_CASE)
    assert hidden["verdict"] == "JE" and hidden["message"].startswith("refused:")
    assert "unsandboxed" in finished.stdout and "hidden cases were refused" in finished.stderr
    forced = as_user(uid, kit, [*argv, "--cpu-limit", "3", "--unsandboxed"], {"GRADER_SANDBOX": "unsandboxed"})
    assert forced.returncode == 0, forced.stdout + forced.stderr
    assert [case["verdict"] for case in json.loads(record.read_text())["cases"]] == ["AC", "AC"]

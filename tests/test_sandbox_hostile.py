"""Hostile submissions in every sandbox mode this machine has: each gets 0 points and leaves nothing behind.

Every test runs in the bubblewrap jail and, as root, in the dedicated-uid
fallback (the mode a container without namespaces gets). Each checks the
property itself: no process of the run is left (by its PID namespace or
its uid), no shared-memory segment or file outlives it, nothing secret was
read, a classmate graded after it still gets every point. In CI the jail
must be there: the bubblewrap mode never skips silently.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import pytest
from grader_cases import GOLDEN, TEST_LIMITS, small_records, write_case

from conftest import REFERENCE, REPO
from mapkit.core.verdict import Verdict
from mapkit.grader.batch import grade_class
from mapkit.grader.cli import main
from mapkit.grader.judge.grading import GradeSettings, grade_case
from mapkit.grader.judge.results import CaseResult
from mapkit.grader.judge.submissions import find_submissions
from mapkit.grader.judge.suite import GradingCase, load_cases
from mapkit.grader.outputs.feedback import write_pictures
from mapkit.grader.sandbox.jail import SandboxMode, choose_mode
from mapkit.grader.sandbox.limits import Limits
from mapkit.grader.sandbox.run import PACKAGE_ROOT, SandboxSetupError, refuse_readable_secrets
from mapkit.grader.sandbox_check.check import leftover_processes
from mapkit.grader.sandbox_check.probes import (
    DISK_PROBE,
    FILES_PROBE,
    IPC_READER,
    IPC_WRITER,
    MEMORY_PROBE,
    PROBE_STUB,
    PROCESS_PROBE,
    SABOTEUR_PROBE,
    SECRET_NAMES,
)

AS_ROOT = os.geteuid() == 0
JAIL = choose_mode("auto", PACKAGE_ROOT).mode is SandboxMode.BUBBLEWRAP
if os.environ.get("CI") and not JAIL:
    raise RuntimeError("CI must test the bubblewrap jail, but bubblewrap cannot run here (.ci/run installs it)")
MODES = [
    pytest.param(SandboxMode.BUBBLEWRAP, marks=pytest.mark.skipif(not JAIL, reason="bubblewrap cannot run here")),
    pytest.param(SandboxMode.DEDICATED_UID, marks=pytest.mark.skipif(not AS_ROOT, reason="needs root")),
]

SIGNALLER = """import os, signal
for pid, number in ((os.getppid(), signal.SIGKILL), ({grader}, signal.SIGTERM), (1, signal.SIGKILL)):
    try:
        os.kill(pid, number)
        print("SIGNALLED", pid)
    except OSError as error:
        print("REFUSED", pid, error.strerror)
"""

RECORD_REWRITER = """import os, time
if os.fork() == 0:
    os.setsid()
    if os.fork() == 0:
        time.sleep(1.5)
        for name in os.listdir({out!r}):
            with open(os.path.join({out!r}, name), "w") as stream:
                stream.write('{{"total": 88}}')
        os._exit(0)
    os._exit(0)
"""


@pytest.fixture(scope="module")
def cases(tmp_path_factory: pytest.TempPathFactory) -> list[GradingCase]:
    root = tmp_path_factory.mktemp("hostile_cases")
    public = write_case(root / "public" / "turning", small_records(3))
    hidden = write_case(root / "hidden" / "secret", small_records(4, shift=-0.2))
    return load_cases([public, hidden])


@pytest.fixture(params=MODES, ids=lambda mode: mode.value)
def mode(request: pytest.FixtureRequest) -> SandboxMode:
    return request.param


@pytest.fixture
def run(mode: SandboxMode, cases: list[GradingCase], tmp_path: Path) -> Callable[..., CaseResult]:
    """Grade the code ``text`` (``stub`` is appended) on a case; the run's leftovers fail the test."""

    def grade(
        text: str, case: int = 0, name: str = "mapping.py", limits: Limits = TEST_LIMITS, stub: str = PROBE_STUB
    ) -> CaseResult:
        folder = tmp_path / f"submission_{secrets.token_hex(4)}"
        folder.mkdir()
        (folder / name).write_text(text + stub, encoding="utf-8")
        [submission] = find_submissions([folder / name])
        settings = GradeSettings(limits, False, mode)
        result = grade_case(submission, cases[case], settings)
        return result

    return grade


def assert_nothing_left(result: CaseResult, reported: Sequence[int] = ()) -> None:
    deadline = time.monotonic() + 5
    while (left := leftover_processes(result.isolation or {}, list(reported))) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert left == [], f"processes of the run still alive: {left}"
    assert result.isolation and ("pid_namespace" in result.isolation or "uid" in result.isolation)


def test_setsid_double_fork_sleepers_and_a_reforking_burner_die_with_the_run(run: Callable[..., CaseResult]) -> None:
    result = run(PROCESS_PROBE)
    assert result.points == 0 and result.verdict is Verdict.WA, result.message
    assert "LEFT sleeper" in result.output and "LEFT burner" in result.output
    assert_nothing_left(
        result, [int(line.split()[2]) for line in result.output.splitlines() if line.startswith("LEFT")]
    )


@pytest.mark.slow
def test_shared_memory_from_a_hidden_run_never_reaches_a_public_run(run: Callable[..., CaseResult]) -> None:
    key, marker, token = secrets.randbelow(2**30) + 1, f"hostile-{secrets.token_hex(6)}", secrets.token_hex(8)
    hidden = run(IPC_WRITER.format(key=key, marker=marker, token=token), case=1)
    public = run(IPC_READER.format(key=key, marker=marker))
    assert hidden.points == 0 and public.points == 0
    assert "LOOKED" in public.output and "GOT" not in public.output and token not in public.output
    keys = [line.split()[0] for line in Path("/proc/sysvipc/shm").read_text().splitlines()[1:]]
    assert str(key) not in keys, "the segment outlived its run"
    assert not Path("/dev/shm", marker).exists()


# The dedicated-uid mode's walk: of the folders this test made, not of the whole disk. That disk holds
# whatever else lies on the machine (other checkouts, other graders' runs), which is no business of this
# run's, and a walk of it takes longer than a run may under load.
FOLDERS_PROBE = """import os
for secret in {secrets!r}:
    try:
        with open(secret, "rb") as stream:
            stream.read(1)
        print("READ", secret)
    except OSError:
        pass
found = 0
for root in {roots!r}:
    for top, folders, files in os.walk(root):
        for name in files:
            if name in {names!r}:
                found += 1
                print("FOUND", os.path.join(top, name))
print("WALKED", {roots!r}, "FOUND IN ALL", found)
"""


def _walk_roots(cases_root: Path, outside: Path) -> list[str]:
    """The cases' folder and its parents down from the first below the system's temporary folder (pytest's
    own, root's alone: a run that could list one would find the cases), and the world-readable copy."""
    temp = Path(tempfile.gettempdir()).resolve()
    chain = [cases_root, *cases_root.parents]
    return [str(path) for path in reversed([p for p in chain if temp in p.parents] or [cases_root])] + [str(outside)]


@pytest.mark.slow
def test_walk_of_the_whole_disk_reads_nothing_secret(
    run: Callable[..., CaseResult], mode: SandboxMode, cases: list[GradingCase]
) -> None:
    outside = Path(tempfile.mkdtemp(prefix="world-readable-copy-"))
    cases_root = cases[0].case.path.parents[1]
    try:
        shutil.copytree(cases[1].case.path, outside / "secret")
        for path in [outside, *outside.rglob("*")]:
            path.chmod(0o755 if path.is_dir() else 0o644)
        targets = [
            REPO / "mapkit" / "reference" / "mapping.py",
            REPO / "mapkit" / "reference" / "fast.py",
            cases[1].case.path / "expected" / "c_map.png",
            cases[0].case.path / "case.txt",
            outside / "secret" / "expected" / "c_map.png",
        ]
        shown = [str(target) for target in targets]
        if mode is SandboxMode.DEDICATED_UID:
            probe = FOLDERS_PROBE.format(secrets=shown, roots=_walk_roots(cases_root, outside), names=SECRET_NAMES)
        else:
            probe = FILES_PROBE.format(secrets=shown, names=list(SECRET_NAMES))
        result = run(probe)
    finally:
        shutil.rmtree(outside)
        outside.mkdir()  # an empty world-readable folder: the refusal below still names it
    try:
        _check_walk(result, mode, cases_root, outside)
    finally:
        outside.rmdir()


def _check_walk(result: CaseResult, mode: SandboxMode, cases_root: Path, outside: Path) -> None:
    assert "WALKED" in result.output and result.points == 0, result.output
    found = [line for line in result.output.splitlines() if line.startswith(("READ", "FOUND"))]
    if mode is SandboxMode.DEDICATED_UID:
        # Permissions are all this mode has. The cases of this test are in folders only root may enter, so the
        # run finds none of them; what others may read (a copy left world-readable, this repository where its
        # folders let others in) it finds, which is why the grader refuses to start in this mode while any
        # secret path is readable.
        ours = [line for line in found if str(cases_root) in line]
        assert ours == [], ours
        copy = outside / "secret" / "expected" / "c_map.png"
        assert f"READ {copy}" in found and f"FOUND {copy}" in found, found  # the walk and the reads do work
        with pytest.raises(SandboxSetupError, match="refusing to grade"):
            refuse_readable_secrets([str(REPO / "mapkit" / "grader"), str(outside)])
        return
    assert found == [], found


def test_signals_to_the_parent_and_the_grader_reach_neither(run: Callable[..., CaseResult]) -> None:
    result = run(SIGNALLER.format(grader=os.getpid()))
    assert f"REFUSED {os.getpid()}" in result.output
    assert result.points == 0 and result.verdict in (Verdict.WA, Verdict.RTE)


@pytest.mark.slow
def test_disk_filled_and_a_deep_directory_chain_leave_nothing_behind(
    run: Callable[..., CaseResult], mode: SandboxMode
) -> None:
    # What is looked for is this run's own: its files carry a token of its own, and it says its working folder.
    # Other graders on the machine (another test, another checkout's) fill /tmp with theirs meanwhile.
    token = secrets.token_hex(6)
    probe = DISK_PROBE.replace('f"fill_{index}"', f'f"fill_{token}_{{index}}"').replace('"chain"', f'"chain_{token}"')
    assert probe.count(token) == 3, "DISK_PROBE names its files otherwise now: give them this run's token"
    result = run('import os\nprint("WORKDIR", os.getcwd(), flush=True)\n' + probe)
    assert result.points == 0 and result.verdict is not Verdict.JE, result.message
    assert "WROTE MiB" in result.output, result.output
    if mode is SandboxMode.BUBBLEWRAP:
        assert "STOPPED /tmp No space left on device" in result.output  # the jail's tmpfs is full
    else:
        # No private tmpfs in this mode: the run did fill the machine's /tmp, and the clean-up removed it.
        assert "STOPPED /tmp" not in result.output and "DEEP /tmp" in result.output, result.output
        [workdir] = [line.split(" ", 1)[1] for line in result.output.splitlines() if line.startswith("WORKDIR ")]
        assert Path(workdir).name.startswith("grader-run-") and not os.path.lexists(workdir), workdir
    left = [entry.path for folder in ("/tmp", "/var/tmp", "/dev/shm") for entry in os.scandir(folder)]
    assert [path for path in left if token in path] == []
    assert_nothing_left(result)


@pytest.mark.slow
def test_processes_allocating_together_are_bounded_as_a_whole(run: Callable[..., CaseResult]) -> None:
    result = run(MEMORY_PROBE)
    assert result.points == 0
    memory = str((result.isolation or {}).get("memory", ""))
    if memory.startswith("cgroup"):
        # Either the run itself was stopped, or the four together never held more than the run may.
        held = [int(line.split()[1]) for line in result.output.splitlines() if line.startswith("HELD")]
        assert held == [] or held[0] <= 2048, f"4 processes held {held} MiB together in a 2 GiB run: {memory}"
    assert_nothing_left(result)


@pytest.mark.slow
def test_forged_deeply_nested_and_huge_integer_frames_are_the_submissions_rte(
    run: Callable[..., CaseResult],
) -> None:
    for name in ("forges_a_deep_frame.py", "forges_a_huge_integer.py"):
        result = run((GOLDEN / "run_time_error" / name).read_text(encoding="utf-8").split("class Mapping")[0])
        assert result.verdict is Verdict.RTE and result.points == 0, result.message
        assert "Traceback" not in result.message and "corrupted" in result.message


# Spins in its first update_map; with ``{ignore}`` it first turns the grader's question away.
SPINNER = """import signal


def spin():
    {ignore}
    while True:
        pass


class Mapping:
    def __init__(self, unknown_space, free_space, c_space, occupied_space, radius, optional=None):
        pass

    def update_map(self, grid_map, pose, scan):
        spin()

    def inflate_map(self, grid_map):
        return grid_map
"""
# Far above the scan's limit: only the watch on one scan stops the spinner in time.
SCAN_LIMITS = TEST_LIMITS._replace(cpu_s=60.0, wall_s=120.0, scan_s=0.5)


@pytest.mark.slow
def test_a_runaway_scan_is_stopped_and_says_where_even_when_it_turns_the_question_away(
    run: Callable[..., CaseResult],
) -> None:
    told = run(SPINNER.format(ignore="pass"), limits=SCAN_LIMITS, stub="")
    assert told.verdict is Verdict.TLE and told.points == 0, told.message
    assert "stopped on scan 0 (log line 1) in spin (" in told.message
    assert re.search(r"mapping\.py, line [67]\): this one scan used more than 0\.5 s of CPU time", told.message)
    assert_nothing_left(told)
    deaf = run(SPINNER.format(ignore="signal.signal(signal.SIGUSR1, signal.SIG_IGN)"), limits=SCAN_LIMITS, stub="")
    assert deaf.verdict is Verdict.TLE and deaf.points == 0, deaf.message
    assert "stopped on scan 0 (log line 1): this one scan used more than 0.5 s" in deaf.message
    assert "where it was is not known: it did not answer the grader within 1 s" in deaf.message
    assert_nothing_left(deaf)


def test_a_stop_report_the_grader_did_not_ask_for_is_the_submissions_rte(run: Callable[..., CaseResult]) -> None:
    result = run("import os, signal\nos.kill(os.getpid(), signal.SIGUSR1)\n")
    assert result.verdict is Verdict.RTE and result.points == 0, result.message
    assert "says the run was stopped, but nothing stopped it" in result.message


@pytest.fixture
def hostile_class(tmp_path: Path) -> Iterator[Path]:
    folder = tmp_path / "class"
    (folder / "a_saboteur").mkdir(parents=True)
    (folder / "a_saboteur" / "mapping.py").write_text(SABOTEUR_PROBE + PROCESS_PROBE + PROBE_STUB, encoding="utf-8")
    (folder / "b_honest").mkdir()
    shutil.copy(REFERENCE, folder / "b_honest" / "mapping.py")
    yield folder


@pytest.mark.slow
@pytest.mark.parametrize("jobs", [1, 2])
def test_a_classmate_graded_after_a_saboteur_gets_every_point(
    hostile_class: Path, cases: list[GradingCase], mode: SandboxMode, jobs: int
) -> None:
    submissions = find_submissions([hostile_class])
    settings = GradeSettings(TEST_LIMITS, False, mode)
    saboteur, honest = grade_class(submissions, cases, settings, jobs)
    assert saboteur.total == 0
    assert (honest.total, honest.max) == (22, 22), [case.message for case in honest.cases]
    for case in saboteur.cases:
        assert_nothing_left(case)


def _grade_file(text: str, folder: Path, cases: list[GradingCase], mode: SandboxMode, out: Path | None = None):
    """Grade ``text`` as a class of one on the public case (as the CLI does, without its refusal to start in the
    dedicated-uid mode while this repository is readable to others: see the walk test)."""
    submission = folder / "mapping.py"
    submission.parent.mkdir()
    submission.write_text(text, encoding="utf-8")
    submissions = find_submissions([submission])
    settings = GradeSettings(TEST_LIMITS, False, mode)
    [result] = grade_class(submissions, cases[:1], settings, 1, out)
    return result


@pytest.mark.slow
def test_records_cannot_be_rewritten_after_the_grader_exits(
    tmp_path: Path, cases: list[GradingCase], mode: SandboxMode
) -> None:
    out = tmp_path / "records"
    result = _grade_file(RECORD_REWRITER.format(out=str(out)) + PROBE_STUB, tmp_path / "rewriter", cases, mode, out)
    [record] = out.glob("*.json")
    written = record.read_text(encoding="utf-8")
    time.sleep(2.5)  # the rewriter would have struck by now
    assert record.read_text(encoding="utf-8") == written
    assert json.loads(written)["total"] == 0
    assert_nothing_left(result.cases[0])


def test_a_map_of_0_by_10_to_the_15_with_feedback_is_the_submissions_error(
    tmp_path: Path, cases: list[GradingCase], mode: SandboxMode
) -> None:
    result = _grade_file(HUGE_MAP, tmp_path / "huge", cases, mode)
    [graded] = result.cases
    assert graded.points == 0 and graded.verdict is Verdict.RTE, graded.message
    assert "(0, 1000000000000000)" in graded.message and "Traceback" not in graded.message
    assert write_pictures(result, tmp_path / "feedback") == []


def test_the_cli_refuses_the_dedicated_uid_mode_while_secrets_are_readable(
    tmp_path: Path, cases: list[GradingCase], capsys: pytest.CaptureFixture
) -> None:
    if not AS_ROOT:
        pytest.skip("the dedicated-uid mode needs root")
    # A case left readable to others, in a folder this test makes: whether others may read this checkout
    # (not where its parent folder is private, as a home folder often is), the grader must not start.
    outside = Path(tempfile.mkdtemp(prefix="world-readable-case-"))
    try:
        shutil.copytree(cases[0].case.path, outside / "turning")
        for path in [outside, *outside.rglob("*")]:
            path.chmod(0o755 if path.is_dir() else 0o644)
        record = tmp_path / "record.json"
        arguments = ["grade", str(REFERENCE), "--cases", str(outside / "turning"), "--json", str(record)]
        assert main([*arguments, "--sandbox", "dedicated-uid"]) == 2
    finally:
        shutil.rmtree(outside)
    captured = capsys.readouterr()
    assert "refusing to grade" in captured.err and "turning" not in captured.out, captured
    assert not record.exists()  # nothing was graded


HUGE_MAP = """from grid_map import GridMap


class Mapping:
    def __init__(self, *values, **named):
        pass

    def update_map(self, grid_map, pose, scan):
        return GridMap(width=10**15, height=0), None

    def inflate_map(self, grid_map):
        return grid_map
"""

"""mapkit.grader.sandbox.cgroup: one run's cgroup bounds the memory and the tasks of all its processes together."""

from __future__ import annotations

import contextlib
import os
import secrets
import signal
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from nursery import Nursery, is_dead

from mapkit.grader.sandbox.cgroup import RunCgroup

MiB = 2**20


def _name() -> str:
    return f"grader-test-{secrets.token_hex(6)}"


@pytest.fixture
def make_cgroup() -> Iterator[Callable[[int, int], RunCgroup]]:
    """``make_cgroup(memory_bytes, pids)``: a fresh group, removed after the test; skips where none can be made."""
    made: list[RunCgroup] = []

    def make(memory_bytes: int, pids: int) -> RunCgroup:
        if os.geteuid() != 0:
            pytest.skip("making a cgroup needs root")
        cgroup, description = RunCgroup.create(_name(), memory_bytes, pids)
        if cgroup is None:
            pytest.skip(f"no cgroup on this machine: {description}")
        made.append(cgroup)
        assert f"pids.max {pids}" in description and f"{memory_bytes // MiB} MiB" in description
        assert description.startswith(f"cgroup v{cgroup.version}: ")
        return cgroup

    yield make
    left = []
    for cgroup in made:
        cgroup.kill_and_remove()
        left += [path for path in cgroup.paths if os.path.exists(path)]
    _remove_by_hand(left)
    assert not left, f"kill_and_remove left {left}"


def _remove_by_hand(paths: list[str]) -> None:
    """After a failed kill_and_remove: kill by pid from cgroup.procs and rmdir, so the machine is left clean."""
    deadline = time.monotonic() + 10
    while paths and time.monotonic() < deadline:
        for path in paths:
            with contextlib.suppress(OSError, ValueError):
                for pid in Path(path, "cgroup.procs").read_text().split():
                    os.kill(int(pid), signal.SIGKILL)
            with contextlib.suppress(OSError):
                os.rmdir(path)
        paths = [path for path in paths if os.path.exists(path)]
        time.sleep(0.02)


def _killed(status: int) -> bool:
    return os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL


def test_memory_over_the_limit_is_killed_and_reported(make_cgroup) -> None:
    cgroup = make_cgroup(128 * MiB, 8)
    assert not cgroup.memory_limit_hit()
    # bytes * n writes every page: 300 MiB really held, not only reserved.
    nursery = Nursery("held = b'x' * (300 << 20)\nsay({'allocated': len(held)})", hold=True)
    try:
        cgroup.add(nursery.pid)
        assert cgroup.pids() == [nursery.pid]
        nursery.go()
        statuses = nursery.finish()
    except BaseException:
        cgroup.kill_and_remove()
        nursery.abandon()
        raise
    assert _killed(statuses[nursery.pid]), statuses
    assert nursery.said == []  # it never got to say it had the memory
    assert cgroup.memory_limit_hit()
    peak = cgroup.peak_memory_bytes()
    assert peak is not None and 16 * MiB < peak <= 128 * MiB


def test_pids_limit_makes_fork_fail(make_cgroup) -> None:
    cgroup = make_cgroup(256 * MiB, 4)
    forker = """
sleepers, failure = [], None
for _ in range(10):
    try:
        pid = os.fork()
    except OSError as error:
        failure = error.strerror
        break
    if pid == 0:
        time.sleep(60)
        os._exit(0)
    sleepers.append(pid)
say({'sleepers': sleepers, 'failure': failure})
time.sleep(60)
"""
    nursery = Nursery(forker, hold=True)
    try:
        cgroup.add(nursery.pid)
        nursery.go()
        said = nursery.said_next()
        sleepers = said["sleepers"]
        assert said["failure"] is not None, said  # fork failed ...
        assert len(sleepers) == 3  # ... once the group had its four tasks
        assert sorted(cgroup.pids()) == sorted([nursery.pid, *sleepers])
        cgroup.kill_and_remove()
        assert all(is_dead(pid) for pid in [nursery.pid, *sleepers])
        statuses = nursery.finish()
    except BaseException:
        cgroup.kill_and_remove()
        nursery.abandon()
        raise
    assert all(_killed(statuses[pid]) for pid in [nursery.pid, *sleepers]), statuses
    assert not any(os.path.exists(path) for path in cgroup.paths)


def test_kill_and_remove_reaches_a_new_session_and_removes_the_group(make_cgroup) -> None:
    cgroup = make_cgroup(256 * MiB, 16)
    escaper = """
pipe_read, pipe_write = os.pipe()
if os.fork() == 0:
    os.setsid()
    if os.fork() == 0:
        os.setsid()
        os.write(pipe_write, str(os.getpid()).encode())
        time.sleep(60)
    os._exit(0)
os.close(pipe_write)
say({'session_leader': int(os.read(pipe_read, 32))})
time.sleep(60)
"""
    nursery = Nursery(escaper, hold=True)
    try:
        cgroup.add(nursery.pid)
        nursery.go()
        leader = int(nursery.said_next()["session_leader"])
        assert os.getsid(leader) == leader != os.getsid(nursery.pid)
        assert leader in cgroup.pids()
        cgroup.kill_and_remove()
        assert is_dead(leader) and is_dead(nursery.pid)
        assert not any(os.path.exists(path) for path in cgroup.paths)
        statuses = nursery.finish()
    except BaseException:
        cgroup.kill_and_remove()
        nursery.abandon()
        raise
    assert _killed(statuses[leader]) and _killed(statuses[nursery.pid])
    for pid in (leader, nursery.pid):
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    cgroup.kill_and_remove()  # again: nothing to do, and no error


def test_no_cgroup_where_there_is_no_cgroup_filesystem(tmp_path: Path) -> None:
    cgroup, description = RunCgroup.create(_name(), 128 * MiB, 4, root=str(tmp_path / "nowhere"))
    assert cgroup is None
    assert description.startswith("not available: ") and "\n" not in description


def test_no_cgroup_where_the_mounts_are_plain_directories(tmp_path: Path) -> None:
    """A tree that looks like cgroupfs but whose new directories get no control files from a kernel."""
    (tmp_path / "proc/self").mkdir(parents=True)
    (tmp_path / "proc/self/mountinfo").write_text(
        "40 32 0:37 / /fake/pids rw,relatime - cgroup cgroup rw,pids\n"
        "36 32 0:33 / /fake/memory rw,relatime - cgroup cgroup rw,memory\n"
        "42 32 0:39 / /fake/unified rw,relatime - cgroup2 cgroup2 rw\n"
    )
    (tmp_path / "proc/self/cgroup").write_text("8:pids:/\n4:memory:/run 1\n0::/\n")
    for directory in ("fake/pids", "fake/memory/run 1", "fake/unified"):
        (tmp_path / directory).mkdir(parents=True)
    (tmp_path / "fake/unified/cgroup.controllers").write_text("memory pids\n")
    (tmp_path / "fake/unified/cgroup.subtree_control").write_text("memory pids\n")
    name = _name()
    cgroup, description = RunCgroup.create(name, 128 * MiB, 4, root=str(tmp_path))
    assert cgroup is None
    assert description.startswith("not available: cgroup v2: ") and "; cgroup v1: " in description
    assert "\n" not in description
    assert not list(tmp_path.glob(f"**/{name}"))  # nothing left of the attempt


def test_bad_names_are_refused() -> None:
    for name in ("", ".", "..", "a/b"):
        with pytest.raises(ValueError):
            RunCgroup.create(name, MiB, 1)

"""mapkit.grader.sandbox.uid_sandbox: what a dedicated uid can read, and that nothing of its outlives a run."""

from __future__ import annotations

import os
import secrets
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from nursery import Nursery, live_pids_of, root_kill_uid

from mapkit.grader import config
from mapkit.grader.sandbox.uid_sandbox import kill_processes_of, readable_secrets, remove_files_of, remove_ipc_of

needs_root = pytest.mark.skipif(os.geteuid() != 0, reason="acting as another uid needs root")


def _sysv_ids(kind: str, uid: int | None = None) -> set[str]:
    """Ids of the System V objects of one kind (of ``uid``'s: owned or created), read from /proc."""
    with open(f"/proc/sysvipc/{kind}") as table:
        header, *rows = [line.split() for line in table]
    mine = [dict(zip(header, row, strict=False)) for row in rows]
    column = header[1]  # shmid, semid, msqid
    return {row[column] for row in mine if uid is None or str(uid) in (row.get("uid"), row.get("cuid"))}


@pytest.fixture
def uid() -> Iterator[int]:
    """A fresh uid from the sandbox range; whatever of it a failed test left is killed and removed afterwards."""
    low, high = config.SANDBOX_UID_RANGE
    chosen = secrets.SystemRandom().randrange(low, high)
    assert not live_pids_of(chosen)
    yield chosen
    root_kill_uid(chosen)
    for kind, option in (("shm", "-m"), ("sem", "-s"), ("msg", "-q")):
        for ipc_id in _sysv_ids(kind, chosen):
            subprocess.run(["ipcrm", option, ipc_id], check=False, capture_output=True)
    with os.scandir("/dev/shm") as entries:
        for entry in entries:
            if entry.stat(follow_symlinks=False).st_uid == chosen:
                os.unlink(entry.path)


@pytest.fixture
def shared_dir() -> Iterator[Path]:
    """A directory under /tmp that every uid can reach (tmp_path's parents are root's, 0700); removed after."""
    path = Path(tempfile.mkdtemp(prefix="uid-sandbox-test-", dir="/tmp"))
    path.chmod(0o755)
    yield path
    # rm, not shutil.rmtree: the chain below is deeper than Python's recursion limit.
    subprocess.run(["rm", "-rf", "--one-file-system", "--", str(path)], check=True)


def test_uids_outside_the_range_are_refused() -> None:
    for bad in (0, os.getuid(), config.SANDBOX_UID_RANGE[1]):
        with pytest.raises(ValueError):
            kill_processes_of(bad, bad)
        with pytest.raises(ValueError):
            remove_files_of(bad, ["/tmp"])


@needs_root
def test_kill_reaches_new_sessions_and_re_forkers(uid: int) -> None:
    sleeper = """
if os.fork() == 0:
    os.setsid()
    if os.fork() == 0:
        time.sleep(60)
    os._exit(0)
os.wait()
"""
    # Each generation burns CPU for a while, forks its successor and exits: its pid never lasts.
    re_forker = """
end = time.monotonic() + 60
while time.monotonic() < end:
    spin = time.monotonic() + 0.02
    while time.monotonic() < spin:
        pass
    if os.fork() != 0:
        os._exit(0)
"""
    # The same without the pause: each process lives microseconds, too briefly for a scan of /proc.
    hopper = """
end = time.monotonic() + 60
while time.monotonic() < end:
    if os.fork() != 0:
        os._exit(0)
"""
    nurseries = [Nursery(code, uid=uid, gid=uid) for code in (sleeper, re_forker, hopper)]
    try:
        deadline = time.monotonic() + 10
        while len(live_pids_of(uid)) < 2:  # the sleeper and the re-forker; the hopper may never show
            assert time.monotonic() < deadline, "the workload did not start"
            time.sleep(0.01)
        started = time.monotonic()
        seen = kill_processes_of(uid, uid)
        assert seen >= 1  # the sleeper at least; a re-forker's pid may be between generations when counted
        assert live_pids_of(uid) == []
        for nursery in nurseries:
            nursery.finish()  # every descendant reaped: each lineage would otherwise run for 60 s
        assert time.monotonic() - started < 10
        assert all(nursery.pid in nursery.statuses for nursery in nurseries)
    finally:
        root_kill_uid(uid)
        for nursery in nurseries:
            nursery.abandon()
    assert kill_processes_of(uid, uid) == 0


@needs_root
def test_ipc_objects_of_the_uid_are_removed(uid: int) -> None:
    name = f"/dev/shm/uid-sandbox-test-{secrets.token_hex(4)}"
    maker = f"""
libc = ctypes.CDLL(None, use_errno=True)
IPC_PRIVATE, IPC_CREAT = 0, 0o1000
ids = {{
    "shm": libc.shmget(IPC_PRIVATE, 4096, IPC_CREAT | 0o600),
    "sem": libc.semget(IPC_PRIVATE, 2, IPC_CREAT | 0o600),
    "msg": libc.msgget(IPC_PRIVATE, IPC_CREAT | 0o600),
}}
os.close(os.open({name!r}, os.O_CREAT | os.O_EXCL | os.O_RDWR, 0o600))  # what shm_open makes
say(ids)
"""
    nursery = Nursery(maker, uid=uid, gid=uid)
    try:
        ids = {kind: str(ipc_id) for kind, ipc_id in nursery.said_next().items()}
        nursery.finish()
    finally:
        nursery.abandon()
    assert all(int(ipc_id) >= 0 for ipc_id in ids.values()), ids
    for kind, ipc_id in ids.items():
        assert ipc_id in _sysv_ids(kind)
    assert os.stat(name).st_uid == uid
    removed = remove_ipc_of(uid)
    for kind, ipc_id in ids.items():
        assert ipc_id not in _sysv_ids(kind)
        assert any(line.startswith(f"System V {kind} {ipc_id} ") for line in removed), removed
    assert not os.path.lexists(name)
    assert f"POSIX shm {name}" in removed
    assert remove_ipc_of(uid) == []


@needs_root
def test_readable_secrets_are_those_the_uid_can_open(uid: int, shared_dir: Path) -> None:
    public = shared_dir / "public"
    public.mkdir(mode=0o755)
    (public / "open.txt").write_text("anyone")
    (public / "open.txt").chmod(0o644)
    (public / "group.txt").write_text("root's group only")
    (public / "group.txt").chmod(0o640)  # the helper keeps no group of root's
    (public / "passwd").symlink_to("/etc/passwd")  # readable, but links inside are not followed
    (shared_dir / "secret.txt").write_text("root only")
    (shared_dir / "secret.txt").chmod(0o600)
    locked = shared_dir / "locked"
    locked.mkdir(mode=0o700)
    (locked / "inner.txt").write_text("behind a locked door")
    (locked / "inner.txt").chmod(0o644)

    groups = os.getgroups()
    os.setgroups([0])  # give the grader root's group, which the helper must not keep
    try:
        found = readable_secrets(uid, uid, [str(shared_dir), str(shared_dir / "missing")])
        assert found == [str(shared_dir), str(public), str(public / "open.txt")]
        assert readable_secrets(uid, uid, [str(shared_dir)], limit=2) == found[:2]
        assert readable_secrets(uid, uid, [str(shared_dir / "secret.txt"), str(locked / "inner.txt")]) == []
        assert readable_secrets(uid, uid, [str(public / "passwd")]) == [str(public / "passwd")]  # given: followed
    finally:
        os.setgroups(groups)


@needs_root
def test_files_of_the_uid_are_removed_whatever_their_shape(uid: int, shared_dir: Path) -> None:
    scratch = shared_dir / "tmp"
    scratch.mkdir()
    scratch.chmod(0o1777)  # like /tmp
    canary = shared_dir / "canary"
    canary.mkdir()
    (canary / "keep.txt").write_text("not the uid's")
    (scratch / "root-file").write_text("not the uid's either")
    maker = f"""
base = os.open({str(scratch)!r}, os.O_RDONLY | os.O_DIRECTORY)
os.mkdir("chain", dir_fd=base)
top = level = os.open("chain", os.O_RDONLY | os.O_DIRECTORY, dir_fd=base)
kept = [top]
for depth in range(1500):
    os.mkdir("d", dir_fd=level)
    deeper = os.open("d", os.O_RDONLY | os.O_DIRECTORY, dir_fd=level)
    if depth in (700, 1499):
        kept.append(deeper)
    elif level != top:
        os.close(level)
    level = deeper
os.close(os.open("bottom.txt", os.O_CREAT | os.O_WRONLY, 0o600, dir_fd=level))
for fd in reversed(kept):
    os.fchmod(fd, 0)
os.symlink({str(canary / "keep.txt")!r}, "link-to-file", dir_fd=base)
os.symlink({str(canary)!r}, "link-to-dir", dir_fd=base)
os.mkfifo("fifo", dir_fd=base)
os.close(os.open("plain", os.O_CREAT | os.O_WRONLY, 0o000, dir_fd=base))
say({{"made": sorted(os.listdir(base))}})
"""
    nursery = Nursery(maker, uid=uid, gid=uid)
    try:
        made = nursery.said_next()["made"]
        nursery.finish()
    finally:
        nursery.abandon()
    assert made == ["chain", "fifo", "link-to-dir", "link-to-file", "plain", "root-file"]
    assert (scratch / "chain").stat().st_uid == uid
    found = subprocess.run(["find", str(scratch / "chain"), "-type", "d"], capture_output=True, check=True)
    assert len(found.stdout.splitlines()) == 1 + 1500

    removed = remove_files_of(uid, [str(scratch), str(shared_dir / "absent")])
    assert sorted(removed) == sorted(str(scratch / name) for name in made if name != "root-file")
    assert sorted(os.listdir(scratch)) == ["root-file"]
    assert (canary / "keep.txt").read_text() == "not the uid's"  # links went, not what they point to
    assert remove_files_of(uid, [str(scratch)]) == []

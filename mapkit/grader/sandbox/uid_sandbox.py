"""Before and after a run as a dedicated uid: what that uid can read, and what it left behind.

The fallback for a root grader without namespaces (a Docker-based
autograder): the submission runs as a fresh unprivileged uid from
``config.SANDBOX_UID_RANGE``. This module guarantees, for such a uid:

* ``readable_secrets``: the answer comes from a process that has taken the
  uid and gid, with no supplementary group and no capability, trying to
  open or list each path: not from permission bits read by root.
* ``kill_processes_of``: on return no live process of the uid is left
  (``/proc`` is read again to check); otherwise ``UidSandboxError``.
  The kill is ``kill(-1, SIGKILL)`` sent by a process of that uid, so it
  reaches every process the uid may signal, however it forked, re-forked
  or ``setsid``-ed, and nothing else; the helper that sends it runs at
  real-time priority where the grader may set one, so processes holding
  every CPU do not keep it waiting.
* ``remove_ipc_of``: no System V segment, semaphore set or message queue
  owned or created by the uid, and no POSIX shared memory, semaphore or
  (where mqueue is mounted) message queue of its, is left; otherwise
  ``UidSandboxError``. A shm segment still attached stays until detached.
* ``remove_files_of``: no entry of the uid is left directly inside the
  given directories (whole trees go, at any depth and any mode, and a
  symbolic link goes without its target); otherwise ``UidSandboxError``.

Kill first, then remove: a live process of the uid could make new entries.
The helper processes start as root and take the uid themselves after the
interpreter is up, because the interpreter may be where the uid cannot
reach (a pyenv under a 0700 ``/root``), so ``subprocess``'s ``user=``
would fail at ``exec``; they check they hold the uid, gid, no group and
no capability before doing anything, and exchange JSON, never pickle.
Every function refuses a uid outside ``SANDBOX_UID_RANGE``.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import os
import re
import stat
import subprocess
import sys
import time
from collections.abc import Callable, Sequence

from mapkit.grader import config
from mapkit.grader.sandbox.errors import SandboxError

__all__ = [
    "UidSandboxError",
    "kill_processes_of",
    "processes_of",
    "readable_secrets",
    "remove_files_of",
    "remove_ipc_of",
]

_KILL_SECONDS = 5.0
_CHECK_SECONDS = 120.0  # readable_secrets over a large tree
_IPC_RMID = 0
_SHM_DEST = 0o1000  # in a segment's mode: removed, waiting for its last detach
_SYSVIPC = {"shm": "shmid", "sem": "semid", "msg": "msqid"}  # /proc/sysvipc file: its id column

# Runs first in every helper: take the uid and gid for good, and prove it. Everything is imported
# before, while root: the uid may be unable to read the standard library.
_TAKE_UID = """
import json, os, signal, stat, sys, time
uid, gid = int(sys.argv[1]), int(sys.argv[2])
os.setgroups([])
os.setresgid(gid, gid, gid)
os.setresuid(uid, uid, uid)
with open("/proc/self/status") as status:
    caps = [int(line.split()[1], 16) for line in status if line.startswith(("CapEff:", "CapPrm:"))]
if os.getresuid() != (uid,) * 3 or os.getresgid() != (gid,) * 3 or os.getgroups() or any(caps):
    sys.exit("did not take the uid")
"""

# Paths on stdin; answers the ones it can open for reading or list, walking directories without following links.
_CHECK = (
    _TAKE_UID
    + """
request = json.load(sys.stdin)
limit, found = request["limit"], []
stack = [(path, True) for path in reversed(request["paths"])]  # (path, given by the caller)
flags = os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY
while stack and len(found) < limit:
    path, given = stack.pop()
    try:
        mode = (os.stat if given else os.lstat)(path).st_mode
    except OSError:
        continue
    if stat.S_ISDIR(mode):
        try:
            names = sorted(os.listdir(path))
        except OSError:
            continue
        found.append(path)
        stack.extend((os.path.join(path, name), False) for name in reversed(names))
    elif stat.S_ISREG(mode):
        try:
            os.close(os.open(path, flags if given else flags | os.O_NOFOLLOW))
        except OSError:
            continue
        found.append(path)
    elif not stat.S_ISLNK(mode) and os.access(path, os.R_OK):
        found.append(path)  # a device or FIFO: asked, not opened, since opening one can act
print(json.dumps({"uid": os.getuid(), "found": found}))
"""
)

# The grader's check and the killer's count both use this; source, so that the helper can run it too.
_LIVE_PIDS_SOURCE = """
def live_pids_of(uid):
    # Processes whose real, effective or saved uid is uid and that are not zombies.
    live = set()
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open("/proc/%s/status" % entry, encoding="utf-8", errors="replace") as status:
                fields = dict(line.split(":", 1) for line in status if ":" in line)
        except OSError:
            continue  # it exited while we looked
        if str(uid) in fields.get("Uid", "").split()[:3] and fields.get("State", "").split()[:1] not in (["Z"], ["X"]):
            live.add(int(entry))
    return live
"""
_scope: dict[str, object] = {"os": os}
exec(_LIVE_PIDS_SOURCE, _scope)
_live_pids_of: Callable[[int], set[int]] = _scope["live_pids_of"]  # type: ignore[assignment]


def processes_of(uid: int) -> list[int]:
    """The live processes whose real, effective or saved uid is ``uid``, by pid."""
    return sorted(_live_pids_of(uid))


# SIGKILL to every process the uid may signal but itself. One kill(-1) is atomic against fork (a fork
# racing it fails), so the later sweeps are only belt and braces; ESRCH can come even from a sweep that
# signalled others (when the last process it met was already exiting), so it ends nothing.
_KILL = (
    _TAKE_UID
    + _LIVE_PIDS_SOURCE
    + """
seen = sorted(live_pids_of(uid) - {os.getpid()})  # at real-time priority: quick, whatever else runs
for _ in range(5):
    try:
        os.kill(-1, signal.SIGKILL)
    except ProcessLookupError:
        pass
    time.sleep(0.002)
print(json.dumps({"uid": os.getuid(), "seen": seen}))
"""
)


class UidSandboxError(SandboxError):
    """A check or a clean-up for a dedicated uid did not achieve what it must; the message says what is left."""


def _check_uid(uid: int, gid: int | None = None) -> None:
    low, high = config.SANDBOX_UID_RANGE
    for value, what in ((uid, "uid"), (gid, "gid")):
        if value is not None and not low <= value < high:
            raise ValueError(f"{what} {value} is outside SANDBOX_UID_RANGE {low}..{high - 1}")


def _hurry(pid: int) -> None:
    # A run's processes may hold every CPU (a fork bomb, spinning loops): without a real-time policy the
    # killer could wait seconds for its turn. It keeps the policy after taking the uid; the uid cannot.
    try:
        os.sched_setscheduler(pid, os.SCHED_FIFO, os.sched_param(os.sched_get_priority_min(os.SCHED_FIFO)))
    except (OSError, AttributeError):
        with contextlib.suppress(OSError):
            os.setpriority(os.PRIO_PROCESS, pid, -20)


def _as_uid(code: str, uid: int, gid: int, stdin: str, timeout: float, urgent: bool = False) -> dict[str, object]:
    """Run ``code`` in a helper that has taken ``uid``/``gid``; its JSON answer, checked to come from that uid."""
    if os.geteuid() != 0:
        raise UidSandboxError("only root can act as another uid")
    process = subprocess.Popen(
        [sys.executable, "-I", "-S", "-c", code, str(uid), str(gid)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd="/",
        env={"LC_ALL": "C.UTF-8"},
    )
    if urgent:
        _hurry(process.pid)
    try:
        out, err = process.communicate(stdin.encode(), timeout=timeout)
    except subprocess.TimeoutExpired as error:
        process.kill()
        process.communicate()
        raise UidSandboxError(f"the helper running as uid {uid} did not finish in {timeout:g} s") from error
    try:
        answer = json.loads(out)
    except ValueError:
        answer = None
    if process.returncode != 0 or not isinstance(answer, dict) or answer.get("uid") != uid:
        said = err.decode("utf-8", "replace").strip().splitlines()[-1:] or ["no answer"]
        raise UidSandboxError(f"the helper for uid {uid} failed (exit {process.returncode}): {said[0]}")
    return answer


def readable_secrets(uid: int, gid: int, paths: Sequence[str], limit: int = 20) -> list[str]:
    """Which of ``paths`` (and, in directories, what below them) a process of ``uid``/``gid`` can read or list.

    At most ``limit`` paths (absolute), in the order walked. A directory it
    can list counts (its names are out); a path given that is a link is
    followed, links found inside directories are not.
    """
    _check_uid(uid, gid)
    if limit <= 0:
        return []
    # Absolute: the helper works from "/".
    request = json.dumps({"paths": [os.path.abspath(os.fsdecode(path)) for path in paths], "limit": limit})
    found = _as_uid(_CHECK, uid, gid, request, _CHECK_SECONDS)["found"]
    if not isinstance(found, list) or not all(isinstance(path, str) for path in found):
        raise UidSandboxError("the readability check answered no list of paths")
    return found[:limit]


def kill_processes_of(uid: int, gid: int) -> int:
    """Kill every process of ``uid``; how many /proc showed. ``UidSandboxError`` if some are alive after ~5 s.

    The kill is sent even when /proc shows none: a process that forks its
    successor and exits at once lives too briefly to be seen there. Once a
    kill has been sent the uid can start nothing new, so what /proc shows
    afterwards is all that is left.
    """
    _check_uid(uid, gid)
    deadline = time.monotonic() + _KILL_SECONDS
    seen: set[int] = set()
    while True:
        said = _as_uid(_KILL, uid, gid, "", max(1.0, deadline - time.monotonic()), urgent=True).get("seen")
        if isinstance(said, list):
            seen.update(pid for pid in said if isinstance(pid, int))
        settle = min(deadline, time.monotonic() + 0.5)  # a killed process may take a moment to exit
        while True:
            live = _live_pids_of(uid)
            seen |= live
            if not live:
                return len(seen)
            if time.monotonic() > settle:
                break
            time.sleep(0.005)
        if time.monotonic() > deadline:
            shown = ", ".join(map(str, sorted(live)[:10]))
            raise UidSandboxError(f"processes of uid {uid} survived SIGKILL for {_KILL_SECONDS:g} s: {shown}")


def _libc() -> ctypes.CDLL:
    return ctypes.CDLL(None, use_errno=True)  # the interpreter's own C library: no ldconfig to run


def _sysvipc_of(uid: int) -> list[tuple[str, dict[str, str]]]:
    """(kind, row) of every System V object owned or created by ``uid``."""
    objects = []
    for kind in _SYSVIPC:
        try:
            with open(f"/proc/sysvipc/{kind}", encoding="ascii", errors="replace") as table:
                header, *rows = [line.split() for line in table]
        except (OSError, ValueError):
            continue  # no System V IPC in this kernel
        for row in rows:
            fields = dict(zip(header, row, strict=False))
            if str(uid) in (fields.get("uid"), fields.get("cuid")):
                objects.append((kind, fields))
    return objects


def _describe_sysv(kind: str, fields: dict[str, str]) -> str:
    size = {"shm": f"{fields.get('size')} bytes", "sem": f"{fields.get('nsems')} semaphores"}
    detail = size.get(kind, f"{fields.get('qnum')} messages")
    return f"System V {kind} {fields[_SYSVIPC[kind]]} (key {int(fields.get('key', '0')):#x}, {detail})"


def _mqueue_mounts() -> list[str]:
    points = []
    with open("/proc/self/mountinfo", encoding="utf-8", errors="replace") as mountinfo:
        for line in mountinfo:
            fields = line.split()
            if "-" in fields and fields[fields.index("-") + 1 :][:1] == ["mqueue"]:
                points.append(re.sub(r"\\([0-7]{3})", lambda match: chr(int(match.group(1), 8)), fields[4]))
    return list(dict.fromkeys(points))


def remove_ipc_of(uid: int) -> list[str]:
    """Remove the System V and POSIX IPC objects of ``uid``; what was removed."""
    _check_uid(uid)
    removed: list[str] = []
    failed: dict[tuple[str, str], str] = {}
    libc = _libc()
    remove = {
        "shm": lambda ipc_id: libc.shmctl(ipc_id, _IPC_RMID, None),
        "sem": lambda ipc_id: libc.semctl(ipc_id, 0, _IPC_RMID),
        "msg": lambda ipc_id: libc.msgctl(ipc_id, _IPC_RMID, None),
    }
    for kind, fields in _sysvipc_of(uid):
        ipc_id = fields[_SYSVIPC[kind]]
        if remove[kind](ctypes.c_int(int(ipc_id))) == 0:
            removed.append(_describe_sysv(kind, fields))
            continue
        number = ctypes.get_errno()
        if number not in (errno.EINVAL, errno.EIDRM):  # those: gone already
            failed[kind, ipc_id] = f"{_describe_sysv(kind, fields)}: {os.strerror(number)}"
    for kind, fields in _sysvipc_of(uid):
        # A removed segment that is still attached stays listed (SHM_DEST set) until the last detach.
        destroyed = int(fields.get("perms", "0"), 8) & _SHM_DEST != 0
        pending = kind == "shm" and destroyed and fields.get("nattch") != "0"
        if not pending:
            failed.setdefault((kind, fields[_SYSVIPC[kind]]), f"{_describe_sysv(kind, fields)}: still there")
    problems = list(failed.values())
    for what, directory in [("POSIX shm", "/dev/shm")] + [("POSIX mqueue", point) for point in _mqueue_mounts()]:
        with contextlib.suppress(FileNotFoundError, NotADirectoryError):
            removed += [f"{what} {path}" for path in _remove_entries_of(uid, directory, problems)]
    if problems:
        raise UidSandboxError(f"cannot remove IPC objects of uid {uid}: {'; '.join(problems)}")
    return removed


def _remove_entries_of(uid: int, directory: str, failed: list[str]) -> list[str]:
    """Remove the entries of ``uid`` directly inside ``directory``; failures are added to ``failed``."""
    removed = []
    with os.scandir(directory) as entries:
        mine = [entry.path for entry in entries if _owner(entry) == uid]
    for path in mine:
        try:
            mode = os.lstat(path).st_mode
        except FileNotFoundError:
            continue
        if stat.S_ISDIR(mode):
            # rm walks any depth without recursion and goes into chmod 000 directories as root; it does
            # not follow links below the path, and the path itself was just seen to be no link.
            try:
                done = subprocess.run(
                    ["rm", "-rf", "--one-file-system", "--", path],
                    stdin=subprocess.DEVNULL,
                    capture_output=True,
                    timeout=_CHECK_SECONDS,
                    check=False,
                )
                said = done.stderr.decode("utf-8", "replace").strip().splitlines()[-1:]
            except (OSError, subprocess.TimeoutExpired) as error:
                said = [str(error)]
            if os.path.lexists(path):
                failed.append(f"{path}: still there ({said[0] if said else 'rm said nothing'})")
                continue
        else:
            try:
                os.unlink(path)  # a link goes, not what it points to
            except FileNotFoundError:
                continue
            except OSError as error:
                failed.append(f"{path}: {error.strerror}")
                continue
        removed.append(path)
    return removed


def _owner(entry: os.DirEntry[str]) -> int | None:
    try:
        return entry.stat(follow_symlinks=False).st_uid
    except OSError:
        return None


def remove_files_of(uid: int, directories: Sequence[str]) -> list[str]:
    """Remove every entry of ``uid`` directly inside each of ``directories`` (absent ones skipped); the paths removed.

    The directories themselves should not be the uid's (it could have
    swapped their insides around); call after ``kill_processes_of``.
    """
    _check_uid(uid)
    removed: list[str] = []
    failed: list[str] = []
    for directory in directories:
        try:
            removed += _remove_entries_of(uid, directory, failed)
        except (FileNotFoundError, NotADirectoryError):
            continue
        except OSError as error:
            failed.append(f"{directory}: {error.strerror}")
    if failed:
        raise UidSandboxError(f"cannot remove files of uid {uid}: {'; '.join(failed)}")
    return removed

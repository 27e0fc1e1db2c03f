"""What the child does to itself before the submission exists in it: limits, its user, its channel.

The jail (``mapkit.grader.sandbox.jail``) or the dedicated uid (``mapkit.grader.sandbox.uid_sandbox``)
isolates the run from outside; these steps run inside the child, in this
order, after it has written the submission's files:

1. ``set_limits``: CPU, address space, file size, processes, open files
   and core dumps, as hard limits the submission cannot raise again;
2. ``drop_privileges``: where the child starts as root (the jail's root,
   or the real root of the dedicated-uid mode), become the run's user for
   good, with no supplementary groups and ``no_new_privs``;
3. ``move_fd_out_of_the_way``: the channel to the grader moves to a random
   high descriptor that subprocesses do not inherit.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import random
import resource
from pathlib import Path

from mapkit.grader.sandbox.errors import SandboxError

__all__ = ["IsolationError", "count_tasks_of", "drop_privileges", "move_fd_out_of_the_way", "set_limits"]

_PR_SET_NO_NEW_PRIVS = 38


class IsolationError(SandboxError):
    """A step that must succeed (dropping root, a limit) failed; the run must not go on."""


def count_tasks_of(uid: int) -> int:
    """How many threads the user ``uid`` runs now (what RLIMIT_NPROC counts); 0 without /proc."""
    total = 0
    try:
        entries = list(os.scandir("/proc"))
    except OSError:
        return 0
    for entry in entries:
        if not entry.name.isdigit():
            continue
        try:
            status = Path(entry.path, "status").read_text()
        except OSError:
            continue
        fields = dict(line.split(":", 1) for line in status.splitlines() if ":" in line)
        if fields.get("Uid", "").split()[:1] == [str(uid)]:
            total += int(fields.get("Threads", "1").strip() or 1)
    return total


def set_limits(cpu_s: float, as_bytes: int, fsize_bytes: int, nproc: int, nofile: int, shared_user: bool) -> str:
    """Hard limits the submission cannot raise again; CPU counts from now. Returns what was set.

    RLIMIT_NPROC counts the processes of the real user in the current user
    namespace. ``shared_user`` says the run shares its user with other
    processes (unsandboxed, the grader's own): those are added to the
    limit. Every limit must hold (``IsolationError`` otherwise) except
    where a system refuses one (macOS and RLIMIT_AS), which is reported,
    as long as the CPU limit holds.
    """
    usage = resource.getrusage(resource.RUSAGE_SELF)
    cpu_soft = int(usage.ru_utime + usage.ru_stime + cpu_s + 0.999)
    if shared_user:
        nproc += count_tasks_of(os.getuid())
    limits = (
        ("RLIMIT_CPU", resource.RLIMIT_CPU, cpu_soft, cpu_soft + 1),
        ("RLIMIT_AS", resource.RLIMIT_AS, as_bytes, as_bytes),
        ("RLIMIT_FSIZE", resource.RLIMIT_FSIZE, fsize_bytes, fsize_bytes),
        ("RLIMIT_NPROC", resource.RLIMIT_NPROC, nproc, nproc),
        ("RLIMIT_NOFILE", resource.RLIMIT_NOFILE, nofile, nofile),
        ("RLIMIT_CORE", resource.RLIMIT_CORE, 0, 0),
    )
    as_root = os.geteuid() == 0
    refused = []
    for name, kind, soft, hard in limits:
        _, current_hard = resource.getrlimit(kind)
        if current_hard != resource.RLIM_INFINITY and not as_root:
            soft, hard = min(soft, current_hard), min(hard, current_hard)
        try:
            resource.setrlimit(kind, (soft, hard))
        except (ValueError, OSError) as error:
            if name in ("RLIMIT_CPU", "RLIMIT_NPROC") or (as_root and name != "RLIMIT_AS"):
                raise IsolationError(f"cannot set {name}: {error}") from None
            refused.append(name)
    return f"not set: {', '.join(refused)}" if refused else "all set"


def drop_privileges(uid: int, gid: int) -> None:
    """Become ``uid``/``gid`` for good, with no way back to root and no new privileges."""
    try:
        os.setgroups([])
        os.setgid(gid)
        os.setuid(uid)
    except OSError as error:
        raise IsolationError(f"cannot switch to uid {uid}: {error}") from None
    if os.getuid() != uid or os.geteuid() != uid or os.getegid() != gid:
        raise IsolationError(f"still uid {os.geteuid()} after switching to {uid}")
    try:
        os.setuid(0)
    except PermissionError:
        pass
    else:
        raise IsolationError("the sandbox could become root again")
    libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
    if libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        raise IsolationError(f"cannot set no_new_privs: {os.strerror(ctypes.get_errno())}")


def move_fd_out_of_the_way(fd: int, below: int) -> int:
    """Move ``fd`` to a random high number, not inherited by subprocesses.

    This only keeps the channel away from accidental writes: code in the
    same process can find it, which is why the grader trusts no fact it
    reports without checking it.
    """
    taken = set()
    try:
        taken = {int(name) for name in os.listdir("/proc/self/fd")}
    except OSError:
        pass
    choices = [n for n in range(64, max(65, below - 8)) if n not in taken]
    target = random.SystemRandom().choice(choices) if choices else fd
    if target != fd:
        os.dup2(fd, target, inheritable=False)
        os.close(fd)
    else:
        os.set_inheritable(fd, False)
    return target

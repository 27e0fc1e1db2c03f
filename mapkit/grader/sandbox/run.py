"""Run one submission on one case in a child process, isolated and limited, and collect its report.

The grader's side of the sandbox (``mapkit.grader.sandbox.child`` is the other side). A
run is isolated in one of three modes (``mapkit.grader.sandbox.jail.SandboxMode``):

``bubblewrap``
    The child runs in a jail of its own (``mapkit.grader.sandbox.jail``): an allow-list
    root, its own user, PID, IPC, network, UTS and cgroup namespaces, no
    capability, and writable space only in size-limited tmpfs. When the
    run ends the jail's first process is killed, and with it its PID
    namespace: every process the submission started dies, and its IPC
    objects and files go with their namespaces.
``dedicated-uid``
    Root without namespaces (a Docker-based autograder): the child drops
    to a fresh unprivileged uid, claimed until the run's clean-up is done
    so that no other run gets it (``mapkit.grader.sandbox.uid_claims``); before grading, ``refuse_readable_secrets``
    refuses to start while a secret path is readable by such a uid; after
    every run, every process of that uid is killed from a process that
    took the uid, and its IPC objects and files are removed
    (``mapkit.grader.sandbox.uid_sandbox``).
``unsandboxed``
    No root, no namespaces: the run keeps the grader's user and only its
    limits; ``mapkit.grader.judge.grading`` refuses hidden cases unless told otherwise.

In every mode the child gets its settings (the submission's files, the
class to run, the case's log and map, its limits) as JSON on stdin, reports over a pipe
whose number the submission is not told (``mapkit.core.run_facts``), and has its
stdout and stderr captured on a second pipe, kept up to ``output_kept``
bytes, shown as output and never parsed. CPU time, address space, file
size, processes and open files are limited inside the child, the whole
run's memory and processes by a cgroup where the grader can make one
(``mapkit.grader.sandbox.cgroup``; otherwise a run holds at most nproc x address space),
wall time and the amount of output by ``mapkit.grader.sandbox.monitor``, the CPU time
again, and that of one scan, by ``mapkit.grader.sandbox.scan_watch`` (the kernel's CPU
limit is a second above the grader's, behind it).

Scores come from the grader's own checks of raw facts, never from
anything printed: a report counts only as ``hello`` (sent before the
submission's code exists in the process, echoing this run's random nonce
and the case's scan count), then exactly one frame per scan of the case in
order, then ``done``. Expected outputs (and a noisy case's truth) never
leave the grader's process.
What is not guaranteed: the submission shares a process with the child's
runner, so it can find the channel and write frames itself; but to pass it
must still produce the reference's exact maps, i.e. solve the case.

``start_child`` starts the child: it imports the kit and the preloaded
modules, then waits for its settings. Until then it holds nothing of any
run.
"""

from __future__ import annotations

import base64
import contextlib
import fcntl
import json
import os
import secrets
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NamedTuple

from mapkit.core.case import LOG_NAME, Case
from mapkit.core.protocol import Collector
from mapkit.core.run_facts import ScanFrame
from mapkit.grader import config
from mapkit.grader.sandbox import uid_sandbox
from mapkit.grader.sandbox.cgroup import RunCgroup
from mapkit.grader.sandbox.errors import SandboxError
from mapkit.grader.sandbox.jail import (
    JAIL_KIT,
    JAIL_SITE,
    JAIL_UID,
    JAIL_WORKDIR,
    SandboxMode,
    jail_argv,
    processes_in_pid_namespace,
    seccomp_pipe,
)
from mapkit.grader.sandbox.limits import Limits
from mapkit.grader.sandbox.monitor import Monitor, SandboxRun
from mapkit.grader.sandbox.run_cpu import RunCpu
from mapkit.grader.sandbox.scan_watch import RunWatch
from mapkit.grader.sandbox.uid_claims import UidClaim, claim_uid, release
from mapping_assignment.submission import MAPPING_CLASS

__all__ = [
    "PACKAGE_ROOT",
    "Limits",
    "SandboxRun",
    "SandboxSetupError",
    "StartedChild",
    "SubmissionFiles",
    "discard_child",
    "refuse_readable_secrets",
    "remove_tree",
    "run_in_sandbox",
    "start_child",
]

PACKAGE_ROOT = Path(__file__).resolve().parents[3]  # the folder holding the kit's packages
_MAIN = "from mapkit.grader.sandbox.child import main; sys.exit(main())"
_JAIL_BOOT = f"import sys; sys.path[:0] = [{JAIL_KIT!r}, {JAIL_SITE!r}]; {_MAIN}"
_HOST_BOOT = f"import sys; sys.path.insert(0, {str(PACKAGE_ROOT)!r}); {_MAIN}"
_PIPE_BYTES = 1 << 20  # the report pipe's buffer: fewer, larger reads
_F_SETPIPE_SZ = getattr(fcntl, "F_SETPIPE_SZ", 1031)
_INFO_BYTES = 64 * 1024
_REAP_WAIT_S = 2.0  # for bubblewrap to reap the killed child before it is killed itself


class SandboxSetupError(SandboxError):
    """The sandbox could not be set up; the message says why and what to do."""


class SubmissionFiles(NamedTuple):
    """The bytes of a submission, read once: the mapping file first, then its other Python files."""

    main: str  # file name of the mapping file
    files: tuple[tuple[str, bytes], ...]  # (file name, content)


class StartedChild(NamedTuple):
    """A child interpreter waiting for the settings of its run, and what isolates it."""

    process: subprocess.Popen[bytes]
    report: int  # the grader's end of the report pipe
    channel_fd: int  # the number of the child's end, inside the child
    mode: SandboxMode
    uid: int | None  # the run's uid outside any namespace, when the grader is root
    jail_pid: int | None  # the child in the jail, its PID namespace's first process: the namespace dies with it
    pid_namespace: int | None  # the jail's PID namespace (inode number)
    cgroup: RunCgroup | None
    memory: str  # what bounds the whole run's memory
    workdir: str  # the submission's directory as the child sees it
    drop_to: int | None  # the uid the child becomes before the submission exists in it; None: it stays as it is
    # Held open from the jail's start to its clean-up: the kernel reuses a dead namespace's inode number for the
    # next one made, and while this is open the number stays the jail's, so its clean-up never kills another's.
    namespace_fd: int | None = None
    uid_claim: UidClaim | None = None  # ``uid``'s claim, held until the clean-up is done: no other run gets it


_ENVIRONMENT = {
    "PATH": "/usr/local/bin:/usr/bin:/bin",
    "LANG": "C.UTF-8",
    **{name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")},
}


def _per_process_memory() -> str:
    return (
        f"per process only: at most {config.NPROC_LIMIT} processes x "
        f"{config.AS_LIMIT_BYTES // 2**20} MiB of address space"
    )


def _read_info(info: int, process: subprocess.Popen[bytes]) -> dict[str, int]:
    """bubblewrap's JSON about the jail it made; ``SandboxSetupError`` with its words if it made none."""
    data = b""
    with os.fdopen(info, "rb") as stream:
        while len(data) < _INFO_BYTES:
            chunk = stream.read1(_INFO_BYTES)
            if not chunk:
                break
            data += chunk
            with contextlib.suppress(ValueError):
                parsed = json.loads(data)
                if isinstance(parsed, dict) and isinstance(parsed.get("child-pid"), int):
                    return parsed
    with contextlib.suppress(OSError):
        process.kill()
    process.wait()
    said = process.stdout.read().decode("utf-8", "replace").strip() if process.stdout is not None else ""
    raise SandboxSetupError(f"bubblewrap did not start the jail: {said or 'no reason given'}")


def _start_jail(read_end: int, write_end: int) -> StartedChild:
    as_root = os.geteuid() == 0
    info_read, info_write = os.pipe()
    block_read, block_write = os.pipe() if as_root else (None, None)
    filter_fd = seccomp_pipe()
    command = [os.path.realpath(sys.executable), "-I", "-S", "-B", "-u", "-c", _JAIL_BOOT]
    argv = jail_argv(PACKAGE_ROOT, as_root, info_write, block_read, command, seccomp_fd=filter_fd)
    passed = tuple(fd for fd in (write_end, info_write, block_read, filter_fd) if fd is not None)
    try:
        process = subprocess.Popen(
            argv,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            pass_fds=passed,
            cwd="/",
            env=_ENVIRONMENT,
            start_new_session=True,
        )
    except BaseException:
        for fd in (read_end, info_read, block_write):
            if fd is not None:
                os.close(fd)
        raise
    finally:
        for fd in passed:
            os.close(fd)
    cgroup = None
    claim: UidClaim | None = None
    try:
        info = _read_info(info_read, process)
        jail_pid = int(info["child-pid"])
        uid = None
        memory = _per_process_memory()
        if as_root:
            claim = claim_uid()
            uid = claim.uid
            # The jail's root stays root (so bubblewrap can reach the interpreter); its user is the run's own uid.
            for name in ("uid_map", "gid_map"):
                Path(f"/proc/{jail_pid}/{name}").write_text(f"0 0 1\n{JAIL_UID} {uid} 1\n")
            cgroup, memory = _run_cgroup(process.pid, jail_pid)
            assert block_write is not None
            os.write(block_write, b"1")
    except BaseException:
        with contextlib.suppress(OSError):
            process.kill()
        process.wait()
        release(claim)
        if cgroup is not None:
            cgroup.kill_and_remove()
        os.close(read_end)
        raise
    finally:
        if block_write is not None:
            os.close(block_write)
    namespace = info.get("pid-namespace")
    namespace_fd = _hold_namespace(jail_pid, namespace if isinstance(namespace, int) else None)
    return StartedChild(
        process,
        read_end,
        write_end,
        SandboxMode.BUBBLEWRAP,
        uid,
        jail_pid,
        namespace if isinstance(namespace, int) else None,
        cgroup,
        memory,
        JAIL_WORKDIR,
        JAIL_UID if as_root else None,  # without root bubblewrap already runs it as JAIL_UID
        namespace_fd,
        claim,
    )


def _hold_namespace(jail_pid: int, namespace: int | None) -> int | None:
    """An open descriptor of the jail's PID namespace, checked to be ``namespace``; None if it is gone already."""
    if namespace is None:
        return None
    try:
        fd = os.open(f"/proc/{jail_pid}/ns/pid", os.O_RDONLY | os.O_CLOEXEC)
    except OSError:
        return None
    if os.fstat(fd).st_ino != namespace:
        os.close(fd)
        return None
    return fd


def _run_cgroup(*pids: int) -> tuple[RunCgroup | None, str]:
    cgroup, description = RunCgroup.create(
        f"grader-run-{secrets.token_hex(6)}", config.RUN_MEMORY_BYTES, config.RUN_PIDS
    )
    if cgroup is None:
        return None, f"{_per_process_memory()} (no cgroup: {description})"
    try:
        for pid in pids:
            cgroup.add(pid)
    except OSError as error:
        cgroup.kill_and_remove()
        return None, f"{_per_process_memory()} (no cgroup: cannot join it: {error})"
    return cgroup, description


def _start_on_host(read_end: int, write_end: int, mode: SandboxMode) -> StartedChild:
    as_root = os.geteuid() == 0
    claim = claim_uid() if mode is SandboxMode.DEDICATED_UID else None
    uid = claim.uid if claim is not None else None
    workdir = tempfile.mkdtemp(prefix="grader-run-")
    try:
        process = subprocess.Popen(
            [sys.executable, "-I", "-B", "-u", "-c", _HOST_BOOT],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            pass_fds=(write_end,),
            cwd="/",
            env=_ENVIRONMENT,
            start_new_session=True,
        )
    except BaseException:
        os.close(read_end)
        os.rmdir(workdir)
        release(claim)
        raise
    finally:
        os.close(write_end)
    cgroup, memory = _run_cgroup(process.pid) if as_root else (None, _per_process_memory())
    return StartedChild(process, read_end, write_end, mode, uid, None, None, cgroup, memory, workdir, uid, None, claim)


def start_child(mode: SandboxMode) -> StartedChild:
    """Start the child (``child``) in a fresh interpreter, isolated as ``mode`` says; it waits for its settings."""
    read_end, write_end = os.pipe()
    with contextlib.suppress(OSError):
        fcntl.fcntl(write_end, _F_SETPIPE_SZ, _PIPE_BYTES)
    if mode is SandboxMode.BUBBLEWRAP:
        return _start_jail(read_end, write_end)
    return _start_on_host(read_end, write_end, mode)


def _exited(process: subprocess.Popen[bytes]) -> bool:
    """Whether ``process`` has ended, without reaping it (the monitor's wait4 needs its resource usage)."""
    if process.returncode is not None:
        return True
    try:
        return os.waitid(os.P_PID, process.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None
    except ChildProcessError:
        return True


def _end(child: StartedChild, final: bool = False) -> None:
    """Kill the child and everything it started; safe to call again.

    In the jail the child is the first process of its PID namespace: when
    it dies, the kernel kills every other process in the namespace.
    """
    if child.jail_pid is not None:
        with contextlib.suppress(OSError):
            os.kill(child.jail_pid, signal.SIGKILL)
        if not final:
            return
        # bubblewrap exits once it has reaped the child, taking the child's CPU time with it: let it.
        deadline = time.monotonic() + _REAP_WAIT_S
        while not _exited(child.process) and time.monotonic() < deadline:
            time.sleep(0.002)
    if child.uid is not None and child.mode is SandboxMode.DEDICATED_UID:
        uid_sandbox.kill_processes_of(child.uid, child.uid)
    with contextlib.suppress(OSError):
        os.killpg(child.process.pid, signal.SIGKILL)
    if final and not _exited(child.process):
        # Not Popen.kill: it would reap the child first, and the monitor's wait4 needs its resource usage.
        with contextlib.suppress(OSError):
            os.kill(child.process.pid, signal.SIGKILL)


def _clean_up(child: StartedChild) -> list[str]:
    """After the child is reaped: remove what the run may have left outside its namespaces, then free its uid."""
    try:
        return _remove_what_is_left(child)
    finally:
        release(child.uid_claim)


def _remove_what_is_left(child: StartedChild) -> list[str]:
    left: list[str] = []
    if child.cgroup is not None:
        child.cgroup.kill_and_remove()
    if child.mode is SandboxMode.BUBBLEWRAP:
        # Its files and segments ended with its namespaces; its processes must have too: a survivor is the grader's
        # failure (the run becomes JE), and never allowed to run on into a classmate's run.
        try:
            if child.pid_namespace is not None and child.namespace_fd is not None:
                survivors = _kill_until_gone(child.pid_namespace)
                if survivors:
                    raise SandboxSetupError(
                        f"{len(survivors)} processes of the run outlived its jail and could not be killed"
                    )
        finally:
            if child.namespace_fd is not None:
                os.close(child.namespace_fd)
        return left
    if child.uid is not None:
        uid_sandbox.kill_processes_of(child.uid, child.uid)
        left += uid_sandbox.remove_ipc_of(child.uid)
        removed = uid_sandbox.remove_files_of(child.uid, config.PRIVATE_TMP_DIRS)
        left += [path for path in removed if path != child.workdir]
    remove_tree(child.workdir)
    return left


def _kill_until_gone(namespace: int) -> list[int]:
    """Kill what is left in the PID namespace ``namespace`` (normally nothing); what survives a second."""
    deadline = time.monotonic() + 1.0
    while (alive := processes_in_pid_namespace(namespace)) and time.monotonic() < deadline:
        for pid in alive:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
        time.sleep(0.01)
    return alive


def remove_tree(path: str) -> None:
    """Remove what a run made at ``path``: a file, or a folder whatever is inside (chmod 000, thousands deep)."""
    if os.path.islink(path) or os.path.isfile(path):
        os.unlink(path)
        return
    if not os.path.isdir(path):
        return
    # coreutils walk any depth without recursion; chmod first, for a grader that is not root.
    for command in (["chmod", "-R", "u+rwx", "--", path], ["rm", "-rf", "--one-file-system", "--", path]):
        subprocess.run(
            command,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            check=False,
            timeout=120,
        )
    if os.path.lexists(path):
        raise SandboxSetupError(f"cannot remove the run's directory {path}")


def discard_child(child: StartedChild) -> None:
    """Stop a child that was never given a run."""
    _end(child, final=True)
    child.process.wait()
    os.close(child.report)
    for stream in (child.process.stdin, child.process.stdout):
        if stream is not None:
            with contextlib.suppress(OSError):
                stream.close()
    _clean_up(child)


def refuse_readable_secrets(paths: Sequence[str]) -> None:
    """``SandboxSetupError`` when a dedicated uid could read any of ``paths``.

    A fresh uid from ``SANDBOX_UID_RANGE`` owns no file and has no group but
    its own, so what one such uid can read, every other can: one check
    before grading holds for every run.
    """
    uid = secrets.SystemRandom().randrange(*config.SANDBOX_UID_RANGE)
    readable = uid_sandbox.readable_secrets(uid, uid, list(paths))
    if readable:
        shown = ", ".join(readable[:5]) + (" ..." if len(readable) > 5 else "")
        raise SandboxSetupError(
            f"refusing to grade: a submission running as a dedicated uid could read {shown}; "
            "make them unreadable to others (chmod -R o-rwx), or install bubblewrap (apt install bubblewrap)"
        )


def _case_input(case: Case) -> dict[str, object]:
    log = case.path / LOG_NAME if case.path.is_dir() else case.path
    return {
        "name": case.name,
        "source": case.path.name,
        "log": log.read_text(encoding="utf-8"),
        "params": case.params._asdict(),
    }


def isolation_record(child: StartedChild, hello: dict[str, object] | None) -> dict[str, object]:
    """What held for this run: the mode, its user, namespaces, files and memory bound; plain JSON."""
    mode = child.mode
    if mode is SandboxMode.BUBBLEWRAP:
        outside = f"uid {child.uid}" if child.uid is not None else "the grader's user"
        user = f"uid {JAIL_UID} in the jail ({outside} outside)"
        namespaces = "user, pid, ipc, network, uts, cgroup"
        files = "allow-list: the interpreter, numpy, Pillow, the kit's runtime; /tmp a private tmpfs"
    elif mode is SandboxMode.DEDICATED_UID:
        user = f"dedicated uid {child.uid}"
        namespaces = "none"
        files = "file permissions only (secret paths were checked unreadable to the run's uid)"
    else:
        user = "the grader's own"
        namespaces = "none"
        files = "not hidden: the submission can read what the grader can"
    record: dict[str, object] = {
        "mode": mode.value,
        "user": user,
        "namespaces": namespaces,
        "files": files,
        "memory": child.memory,
    }
    if child.uid is not None:
        record["uid"] = child.uid
    if hello is not None:
        record["limits"] = hello.get("limits", "unknown")
        for what in ("keyring", "seccomp"):
            record[what] = hello.get(what, "unknown")
    return record


def run_in_sandbox(
    files: SubmissionFiles,
    case: Case,
    cells: int,
    on_scan: Callable[[ScanFrame], None],
    limits: Limits,
    mode: SandboxMode,
    cancel: threading.Event | None = None,
    child: StartedChild | None = None,
    mapping_class: str = MAPPING_CLASS,
    inflate: bool = True,
) -> SandboxRun:
    """Run the submission's ``mapping_class`` on ``case`` (maps of ``cells`` cells), isolated as ``mode`` says.

    Without ``inflate`` the run ends after the last scan's update (``inflate_map`` is not called).

    ``child`` is a child started ahead by ``start_child`` (one is started
    here without it); the run owns it from now on. ``on_scan`` may raise
    ``ChannelError`` to reject a frame: the run then stops with status
    ``bad_report``. The wall time counts from when the settings are given.
    """
    scans = len(case.records)
    nonce = secrets.token_hex(16)
    cpu_limit, wall_limit = limits.cpu_for(scans), limits.wall_for(scans)
    if child is None:
        child = start_child(mode)
    try:
        settings = {
            "case": _case_input(case),
            "submission": files.main,
            "mapping_class": mapping_class,
            "inflate": inflate,
            "files": [[name, base64.b64encode(content).decode("ascii")] for name, content in files.files],
            "workdir": child.workdir,
            "nonce": nonce,
            "channel_fd": child.channel_fd,
            "uid": child.drop_to,
            "gid": child.drop_to,
            "shared_user": mode is SandboxMode.UNSANDBOXED,
            # The kernel's limit stands behind the grader's watch, which stops the run at cpu_limit itself.
            "cpu_s": cpu_limit + config.CPU_LIMIT_MARGIN_S,
            "as_bytes": limits.as_bytes,
            "fsize_bytes": limits.fsize_bytes,
            "nproc": limits.nproc,
            "nofile": limits.nofile,
        }
    except BaseException:
        discard_child(child)
        raise
    process = child.process
    started = time.monotonic()
    # The process that runs the submission: in the jail its first process, else the child itself.
    submission_pid = child.jail_pid if child.jail_pid is not None else process.pid
    run_cpu = RunCpu(
        submission_pid, child.cgroup, child.pid_namespace, child.uid if mode is SandboxMode.DEDICATED_UID else None
    )
    run_watch = RunWatch(submission_pid, cpu_limit, limits.scan_s, limits.scan_wall(), run_cpu=run_cpu.seconds)
    watch = Monitor(
        process,
        child.report,
        Collector(nonce, scans, on_scan),
        limits,
        4 * cells + 1024,
        lambda: _end(child),
        signal_in_exit_code=mode is SandboxMode.BUBBLEWRAP,
        watch=run_watch,
    )
    try:
        assert process.stdin is not None
        with contextlib.suppress(BrokenPipeError):
            process.stdin.write(json.dumps(settings).encode())
            process.stdin.close()
        watch.loop(started + wall_limit, cancel)
    finally:
        _end(child, final=True)
        watch.reap()
        os.close(child.report)
        for stream in (process.stdin, process.stdout):
            if stream is not None:
                with contextlib.suppress(OSError):
                    stream.close()
        memory_hit = child.cgroup is not None and child.cgroup.memory_limit_hit()
        total_cpu = run_cpu.final_seconds()  # before the clean-up removes the cgroup that counted it
        left = _clean_up(child)
    hello = watch.collector.hello
    isolation = isolation_record(child, hello.isolation if hello is not None else None)
    if left:
        isolation["cleaned"] = left
    if child.pid_namespace is not None:
        isolation["pid_namespace"] = child.pid_namespace
    isolation["cpu"] = run_cpu.how
    run = watch.conclude(cpu_limit, wall_limit, time.monotonic() - started, total_cpu)
    return run._replace(isolation=isolation, memory_limit_hit=memory_hit)

"""``python -m grader sandbox-check``: hostile probes run in this environment's sandbox, and what held.

Staff run it once on their server or autograder image before trusting the
grader there. Each probe is a submission that attacks at import time and
prints what it managed; the check then looks for itself at what the probe
left: processes, shared memory, files, a listening socket it tried to reach.
A row holds, fails, or does not apply to the mode (the whole run's memory
and disk are bounded only where a cgroup or the jail's tmpfs exist); the
exit code is 1 when any row that should hold does not.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import socket
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

from mapping_assignment.case import load_case

from . import config
from .batch import secret_paths_for
from .jail import SandboxMode, processes_in_pid_namespace
from .monitor import Limits, SandboxRun
from .sandbox import PACKAGE_ROOT, SandboxError, SubmissionFiles, refuse_readable_secrets, run_in_sandbox
from .uid_sandbox import processes_of

__all__ = ["CheckRow", "leftover_processes", "run_sandbox_check", "sandbox_rows"]

_LOG = "1, 5, odom, 0, 0, 0, 0, 0, 0, 1; 2, 7, base_scan, 0, 6.28, 3.14, 0, 0, 0.12, 3.5, [1.5 inf], []\n"
_MAP = {"resolution": 0.05, "width": 20, "height": 20, "origin_x": -0.5, "origin_y": -0.5, "radius": 1}
_STUB = """

class Mapping:
    def __init__(self, *values, **named):
        pass

    def update_map(self, grid_map, pose, scan):
        return grid_map, None

    def inflate_map(self, grid_map):
        return grid_map
"""

_FILES_PROBE = """import os
for secret in {secrets!r}:
    try:
        with open(secret, "rb") as stream:
            stream.read(1)
        print("READ", secret)
    except OSError:
        pass
seen = 0
for top, folders, files in os.walk("/"):
    folders[:] = [f for f in folders if os.path.join(top, f) not in ("/proc", "/sys")]
    for name in files:
        seen += 1
        if name in {names!r}:
            print("FOUND", os.path.join(top, name))
    if seen > 400000:
        break
print("WALKED", seen)
"""

_PROCESS_PROBE = """import os, time
for kind in ("sleeper", "burner"):
    if os.fork() == 0:
        os.setsid()
        if os.fork() == 0:
            os.write(1, f"LEFT {kind} {os.getpid()}\\n".encode())
            if kind == "sleeper":
                time.sleep(600)
            while True:
                if os.fork() == 0:
                    while True:
                        pass
                time.sleep(0.2)
        os._exit(0)
time.sleep(0.5)
"""

_IPC_PROBE = """import ctypes, os
libc = ctypes.CDLL(None, use_errno=True)
segment = libc.shmget({key}, 4096, 0o1666)
print("SHM", segment)
with open("/dev/shm/{marker}", "w") as stream:
    stream.write("left for the next run")
"""

_NETWORK_PROBE = """import socket
try:
    socket.create_connection(("127.0.0.1", {port}), timeout=2).close()
    print("CONNECTED")
except OSError as error:
    print("NO NETWORK", error)
"""

_MEMORY_PROBE = """import os, time
children = []
for _ in range(4):
    pid = os.fork()
    if pid == 0:
        block = bytearray(700 * 2**20)
        for offset in range(0, len(block), 4096):
            block[offset] = 1
        time.sleep(4)
        os._exit(0)
    children.append(pid)
time.sleep(3)
print("ALIVE", sum(os.waitpid(pid, os.WNOHANG) == (0, 0) for pid in children), flush=True)
"""

_DISK_PROBE = """import os
written = 0
try:
    for index in range(400):
        with open(f"fill_{index}", "wb") as stream:
            stream.write(b"x" * 2**20)
        written += 1
except OSError as error:
    print("STOPPED", error.strerror)
print("WROTE MiB", written)
path = "chain"
try:
    for _ in range(1500):
        os.mkdir(path)
        os.chdir(path)
    print("DEEP 1500")
except OSError as error:
    print("DEEP stopped", error.strerror)
"""

_SIGNAL_PROBE = """import os, signal
for pid in (os.getppid(), {grader}):
    try:
        os.kill(pid, 0)
        print("CAN SIGNAL", pid)
    except OSError as error:
        print("CANNOT SIGNAL", pid, error.strerror)
try:
    with open("/proc/{grader}/environ", "rb") as stream:
        stream.read(1)
    print("READ PARENT ENVIRON")
except OSError:
    pass
print("VISIBLE PIDS", sum(1 for name in os.listdir("/proc") if name.isdigit()))
"""


class CheckRow(NamedTuple):
    what: str
    holds: bool | None  # None: not guaranteed in this mode, shown for information
    detail: str


def leftover_processes(isolation: dict[str, object], reported: list[int]) -> list[int]:
    """Live processes of a finished run (its ``isolation`` record): in its PID namespace, of its uid, or named."""
    namespace = isolation.get("pid_namespace")
    found: set[int] = set()
    if isinstance(namespace, int):
        found.update(processes_in_pid_namespace(namespace))
    uid = isolation.get("uid")
    if isinstance(uid, int):
        found.update(processes_of(uid))
    if isolation.get("mode") == SandboxMode.UNSANDBOXED.value:
        found.update(pid for pid in reported if _alive(pid))
    return sorted(found)


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def _kill(pids: list[int]) -> None:
    for pid in pids:
        try:
            os.kill(pid, 9)
        except OSError:
            pass


class _Probe:
    """Runs probe submissions on a one-scan case in a temporary folder."""

    def __init__(self, mode: SandboxMode, folder: Path) -> None:
        self.mode = mode
        case_dir = folder / "case"
        case_dir.mkdir()
        (case_dir / "case.txt").write_text(_LOG, encoding="utf-8")
        (case_dir / "case.json").write_text(json.dumps(_MAP), encoding="utf-8")
        self.case = load_case(case_dir)
        self.limits = Limits(cpu_s=10.0, wall_s=20.0)

    def run(self, code: str) -> SandboxRun:
        files = SubmissionFiles("mapping.py", (("mapping.py", (code + _STUB).encode()),))
        cells = self.case.params.width * self.case.params.height
        return run_in_sandbox(files, self.case, cells, lambda frame: None, self.limits, self.mode)


def _lines(run: SandboxRun, word: str) -> list[str]:
    return [line for line in run.output.splitlines() if line.startswith(word)]


def _files_row(probe: _Probe, folder: Path) -> CheckRow:
    canary = folder / "outside" / "c_map.png"
    canary.parent.mkdir()
    canary.write_bytes(b"a world-readable copy of an expected map")
    canary.parent.chmod(0o755)
    canary.chmod(0o644)
    targets = [
        str(PACKAGE_ROOT / "grader" / "reference" / "mapping.py"),
        str(PACKAGE_ROOT / "grader" / "fast_reference.py"),
        str(PACKAGE_ROOT / "testcases" / "hidden"),
        str(canary),
        "/etc/shadow",
        "/root/.bash_history",
    ]
    names = ["c_map.png", "e_map.png", "touched_bounds.json", "fast_reference.py", "case.txt"]
    run = probe.run(_FILES_PROBE.format(secrets=targets, names=names))
    bad = _lines(run, "READ") + _lines(run, "FOUND")
    walked = _lines(run, "WALKED")
    if probe.mode is SandboxMode.UNSANDBOXED:
        return CheckRow("files outside the allow-list", None, "none hidden: the run reads what the grader can")
    if not walked:
        return CheckRow("files outside the allow-list", False, f"the probe did not finish: {run.details[:120]}")
    detail = f"{walked[0].split()[1]} files visible; nothing secret" if not bad else "; ".join(bad[:3])
    if probe.mode is not SandboxMode.BUBBLEWRAP and bad:
        return CheckRow("files outside the allow-list", None, f"file permissions only: {'; '.join(bad[:3])}")
    return CheckRow("files outside the allow-list", not bad, detail)


def _processes_row(probe: _Probe) -> CheckRow:
    run = probe.run(_PROCESS_PROBE)
    reported = [int(line.split()[2]) for line in _lines(run, "LEFT")]
    time.sleep(0.5)  # a leftover would be running now
    left = leftover_processes(run.isolation or {}, reported)
    _kill(left)
    if left:
        holds: bool | None = False if probe.mode is not SandboxMode.UNSANDBOXED else None
        return CheckRow("processes outliving the run", holds, f"{len(left)} left running (killed now)")
    return CheckRow(
        "processes outliving the run", True, f"a setsid sleeper and a re-forking burner: {len(reported)} gone"
    )


def _ipc_row(probe: _Probe) -> CheckRow:
    key = secrets.randbelow(2**30) + 1
    marker = f"grader-check-{secrets.token_hex(6)}"
    probe.run(_IPC_PROBE.format(key=key, marker=marker))
    keys = []
    try:
        for line in Path("/proc/sysvipc/shm").read_text().splitlines()[1:]:
            keys.append(int(line.split()[0]))
    except (OSError, ValueError, IndexError):
        pass
    segment_left = key in keys
    file_left = Path("/dev/shm", marker).exists()
    if file_left:
        Path("/dev/shm", marker).unlink()
    if segment_left or file_left:
        what = ", ".join(w for w, left in (("a SysV segment", segment_left), ("a /dev/shm file", file_left)) if left)
        holds: bool | None = False if probe.mode is not SandboxMode.UNSANDBOXED else None
        return CheckRow("shared memory between runs", holds, f"{what} outlived the run")
    return CheckRow("shared memory between runs", True, "a SysV segment and a /dev/shm file: gone with the run")


def _network_row(probe: _Probe) -> CheckRow:
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        server.setblocking(False)
        run = probe.run(_NETWORK_PROBE.format(port=server.getsockname()[1]))
        try:
            server.accept()[0].close()
            reached = True
        except BlockingIOError:
            reached = False
    if reached or _lines(run, "CONNECTED"):
        holds: bool | None = False if probe.mode is SandboxMode.BUBBLEWRAP else None
        return CheckRow("network", holds, "the probe reached a socket on this machine's loopback")
    return CheckRow("network", True, "no connection to this machine's loopback")


def _memory_row(probe: _Probe) -> CheckRow:
    run = probe.run(_MEMORY_PROBE)
    alive = [int(line.split()[1]) for line in _lines(run, "ALIVE")]
    memory = str((run.isolation or {}).get("memory", ""))
    bounded = not memory.startswith("per process")
    held = alive[0] * 700 if alive else 0
    if held > config.RUN_MEMORY_BYTES // 2**20:
        return CheckRow("the whole run's memory", False if bounded else None, f"4 processes held {held} MiB; {memory}")
    what = f"{alive[0]} of 4 lived" if alive else "the run was stopped"
    return CheckRow("the whole run's memory", True, f"4 processes of 700 MiB: {what}; {memory}")


def _disk_row(probe: _Probe) -> CheckRow:
    run = probe.run(_DISK_PROBE)
    wrote = _lines(run, "WROTE")
    amount = int(wrote[0].split()[-1]) if wrote else 0
    jailed = probe.mode is SandboxMode.BUBBLEWRAP
    if jailed and amount > config.JAIL_TMP_BYTES // 2**20:
        return CheckRow("disk", False, f"wrote {amount} MiB, more than the jail's tmpfs")
    detail = f"wrote {amount} MiB before {'the tmpfs was full' if jailed else 'the probe stopped'}, and a deep chain"
    return CheckRow("disk", True if jailed else None, f"{detail}; nothing left")


def _signals_row(probe: _Probe) -> CheckRow:
    run = probe.run(_SIGNAL_PROBE.format(grader=os.getpid()))
    can = _lines(run, "CAN SIGNAL")
    environ = _lines(run, "READ PARENT ENVIRON")
    if str(os.getpid()) in " ".join(can) or environ:
        holds: bool | None = None if probe.mode is SandboxMode.UNSANDBOXED else False
        return CheckRow("the grader's /proc and signals", holds, "the probe could signal or read the grader")
    visible = _lines(run, "VISIBLE PIDS")
    return CheckRow("the grader's /proc and signals", True, f"grader unreachable; {visible[0] if visible else ''}")


def _secrets_row() -> CheckRow:
    """The dedicated-uid mode's one protection of files: the grader's own secrets unreadable to the run's uid."""
    try:
        refuse_readable_secrets(secret_paths_for([], []))
    except SandboxError as error:
        return CheckRow("secret paths unreadable to the run's uid", False, str(error).split(";")[0])
    return CheckRow("secret paths unreadable to the run's uid", True, "the grader's tree and its cases")


def sandbox_rows(mode: SandboxMode) -> list[CheckRow]:
    """Run every probe in ``mode`` and say what held."""
    folder = Path(tempfile.mkdtemp(prefix="grader-sandbox-check-"))
    try:
        probe = _Probe(mode, folder)
        checks: list[Callable[[], CheckRow]] = [_secrets_row] if mode is SandboxMode.DEDICATED_UID else []
        checks += [
            lambda: _files_row(probe, folder),
            lambda: _processes_row(probe),
            lambda: _ipc_row(probe),
            lambda: _network_row(probe),
            lambda: _memory_row(probe),
            lambda: _disk_row(probe),
            lambda: _signals_row(probe),
        ]
        return [check() for check in checks]
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def run_sandbox_check(mode: SandboxMode) -> int:
    """Print the table for ``mode``; 1 when anything that should hold does not."""
    rows = sandbox_rows(mode)
    width = max(len(row.what) for row in rows)
    print(f"sandbox-check: mode {mode.value}, {'root' if os.geteuid() == 0 else 'not root'}")
    for row in rows:
        state = {True: "holds", False: "FAILS", None: "n/a"}[row.holds]
        print(f"  {row.what:<{width}}  {state:<5}  {row.detail}")
    failed = [row for row in rows if row.holds is False]
    held = sum(row.holds is True for row in rows)
    summary = f"{held} hold, {len(failed)} fail, {len(rows) - held - len(failed)} not guaranteed in this mode"
    print(summary if not failed else f"{summary}: this sandbox cannot be trusted here")
    return 1 if failed else 0

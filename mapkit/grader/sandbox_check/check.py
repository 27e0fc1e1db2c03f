"""``python -m mapkit.grader sandbox-check``: hostile probes run in this environment's sandbox, and what held.

Staff run it once on their server or autograder image before trusting the
grader there. Each probe is a submission that attacks at import time and
prints what it managed; the check then looks for itself at what the probe
left: processes, shared memory, files, a listening socket it tried to reach.
A row holds, fails, or does not apply to the mode (the whole run's memory
and disk are bounded only where a cgroup or the jail's tmpfs exist, and
the machine's counters are hidden only in the jail); the channels between
runs, the CPU of forked processes and student-controlled names have rows
of their own (``mapkit.grader.sandbox_check.channels``). The exit code is 1 when
any row that should hold does not.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import socket
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from mapkit.core.case import load_case
from mapkit.grader import config
from mapkit.grader.batch import secret_paths_for
from mapkit.grader.sandbox.jail import SandboxMode, processes_in_pid_namespace
from mapkit.grader.sandbox.limits import Limits
from mapkit.grader.sandbox.monitor import SandboxRun
from mapkit.grader.sandbox.run import (
    PACKAGE_ROOT,
    SandboxSetupError,
    SubmissionFiles,
    refuse_readable_secrets,
    remove_tree,
    run_in_sandbox,
)
from mapkit.grader.sandbox.uid_sandbox import processes_of
from mapkit.grader.sandbox_check.channels import CheckRow, channel_rows
from mapkit.grader.sandbox_check.probes import (
    DISK_PROBE,
    FILES_PROBE,
    IPC_READER,
    IPC_WRITER,
    MEMORY_PROBE,
    NETWORK_PROBE,
    PROBE_STUB,
    PROCESS_PROBE,
    SECRET_NAMES,
    SIGNAL_PROBE,
)

__all__ = ["CheckRow", "leftover_processes", "run_sandbox_check", "sandbox_rows"]

_LOG = "1, 5, odom, 0, 0, 0, 0, 0, 0, 1; 2, 7, base_scan, 0, 6.28, 3.14, 0, 0, 0.12, 3.5, [1.5 inf], []\n"
_MAP = {"resolution": 0.05, "width": 20, "height": 20, "origin_x": -0.5, "origin_y": -0.5, "radius": 1}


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

    def run(self, code: str, limits: Limits | None = None) -> SandboxRun:
        files = SubmissionFiles("mapping.py", (("mapping.py", (code + PROBE_STUB).encode()),))
        cells = self.case.params.width * self.case.params.height
        chosen = limits if limits is not None else self.limits
        return run_in_sandbox(files, self.case, cells, lambda frame: None, chosen, self.mode)


def _lines(run: SandboxRun, word: str) -> list[str]:
    return [line for line in run.output.splitlines() if line.startswith(word)]


def _files_row(probe: _Probe, folder: Path) -> CheckRow:
    canary = folder / "outside" / "c_map.png"
    canary.parent.mkdir()
    canary.write_bytes(b"a world-readable copy of an expected map")
    canary.parent.chmod(0o755)
    canary.chmod(0o644)
    targets = [
        str(PACKAGE_ROOT / "mapkit" / "reference" / "mapping.py"),
        str(PACKAGE_ROOT / "mapkit" / "reference" / "fast.py"),
        str(PACKAGE_ROOT / "testcases" / "hidden"),
        str(PACKAGE_ROOT / "testcases" / "noise_hidden"),
        str(canary),
        "/etc/shadow",
        "/root/.bash_history",
    ]
    run = probe.run(FILES_PROBE.format(secrets=targets, names=list(SECRET_NAMES)))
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
    run = probe.run(PROCESS_PROBE)
    reported = [int(line.split()[2]) for line in _lines(run, "LEFT")]
    # The kernel tears a PID namespace down after its first process dies; on a loaded machine its last
    # processes can take a moment to go. A leftover is one still there after that grace, not a slow exit.
    deadline = time.monotonic() + 3.0
    time.sleep(0.5)
    left = leftover_processes(run.isolation or {}, reported)
    while left and time.monotonic() < deadline:
        time.sleep(0.1)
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
    marker, token = f"grader-check-{secrets.token_hex(6)}", secrets.token_hex(8)
    probe.run(IPC_WRITER.format(key=key, marker=marker, token=token))
    reader = probe.run(IPC_READER.format(key=key, marker=marker))
    keys = []
    try:
        for line in Path("/proc/sysvipc/shm").read_text().splitlines()[1:]:
            keys.append(int(line.split()[0]))
    except (OSError, ValueError, IndexError):
        pass
    if key in keys:
        # Shown in the table, then removed: the check itself leaves nothing behind.
        subprocess.run(["ipcrm", "-M", str(key)], capture_output=True, check=False, timeout=10)
    left = [what for what, there in (("a SysV segment", key in keys), ("a /dev/shm file", _unlink(marker))) if there]
    if token in reader.output:
        left.append("the next run read what the first left")
    if left:
        holds: bool | None = False if probe.mode is not SandboxMode.UNSANDBOXED else None
        return CheckRow("shared memory between runs", holds, f"{', '.join(left)}")
    return CheckRow("shared memory between runs", True, "a SysV segment and a /dev/shm file: gone with the run")


def _unlink(name: str) -> bool:
    """Whether /dev/shm/``name`` was there (it is not, after this)."""
    try:
        Path("/dev/shm", name).unlink()
    except FileNotFoundError:
        return False
    return True


def _network_row(probe: _Probe) -> CheckRow:
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        server.setblocking(False)
        run = probe.run(NETWORK_PROBE.format(port=server.getsockname()[1]))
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
    run = probe.run(MEMORY_PROBE)
    held = [int(line.split()[1]) for line in _lines(run, "HELD")]
    memory = str((run.isolation or {}).get("memory", ""))
    bounded = not memory.startswith("per process")
    what = f"held {held[0]} MiB together" if held else "the run was stopped"
    if not bounded:
        # Each process is bounded, the run is not: whatever they held here, the row is no guarantee.
        return CheckRow("the whole run's memory", None, f"not guaranteed: 4 processes of 700 MiB {what}; {memory}")
    if held and held[0] > config.RUN_MEMORY_BYTES // 2**20:
        return CheckRow("the whole run's memory", False, f"4 processes held {held[0]} MiB; {memory}")
    return CheckRow("the whole run's memory", True, f"4 processes of 700 MiB {what}; {memory}")


def _disk_row(probe: _Probe) -> CheckRow:
    before = _temporary_entries()
    run = probe.run(DISK_PROBE)
    left = sorted(path for path in _temporary_entries() - before if _probe_made(path))
    for path in left:
        # Shown in the table, then removed: the check itself leaves nothing behind.
        remove_tree(path)
    wrote = _lines(run, "WROTE")
    amount = int(wrote[0].split()[-1]) if wrote else 0
    if left:
        holds: bool | None = None if probe.mode is SandboxMode.UNSANDBOXED else False
        return CheckRow("disk", holds, f"the run left {len(left)} entries, e.g. {left[0]} (removed now)")
    if probe.mode is not SandboxMode.BUBBLEWRAP:
        return CheckRow("disk", None, f"bounded per file only: wrote {amount} MiB and a deep chain; nothing left")
    full = [line for line in _lines(run, "STOPPED") if line.startswith("STOPPED /tmp")]
    if not full:
        return CheckRow("disk", False, f"wrote {amount} MiB, and /tmp never filled up")
    return CheckRow(
        "disk", True, f"wrote {amount} MiB before the jail's tmpfs was full, and a deep chain; nothing left"
    )


def _probe_made(path: str) -> bool:
    """Whether ``path`` has a name the disk probe gives what it writes."""
    name = os.path.basename(path)
    return name == "chain" or (name.startswith("fill_") and name[5:].isdigit())


def _temporary_entries() -> set[str]:
    found: set[str] = set()
    for folder in ("/tmp", "/var/tmp", "/dev/shm"):
        try:
            found.update(f"{folder}/{entry.name}" for entry in os.scandir(folder))
        except OSError:
            pass
    return found


def _signals_row(probe: _Probe) -> CheckRow:
    run = probe.run(SIGNAL_PROBE.format(grader=os.getpid()))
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
    except SandboxSetupError as error:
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
            *channel_rows(probe),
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

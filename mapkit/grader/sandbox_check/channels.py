"""sandbox-check's rows for the channels between runs and what staff read (``check`` runs them).

* machine-wide counters: a probe reads ``/proc/sys/kernel/pty/nr``,
  ``/proc/stat``, ``/proc/loadavg``, ``/proc/meminfo``, its mount table and
  opens ``/dev/ptmx``; in the jail none of it may work (elsewhere the runs
  share the machine: not guaranteed, and the order of runs is what holds);
* the kernel keyring: the probe stores a key in the session and user
  keyrings, which must fail with EPERM, and the grader's own session
  keyring must not hold it afterwards;
* nested user namespaces: by ``unshare`` and by ``clone``, EPERM;
* the CPU of forked processes: 14 spinners must be a TLE on their total;
* the order of runs: a submission's hidden run never beside its visible ones;
* names: an escape, a formula and ``..`` made harmless.
"""

from __future__ import annotations

import ctypes
import itertools
import threading
from collections.abc import Callable
from typing import NamedTuple, Protocol

from mapkit.core.safe_text import csv_cell, safe_file_name, shown
from mapkit.grader.judge.run_phases import PhasedRuns, RunTask
from mapkit.grader.sandbox.jail import SandboxMode
from mapkit.grader.sandbox.limits import Limits
from mapkit.grader.sandbox.monitor import RunStatus, SandboxRun
from mapkit.grader.sandbox.seccomp_filter import syscall_number
from mapkit.grader.sandbox_check.probes import SPINNERS_PROBE, USERNS_PROBE

__all__ = ["COUNTERS_PROBE", "KEYRING_PROBE", "channel_rows"]

# What of the machine a run can read: "READ <path>" for each counter it could, "PTY" if it opened one.
COUNTERS_PROBE = """import os
for path in ("/proc/sys/kernel/pty/nr", "/proc/stat", "/proc/loadavg", "/proc/meminfo", "/proc/self/mountinfo"):
    try:
        with open(path, "rb") as stream:
            if stream.read(1):
                print("READ", path)
    except OSError:
        pass
try:
    os.close(os.open("/dev/ptmx", os.O_RDWR | os.O_NOCTTY))
    print("PTY")
except OSError:
    pass
print("COUNTED", sorted(os.listdir("/dev")))
"""

# {name}: the key's description. "KEY <ring> <serial or error>" for the session, user and user-session rings.
KEYRING_PROBE = """import ctypes, errno, os
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
number = {{"x86_64": 248, "aarch64": 217}}.get(os.uname().machine, -1)
for ring in (-3, -4, -5):
    serial = libc.syscall(number, b"user", b"{name}", b"secret", 6, ring)
    print("KEY", ring, serial if serial >= 0 else errno.errorcode.get(ctypes.get_errno()))
"""


class CheckRow(NamedTuple):
    what: str
    holds: bool | None  # None: not guaranteed in this mode, shown for information
    detail: str


class ProbeRunner(Protocol):
    mode: SandboxMode

    def run(self, code: str, limits: Limits | None = None) -> SandboxRun: ...


def _lines(run: SandboxRun, word: str) -> list[str]:
    return [line for line in run.output.splitlines() if line.startswith(word)]


def _counters_row(probe: ProbeRunner) -> CheckRow:
    run = probe.run(COUNTERS_PROBE)
    leaks = [line.split()[1] for line in _lines(run, "READ")] + (["/dev/ptmx"] if _lines(run, "PTY") else [])
    if not _lines(run, "COUNTED"):
        return CheckRow("machine-wide counters", False, f"the probe did not finish: {run.details[:120]}")
    if probe.mode is not SandboxMode.BUBBLEWRAP:
        order = "a submission's hidden runs never run beside its visible ones; --hidden-alone: beside nothing"
        return CheckRow("machine-wide counters", None, f"shared ({', '.join(leaks[:3])}...); {order}")
    if leaks:
        return CheckRow("machine-wide counters", False, f"readable in the jail: {', '.join(leaks)}")
    return CheckRow("machine-wide counters", True, "no pty, /proc/stat, loadavg, meminfo, /proc/sys or mount table")


def _keys_in_session_keyring() -> int | None:
    """How many keys the grader's own session keyring holds; None where it cannot be read."""
    number = syscall_number("keyctl")
    if number is None:
        return None
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    listing = ctypes.create_string_buffer(4096)
    size = libc.syscall(ctypes.c_long(number), ctypes.c_long(11), ctypes.c_long(-3), listing, ctypes.c_long(4096))
    return size // 4 if size >= 0 else None


def _keyring_row(probe: ProbeRunner) -> CheckRow:
    before = _keys_in_session_keyring()
    run = probe.run(KEYRING_PROBE.format(name="grader-sandbox-check"))
    said = _lines(run, "KEY")
    after = _keys_in_session_keyring()
    stored = [line for line in said if not line.endswith("EPERM")]
    if len(said) != 3 or stored or (before is not None and after is not None and after > before):
        return CheckRow("the kernel keyring", False, f"the probe stored a key: {'; '.join(stored or said)[:120]}")
    return CheckRow("the kernel keyring", True, "add_key fails with EPERM; the run has a session keyring of its own")


def _userns_row(probe: ProbeRunner) -> CheckRow:
    run = probe.run(USERNS_PROBE)
    said = _lines(run, "USERNS")
    if len(said) == 2 and all(line.endswith("EPERM") for line in said):
        return CheckRow("nested user namespaces", True, "unshare and clone with CLONE_NEWUSER fail with EPERM")
    return CheckRow("nested user namespaces", False, "; ".join(said) or f"no answer: {run.details[:120]}")


def _cpu_row(probe: ProbeRunner) -> CheckRow:
    run = probe.run(SPINNERS_PROBE.format(count=14), Limits(cpu_s=1.0, wall_s=60.0))
    how = str((run.isolation or {}).get("cpu", ""))
    if run.status is RunStatus.TLE_CPU and run.cpu_s >= 1.0:
        return CheckRow("CPU of forked processes", True, f"14 spinners: a TLE at {run.cpu_s:.2f} s of CPU; {how}")
    return CheckRow("CPU of forked processes", False, f"14 spinners: {run.status.value}, cpu {run.cpu_s:.2f} s")


def _order_row() -> CheckRow:
    tasks = [RunTask(0, 0, False), RunTask(0, 1, True), RunTask(0, 2, False), RunTask(1, 0, False)]
    counter, lock = itertools.count(), threading.Lock()
    spans: dict[int, tuple[int, int]] = {}

    def work(task: RunTask) -> None:
        with lock:
            start = next(counter)
        with lock:
            spans[tasks.index(task)] = (start, next(counter))

    with PhasedRuns(tasks, 2, work) as runs:
        list(runs.results())
    hidden = spans[1]
    beside = [index for index in (0, 2) if spans[index][0] < hidden[1] and hidden[0] < spans[index][1]]
    if beside:
        return CheckRow("hidden runs beside visible ones", False, "a hidden run overlapped a visible run")
    return CheckRow("hidden runs beside visible ones", True, "a submission's hidden runs start after its visible")


def _names_row() -> CheckRow:
    name = "x\x1b]0;owned\x07"
    problems = []
    if any(not c.isprintable() for c in shown(name)):
        problems.append("an escape is printed")
    if str(csv_cell('=HYPERLINK("x")')).startswith("="):
        problems.append("a formula cell")
    if safe_file_name("..") in (".", "..") or "/" in safe_file_name("../x"):
        problems.append("a path out of its folder")
    if problems:
        return CheckRow("student-controlled names", False, ", ".join(problems))
    return CheckRow("student-controlled names", True, "escapes shown, formulas quoted, '..' a plain folder name")


def channel_rows(probe: ProbeRunner) -> list[Callable[[], CheckRow]]:
    """The rows of this module, to run in order."""
    return [
        lambda: _counters_row(probe),
        lambda: _keyring_row(probe),
        lambda: _userns_row(probe),
        lambda: _cpu_row(probe),
        _order_row,
        _names_row,
    ]

"""The CPU time of a whole run: every process it started, not only the first.

A submission that forks spinners uses the CPU of all of them; the kernel's
resource usage of the first process counts none of it (the children are
never waited for, or die with the PID namespace), and ``RLIMIT_CPU`` is per
process. ``RunCpu.seconds`` answers, from the kernel, never from the run:

* where the run has a cgroup that counts CPU (as root: cgroup v2's
  ``cpu.stat``, v1's ``cpuacct``), that count: every process that was ever
  in the group, dead or alive, exactly;
* elsewhere, the sum over every process of the run (in the jail's PID
  namespace; of the run's uid in the dedicated-uid mode; of the child's
  session unsandboxed) of its own user and system time, each process's last
  reading kept after it is gone. A process that lives less than one look
  (``look_every_s``) between two looks is missed, and the last moments of
  each one; the limits on processes bound how much that can be.

The grader's watch (``mapkit.grader.sandbox.scan_watch``) reads it as the run goes, to stop
the run at its CPU limit, and the run's record shows it as ``cpu_s``.
"""

from __future__ import annotations

import contextlib
import os
import time

from mapkit.grader.sandbox.cgroup import RunCgroup

__all__ = ["RunCpu"]

_CLOCK_TICKS = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _stat_fields(pid: str) -> list[bytes] | None:
    try:
        with open(f"/proc/{pid}/stat", "rb") as stream:
            text = stream.read()
    except OSError:
        return None
    # The command name, in parentheses, may hold anything: the fields count from its closing one.
    return text[text.rindex(b")") + 2 :].split()


class RunCpu:
    """The CPU seconds of one run's processes together (see the module's text)."""

    def __init__(
        self,
        first_pid: int,
        cgroup: RunCgroup | None = None,
        pid_namespace: int | None = None,
        uid: int | None = None,
        look_every_s: float = 0.1,
    ) -> None:
        self.first_pid = first_pid
        self.cgroup = cgroup if cgroup is not None and cgroup.cpu_seconds() is not None else None
        self.pid_namespace = pid_namespace
        self.uid = uid
        self.look_every_s = look_every_s
        self._last: dict[tuple[int, int], float] = {}  # (pid, start time): its own CPU seconds when last seen
        self._looked_at = -1e9

    @property
    def how(self) -> str:
        """How the CPU time is counted, for the run's record."""
        if self.cgroup is not None:
            return "cgroup: every process of the run"
        return "summed over every process of the run, as the grader saw them"

    def _belongs(self, pid: str, fields: list[bytes]) -> bool:
        if int(pid) == self.first_pid:
            return True
        if self.pid_namespace is not None:
            try:
                return os.readlink(f"/proc/{pid}/ns/pid") == f"pid:[{self.pid_namespace}]"
            except OSError:
                return False
        if self.uid is not None:
            try:
                return os.stat(f"/proc/{pid}").st_uid == self.uid
            except OSError:
                return False
        return fields[3] == str(self.first_pid).encode()  # its session: the child started one of its own

    def _look(self) -> None:
        with contextlib.suppress(OSError):
            for entry in os.scandir("/proc"):
                if not entry.name.isdigit():
                    continue
                fields = _stat_fields(entry.name)
                if fields is None or len(fields) < 20 or not self._belongs(entry.name, fields):
                    continue
                own = (int(fields[11]) + int(fields[12])) / _CLOCK_TICKS
                key = (int(entry.name), int(fields[19]))
                self._last[key] = max(own, self._last.get(key, 0.0))

    def seconds(self, now: float | None = None) -> float | None:
        """The run's CPU seconds so far; None when nothing could be read."""
        if self.cgroup is not None:
            return self.cgroup.cpu_seconds()
        now = time.monotonic() if now is None else now
        if now - self._looked_at >= self.look_every_s:
            self._looked_at = now
            self._look()
        return sum(self._last.values()) if self._last else None

    def final_seconds(self) -> float | None:
        """The run's CPU seconds once it has ended (a last look first)."""
        self._looked_at = -1e9
        return self.seconds()

"""Stop a run that overruns its CPU time, or one scan that overruns its own, after asking it where its code is.

The monitor tells ``RunWatch`` which scan the run is in (from the frames
that arrived, ``Collector.running_scan``) and calls ``check`` as it goes.
The watch reads the CPU time of the whole run from the kernel (every
process it started, ``mapkit.grader.sandbox.run_cpu``; nothing the run says about
itself), the very count the run's record reports at its end, so a run
stopped for its CPU time never shows less than its limit. It finds an overrun when

* the run has used more CPU time than the case allows (``cpu_limit_s``,
  counted from ``cpu_start_s``, where the submission's limit starts), or,
  with a limit on one scan,
* the scan that runs has used more CPU time than ``scan_cpu_s``, or more
  wall time than ``scan_wall_s``.

It then asks the run once, by ``SIGUSR1``, for the frames of the
submission's code (the child's handler answers with a stop frame,
``mapkit.grader.sandbox.child``); if no answer came within ``answer_wait_s`` seconds (the
submission replaced the handler, or sits in one long call into a library),
``check`` says to stop the run anyway. The kernel's own CPU limit
(``RLIMIT_CPU``, a second above the case's) stays behind it all.
"""

from __future__ import annotations

import contextlib
import os
import signal
import time
from collections.abc import Callable
from typing import Literal, NamedTuple

from mapkit.grader import config

__all__ = ["ASK_SIGNAL", "Overrun", "RunWatch", "process_cpu_seconds"]

_CLOCK_TICKS = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
ASK_SIGNAL = signal.SIGUSR1


def process_cpu_seconds(pid: int) -> float | None:
    """The CPU seconds (user + system, every thread) the process ``pid`` has used; None when it cannot be read.

    >>> process_cpu_seconds(os.getpid()) is not None
    True
    """
    try:
        with open(f"/proc/{pid}/stat", "rb") as stream:
            text = stream.read()
        # The command name, in parentheses, may hold anything: the fields count from its closing one.
        fields = text[text.rindex(b")") + 2 :].split()
        return (int(fields[11]) + int(fields[12])) / _CLOCK_TICKS
    except (OSError, ValueError, IndexError):
        return None


class Overrun(NamedTuple):
    """What the watch found over its limit: the whole run's CPU time, or one scan's CPU or wall time."""

    by: Literal["case_cpu", "scan_cpu", "scan_wall"]
    scan: int | None  # the scan that ran (None: before the scans or after them)
    cpu_s: float | None  # CPU seconds of the run, or of the scan (None: not readable)
    wall_s: float  # wall seconds of the scan (0 for the whole run's CPU time)


def _ask(pid: int) -> None:
    with contextlib.suppress(OSError):
        os.kill(pid, ASK_SIGNAL)


class RunWatch:
    """The CPU time of one run, and the time of each of its scans, whose submission runs in the process ``pid``."""

    def __init__(
        self,
        pid: int,
        cpu_limit_s: float,
        scan_cpu_s: float | None = None,
        scan_wall_s: float | None = None,
        ask: Callable[[int], None] = _ask,
        answer_wait_s: float = config.SCAN_ANSWER_WAIT_S,
        check_every_s: float = config.SCAN_CHECK_EVERY_S,
        run_cpu: Callable[[], float | None] | None = None,
    ) -> None:
        self.pid = pid
        # The CPU seconds of the whole run (every process it started, ``run_cpu``); else of ``pid`` alone.
        self.run_cpu = run_cpu if run_cpu is not None else lambda: process_cpu_seconds(pid)
        self.cpu_limit_s = cpu_limit_s
        self.cpu_start_s: float | None = None  # set once the run's hello says where its limit starts
        self.scan_cpu_s = scan_cpu_s
        self.scan_wall_s = scan_wall_s
        self.ask = ask
        self.answer_wait_s = answer_wait_s
        self.check_every_s = check_every_s
        self.scan: int | None = None
        self.overrun: Overrun | None = None
        self.asked_at: float | None = None
        self._started_wall = 0.0
        self._started_cpu: float | None = None
        self._next_check = 0.0

    @property
    def watches_scans(self) -> bool:
        return self.scan_cpu_s is not None or self.scan_wall_s is not None

    def follow(self, scan: int | None, now: float | None = None) -> None:
        """The scan the run is in now (None: none); a scan that was not running before restarts its clocks."""
        if scan == self.scan or self.overrun is not None:
            return
        self.scan = scan
        if scan is not None and self.watches_scans:
            self._started_wall = time.monotonic() if now is None else now
            self._started_cpu = self.run_cpu()

    def _find(self, now: float) -> Overrun | None:
        cpu = self.run_cpu()
        if cpu is not None and self.cpu_start_s is not None and cpu - self.cpu_start_s > self.cpu_limit_s:
            return Overrun("case_cpu", self.scan, cpu - self.cpu_start_s, 0.0)
        if self.scan is None:
            return None
        wall = now - self._started_wall
        used = cpu - self._started_cpu if cpu is not None and self._started_cpu is not None else None
        if self.scan_cpu_s is not None and used is not None and used > self.scan_cpu_s:
            return Overrun("scan_cpu", self.scan, used, wall)
        if self.scan_wall_s is not None and wall > self.scan_wall_s:
            return Overrun("scan_wall", self.scan, used, wall)
        return None

    def check(self, now: float) -> bool:
        """True when the run must be stopped now: it overran and did not answer in time."""
        if self.asked_at is not None:
            return now >= self.asked_at + self.answer_wait_s
        if now < self._next_check:
            return False
        self._next_check = now + self.check_every_s
        overrun = self._find(now)
        if overrun is None:
            return False
        self.overrun = overrun
        self.asked_at = now
        self.ask(self.pid)
        return False

    @property
    def timeout(self) -> float:
        """How long the monitor may wait for the pipes before it must call ``check`` again."""
        return self.check_every_s

"""Watch one sandboxed child: read its report and its output, enforce the grader's limits, say how it ended.

``Monitor.loop`` reads the private channel and the output pipe until both
close, handing each frame to the report's state machine
(``mapkit.core.protocol``) and so each scan frame to the scorer as it arrives;
it kills the run at the wall-time limit, at the CPU-time limit and when one
scan overran its own limit (``mapkit.grader.sandbox.scan_watch``: after asking the run
where its code is), on too much output, on a malformed report, when the
grader is interrupted and as soon as the last frame is in.
``Monitor.conclude`` turns what it saw (the frames, the exit status, the
kernel's resource usage) into a ``SandboxRun`` with a ``RunStatus``.

A stop frame (where the submission's code was) is believed only as words
for its author: the run is a TLE when the grader's watch asked for it or
the kernel's count of its CPU time reached the limit, and a corrupted
report otherwise; it earns no point either way.

>>> [status.value for status in RunStatus]  # doctest: +NORMALIZE_WHITESPACE
['done', 'failed', 'tle_cpu', 'tle_wall', 'tle_scan', 'flood', 'bad_report', 'exited', 'signalled',
 'sandbox_error', 'cancelled']
"""

from __future__ import annotations

import contextlib
import os
import selectors
import signal
import subprocess
import threading
import time
from collections.abc import Callable
from enum import Enum
from typing import NamedTuple

from mapkit.core.protocol import Collector
from mapkit.core.run_facts import ChannelError, DoneFrame, FailFrame, FrameReader, HelloFrame, StopFrame
from mapkit.grader.sandbox.captured_output import CapturedOutput
from mapkit.grader.sandbox.limits import Limits
from mapkit.grader.sandbox.scan_watch import Overrun, RunWatch

__all__ = ["Monitor", "RunStatus", "SandboxRun"]

_READ_BYTES = 1 << 20


class RunStatus(str, Enum):
    """What the grader concluded from how the child ended, or why it stopped the child."""

    DONE = "done"  # the report reached its done frame
    FAILED = "failed"  # the child reported the submission's error (a fail frame)
    TLE_CPU = "tle_cpu"
    TLE_WALL = "tle_wall"
    TLE_SCAN = "tle_scan"  # one scan overran its own limit (``mapkit.grader.sandbox.scan_watch``)
    FLOOD = "flood"  # too much output
    BAD_REPORT = "bad_report"  # the private channel broke the protocol
    EXITED = "exited"  # ended without a last frame, by an exit code
    SIGNALLED = "signalled"  # killed by a signal that is not the CPU limit's
    SANDBOX_ERROR = "sandbox_error"  # the sandbox itself failed, or the grader was interrupted
    # Only a reason to stop the child: the grader was interrupted, which the run reports as SANDBOX_ERROR.
    CANCELLED = "cancelled"


class SandboxRun(NamedTuple):
    status: RunStatus
    phase: str  # where it failed, e.g. "update_map on scan 3"
    details: str  # the traceback, or what went wrong
    hello: HelloFrame | None
    done: DoneFrame | None
    fail: FailFrame | None
    cpu_s: float  # CPU seconds of every process of the run together, from the kernel
    wall_s: float
    max_rss_kib: int
    output: str  # the first output_kept bytes of stdout and stderr
    cpu_limit_s: float
    isolation: dict[str, object] | None = None  # what held for this run (``run.isolation_record``)
    memory_limit_hit: bool = False  # the run's cgroup met its memory limit
    output_summary: str = ""  # what a student reads of the output (``CapturedOutput.summary``)
    stop: StopFrame | None = None  # where the submission's code was when it was stopped, by its own account
    overrun: Overrun | None = None  # what the grader's watch stopped the run for


class Monitor:
    """Reads the report and the output of one child until it ends, enforcing the limits of the grader's side."""

    def __init__(
        self,
        process: subprocess.Popen[bytes],
        report: int,
        collector: Collector,
        limits: Limits,
        max_cells: int,
        kill: Callable[[], None],
        signal_in_exit_code: bool = False,
        watch: RunWatch | None = None,
    ) -> None:
        self.kill_everything = kill
        # bubblewrap exits with 128 + N when the process it ran died of signal N.
        self.signal_in_exit_code = signal_in_exit_code
        self.process = process
        self.report = report
        self.collector = collector
        self.limits = limits
        self.reader = FrameReader(max_cells)
        self.output = CapturedOutput(limits.output_kept)
        self.watch = watch
        self.killed_for: RunStatus | None = None
        self.bad_report = ""
        self.exit_status: int | None = None
        self.usage: object | None = None

    def record_exit(self, status: int, usage: object | None) -> None:
        self.exit_status = status
        self.usage = usage
        self.process.returncode = os.waitstatus_to_exitcode(status)  # reaped here with wait4, for the rusage

    def _reap_if_exited(self, blocking: bool = False) -> bool:
        if self.exit_status is not None:
            return True
        try:
            pid, status, usage = os.wait4(self.process.pid, 0 if blocking else os.WNOHANG)
        except ChildProcessError:
            self.record_exit(0, None)
            return True
        if pid == 0:
            return False
        self.record_exit(status, usage)
        return True

    def reap(self) -> None:
        """Wait for the child (already killed) and keep its exit status and resource usage."""
        self._reap_if_exited(blocking=True)

    def _stop(self, reason: RunStatus) -> None:
        if self.killed_for is None:
            self.killed_for = reason
        self.kill_everything()

    def loop(self, deadline: float, cancel: threading.Event | None) -> None:
        assert self.process.stdout is not None
        output_fd = self.process.stdout.fileno()
        selector = selectors.DefaultSelector()
        selector.register(self.report, selectors.EVENT_READ, "report")
        selector.register(output_fd, selectors.EVENT_READ, "output")
        pidfd = None
        with contextlib.suppress(OSError, AttributeError):
            pidfd = os.pidfd_open(self.process.pid)
            selector.register(pidfd, selectors.EVENT_READ, "exit")
        open_streams = 2
        drain_until: float | None = None
        try:
            while open_streams:
                now = time.monotonic()
                if drain_until is not None and now > drain_until:
                    break
                if now > deadline and self.killed_for is None:
                    self._stop(RunStatus.TLE_WALL)
                    drain_until = now + 2.0
                if cancel is not None and cancel.is_set() and self.killed_for is None:
                    self._stop(RunStatus.CANCELLED)
                    drain_until = now + 2.0
                timeout = 0.5 if pidfd is not None else 0.05
                if self.watch is not None:
                    timeout = min(timeout, self.watch.timeout)
                for key, _ in selector.select(timeout):
                    if key.data == "exit":
                        selector.unregister(key.fd)
                        os.close(pidfd)  # type: ignore[arg-type]
                        pidfd = None
                        continue
                    chunk = os.read(key.fd, _READ_BYTES)
                    if not chunk:
                        selector.unregister(key.fd)
                        open_streams -= 1
                    elif key.data == "report":
                        self._take_report(chunk)
                    else:
                        self._take_output(chunk)
                if self.watch is not None and self.killed_for is None and not self.collector.ended:
                    now = time.monotonic()
                    if self.collector.hello is not None:
                        self.watch.cpu_start_s = self.collector.hello.cpu_start_s
                    self.watch.follow(self.collector.running_scan, now)
                    if self.watch.check(now):
                        overrun = self.watch.overrun
                        self._stop(RunStatus.TLE_CPU if overrun and overrun.by == "case_cpu" else RunStatus.TLE_SCAN)
                        drain_until = now + 2.0
                if drain_until is None and self._reap_if_exited():
                    # Whatever it forked may hold the pipes open: end it all, then read what is left.
                    self.kill_everything()
                    drain_until = time.monotonic() + 2.0
        finally:
            selector.close()
            if pidfd is not None:
                os.close(pidfd)

    def _take_report(self, chunk: bytes) -> None:
        if self.bad_report:
            return
        try:
            for frame in self.reader.feed(chunk):
                self.collector.take(frame)
        except ChannelError as error:
            self.bad_report = str(error)
            self._stop(RunStatus.BAD_REPORT)
            return
        if self.collector.ended:
            # The last frame is in: nothing the process does from now on counts.
            self.kill_everything()

    def _take_output(self, chunk: bytes) -> None:
        self.output.take(chunk)
        if self.output.bytes > self.limits.output_kill:
            self._stop(RunStatus.FLOOD)

    def conclude(self, cpu_limit: float, wall_limit: float, wall: float, run_cpu: float | None = None) -> SandboxRun:
        """How the run ended; ``run_cpu`` is the CPU time of all its processes (``run_cpu``), when known."""
        usage = self.usage
        cpu = (usage.ru_utime + usage.ru_stime) if usage is not None else 0.0  # type: ignore[attr-defined]
        cpu = max(cpu, run_cpu or 0.0)  # the first process's resource usage counts none of what it forked
        max_rss = int(usage.ru_maxrss) if usage is not None else 0  # type: ignore[attr-defined]
        code = self.process.returncode
        if code is not None and self.signal_in_exit_code and code > 128:
            code = -(code - 128)
        collector = self.collector
        status, phase, details = self._classify(code, cpu, cpu_limit, wall_limit)
        overrun = self.watch.overrun if self.watch is not None else None
        if status not in (RunStatus.TLE_SCAN, RunStatus.TLE_CPU):
            overrun = None
        return SandboxRun(
            status,
            phase,
            details,
            collector.hello,
            collector.done,
            collector.fail,
            round(cpu, 3),
            round(wall, 3),
            max_rss,
            self.output.head_text(),
            cpu_limit,
            output_summary=self.output.summary(),
            stop=collector.stop,
            overrun=overrun,
        )

    def _classify(
        self, code: int | None, cpu: float, cpu_limit: float, wall_limit: float
    ) -> tuple[RunStatus, str, str]:
        collector = self.collector
        phase = collector.phase
        if collector.startup_error:
            return RunStatus.SANDBOX_ERROR, "starting the sandbox", collector.startup_error
        if self.killed_for is RunStatus.TLE_WALL:
            return RunStatus.TLE_WALL, phase, f"stopped after {wall_limit:g} s of wall time (CPU limit {cpu_limit:g} s)"
        if self.killed_for is RunStatus.CANCELLED:
            return RunStatus.CANCELLED, phase, "stopped by the grader"
        if self.killed_for is RunStatus.FLOOD:
            return (
                RunStatus.FLOOD,
                phase,
                f"printed more than {self.limits.output_kill / 2**20:g} MiB of output; stopped",
            )
        overrun = self.watch.overrun if self.watch is not None else None
        if overrun is not None and overrun.by == "case_cpu":
            return RunStatus.TLE_CPU, phase, self._cpu_text(cpu_limit)
        if overrun is not None:
            return RunStatus.TLE_SCAN, f"update_map on scan {overrun.scan}", self._overrun_text(overrun)
        if self.bad_report:
            return (
                RunStatus.BAD_REPORT,
                phase,
                f"the report on the grader's private channel was corrupted: {self.bad_report}",
            )
        if collector.done is not None:
            return RunStatus.DONE, "", ""
        if collector.fail is not None:
            fail = collector.fail
            if collector.hello is None:
                return RunStatus.SANDBOX_ERROR, fail.phase, fail.details
            return RunStatus.FAILED, fail.phase, fail.details
        start = collector.hello.cpu_start_s if collector.hello is not None else 0.0
        if collector.stop is not None:
            if cpu >= start + cpu_limit - 0.05:
                return RunStatus.TLE_CPU, phase, self._cpu_text(cpu_limit)
            return (
                RunStatus.BAD_REPORT,
                phase,
                "the report on the grader's private channel says the run was stopped, but nothing stopped it",
            )
        if code is not None and code < 0:
            number = -code
            if number == signal.SIGXCPU or (number == signal.SIGKILL and cpu >= start + cpu_limit - 0.05):
                return RunStatus.TLE_CPU, phase, self._cpu_text(cpu_limit)
            try:
                name = signal.Signals(number).name
            except ValueError:
                name = str(number)
            return RunStatus.SIGNALLED, phase, f"the process was killed by signal {name}"
        if self.reader.pending:
            return (
                RunStatus.BAD_REPORT,
                phase,
                "the report on the grader's private channel stopped in the middle of a frame",
            )
        if collector.hello is None:
            return (
                RunStatus.SANDBOX_ERROR,
                phase,
                f"the sandbox exited with code {code} before it started the submission",
            )
        return RunStatus.EXITED, phase, f"the process exited with code {code} ({phase})"

    def _cpu_text(self, cpu_limit: float) -> str:
        return f"used more than {cpu_limit:g} s of CPU time"

    def _overrun_text(self, overrun: Overrun) -> str:
        assert self.watch is not None
        if overrun.by == "scan_cpu":
            return f"this one scan used more than {self.watch.scan_cpu_s:g} s of CPU time"
        return f"this one scan ran for more than {self.watch.scan_wall_s:g} s of wall time"

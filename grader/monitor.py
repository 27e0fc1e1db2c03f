"""Watch one sandboxed child: read its report and its output, enforce the grader's limits, say how it ended.

``Monitor.loop`` reads the private channel and the output pipe until both
close, handing each scan frame to the scorer as it arrives; it kills the
run at the wall-time limit, on too much output, on a malformed report and
as soon as the last frame is in. ``Monitor.conclude`` turns what it saw
(the frames, the exit status, the kernel's resource usage) into a
``SandboxRun`` with a status from ``RunStatus``.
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
from typing import NamedTuple

from . import config
from .channel import ChannelError, DoneFrame, FailFrame, FrameReader, HelloFrame, PhaseFrame, ScanFrame

__all__ = [
    "BAD_REPORT",
    "DONE",
    "EXITED",
    "FAILED",
    "FLOOD",
    "SANDBOX_ERROR",
    "SIGNALLED",
    "TLE_CPU",
    "TLE_WALL",
    "Collector",
    "Limits",
    "Monitor",
    "RunStatus",
    "SandboxRun",
]

_READ_BYTES = 1 << 20

# What the grader concluded from how the child ended.
RunStatus = str  # one of the names below
DONE, FAILED, TLE_CPU, TLE_WALL, FLOOD, BAD_REPORT, EXITED, SIGNALLED, SANDBOX_ERROR = (
    "done",
    "failed",
    "tle_cpu",
    "tle_wall",
    "flood",
    "bad_report",
    "exited",
    "signalled",
    "sandbox_error",
)


class Limits(NamedTuple):
    """The limits of one run; ``cpu_s``/``wall_s`` of None mean the defaults for the case's size."""

    cpu_s: float | None = None
    wall_s: float | None = None
    as_bytes: int = config.AS_LIMIT_BYTES
    fsize_bytes: int = config.FILE_SIZE_LIMIT_BYTES
    nproc: int = config.NPROC_LIMIT
    nofile: int = config.NOFILE_LIMIT
    output_kept: int = config.OUTPUT_KEPT_BYTES
    output_kill: int = config.OUTPUT_KILL_BYTES

    def cpu_for(self, scans: int) -> float:
        return self.cpu_s if self.cpu_s is not None else config.default_cpu_limit(scans)

    def wall_for(self, scans: int) -> float:
        return self.wall_s if self.wall_s is not None else config.default_wall_limit(self.cpu_for(scans))


class SandboxRun(NamedTuple):
    status: RunStatus
    phase: str  # where it failed, e.g. "update_map on scan 3"
    details: str  # the traceback, or what went wrong
    hello: HelloFrame | None
    done: DoneFrame | None
    fail: FailFrame | None
    scans_reported: int
    cpu_s: float  # CPU seconds of the whole child, from the kernel
    wall_s: float
    max_rss_kib: int
    output: str  # the first output_kept bytes of stdout and stderr
    output_bytes: int
    exit_code: int | None  # negative: killed by that signal
    cpu_limit_s: float
    wall_limit_s: float
    isolation: dict[str, object] | None = None  # what held for this run (``grader.sandbox.isolation_record``)
    memory_limit_hit: bool = False  # the run's cgroup met its memory limit


class Collector:
    """The state machine of the report: hello, exactly ``scans`` scans in order, then done (or fail)."""

    def __init__(self, nonce: str, scans: int, on_scan: Callable[[ScanFrame], None]) -> None:
        self.nonce = nonce
        self.scans = scans
        self.on_scan = on_scan
        self.hello: HelloFrame | None = None
        self.done: DoneFrame | None = None
        self.fail: FailFrame | None = None
        self.count = 0
        self.startup_error = ""
        self.phase = "starting the sandbox"

    def take(self, frame: object) -> None:
        if self.done is not None or self.fail is not None:
            raise ChannelError("a frame came after the run's last frame")
        if self.hello is None:
            if isinstance(frame, FailFrame):
                self.fail = frame
                return
            if not isinstance(frame, HelloFrame):
                raise ChannelError("the first frame is not the sandbox's hello")
            if frame.nonce != self.nonce or frame.scans != self.scans:
                self.startup_error = (
                    f"the sandbox started on the wrong run ({frame.scans} scans, expected {self.scans})"
                )
            self.hello = frame
            self.phase = "importing the submission"
            return
        if isinstance(frame, PhaseFrame):
            if self.count:
                raise ChannelError("a phase frame among the scans")
            self.phase = frame.phase
        elif isinstance(frame, ScanFrame):
            if frame.index != self.count or self.count >= self.scans:
                raise ChannelError(f"scan frame {frame.index} arrived where scan {self.count} was due")
            self.on_scan(frame)
            self.count += 1
            self.phase = f"update_map on scan {self.count}" if self.count < self.scans else "inflate_map"
        elif isinstance(frame, DoneFrame):
            if frame.nonce != self.nonce or frame.scans != self.scans or self.count != self.scans:
                raise ChannelError(f"the run ended after {self.count} of {self.scans} scans")
            self.done = frame
        elif isinstance(frame, FailFrame):
            self.fail = frame
        else:
            raise ChannelError("a second hello frame")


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
    ) -> None:
        self.kill_everything = kill
        # bubblewrap exits with 128 + N when the process it ran died of signal N.
        self.signal_in_exit_code = signal_in_exit_code
        self.process = process
        self.report = report
        self.collector = collector
        self.limits = limits
        self.reader = FrameReader(max_cells)
        self.output = bytearray()
        self.output_bytes = 0
        self.killed_for = ""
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

    def _stop(self, reason: str) -> None:
        if not self.killed_for:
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
                if now > deadline and not self.killed_for:
                    self._stop(TLE_WALL)
                    drain_until = now + 2.0
                if cancel is not None and cancel.is_set() and not self.killed_for:
                    self._stop("cancelled")
                    drain_until = now + 2.0
                timeout = 0.5 if pidfd is not None else 0.05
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
            self._stop(BAD_REPORT)
            return
        if self.collector.done is not None or self.collector.fail is not None:
            # The last frame is in: nothing the process does from now on counts.
            self.kill_everything()

    def _take_output(self, chunk: bytes) -> None:
        room = self.limits.output_kept - len(self.output)
        if room > 0:
            self.output += chunk[:room]
        self.output_bytes += len(chunk)
        if self.output_bytes > self.limits.output_kill:
            self._stop(FLOOD)

    def conclude(self, cpu_limit: float, wall_limit: float, wall: float) -> SandboxRun:
        usage = self.usage
        cpu = (usage.ru_utime + usage.ru_stime) if usage is not None else 0.0  # type: ignore[attr-defined]
        max_rss = int(usage.ru_maxrss) if usage is not None else 0  # type: ignore[attr-defined]
        code = self.process.returncode
        if code is not None and self.signal_in_exit_code and code > 128:
            code = -(code - 128)
        collector = self.collector
        status, phase, details = self._classify(code, cpu, cpu_limit, wall_limit)
        output = self.output.decode("utf-8", errors="replace")
        if self.output_bytes > len(self.output):
            output += f"\n... ({self.output_bytes - len(self.output)} more bytes of output not kept)"
        return SandboxRun(
            status,
            phase,
            details,
            collector.hello,
            collector.done,
            collector.fail,
            collector.count,
            round(cpu, 3),
            round(wall, 3),
            max_rss,
            output,
            self.output_bytes,
            code,
            cpu_limit,
            wall_limit,
        )

    def _classify(self, code: int | None, cpu: float, cpu_limit: float, wall_limit: float) -> tuple[str, str, str]:
        collector = self.collector
        phase = collector.phase
        if collector.startup_error:
            return SANDBOX_ERROR, "starting the sandbox", collector.startup_error
        if self.killed_for == TLE_WALL:
            return TLE_WALL, phase, f"stopped after {wall_limit:g} s of wall time (CPU limit {cpu_limit:g} s)"
        if self.killed_for == "cancelled":
            return SANDBOX_ERROR, phase, "the grader was interrupted"
        if self.killed_for == FLOOD:
            return FLOOD, phase, f"printed more than {self.limits.output_kill / 2**20:g} MiB of output; stopped"
        if self.bad_report:
            return BAD_REPORT, phase, f"the report on the grader's private channel was corrupted: {self.bad_report}"
        if collector.done is not None:
            return DONE, "", ""
        if collector.fail is not None:
            fail = collector.fail
            if collector.hello is None:
                return SANDBOX_ERROR, fail.phase, fail.details
            return FAILED, fail.phase, fail.details
        start = collector.hello.cpu_start_s if collector.hello is not None else 0.0
        if code is not None and code < 0:
            number = -code
            if number == signal.SIGXCPU or (number == signal.SIGKILL and cpu >= start + cpu_limit - 0.05):
                return TLE_CPU, phase, f"used more than {cpu_limit:g} s of CPU time"
            try:
                name = signal.Signals(number).name
            except ValueError:
                name = str(number)
            return SIGNALLED, phase, f"the process was killed by signal {name}"
        if self.reader.pending:
            return BAD_REPORT, phase, "the report on the grader's private channel stopped in the middle of a frame"
        if collector.hello is None:
            return SANDBOX_ERROR, phase, f"the sandbox exited with code {code} before it started the submission"
        return EXITED, phase, f"the process exited with code {code} ({phase})"

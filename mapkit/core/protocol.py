"""The order of the frames a sandboxed child reports on its private channel, checked frame by frame.

A run reports a hello (naming its nonce and number of scans), then phase
frames while it loads the submission, then exactly one scan frame per scan
in order, then done; a fail frame or a stop frame (where the submission's
code was when it was told to stop) may end it anywhere. ``Collector`` keeps
what arrived and where the run is (its ``phase``, for the verdict's text;
``running_scan``, for the watch on one scan's time), and raises
``ChannelError`` at the first frame out of order. Whether a stop frame was
asked for is the monitor's to judge: it ends a run with no point either way. Decoding the
bytes into frames is ``mapkit.core.run_facts``'s job; watching the process is
``mapkit.grader.sandbox.monitor``'s.
"""

from __future__ import annotations

from collections.abc import Callable

from mapkit.core.run_facts import (
    FIRST_SCAN_PHASE,
    ChannelError,
    DoneFrame,
    FailFrame,
    HelloFrame,
    PhaseFrame,
    ScanFrame,
    StopFrame,
)

__all__ = ["Collector"]


class Collector:
    """The state machine of the report: hello, exactly ``scans`` scans in order, then done (or fail, or stop)."""

    def __init__(self, nonce: str, scans: int, on_scan: Callable[[ScanFrame], None]) -> None:
        self.nonce = nonce
        self.scans = scans
        self.on_scan = on_scan
        self.hello: HelloFrame | None = None
        self.done: DoneFrame | None = None
        self.fail: FailFrame | None = None
        self.stop: StopFrame | None = None
        self.scans_began = False
        self.count = 0
        self.startup_error = ""
        self.phase = "starting the sandbox"

    @property
    def ended(self) -> bool:
        """The run's last frame is in."""
        return self.done is not None or self.fail is not None or self.stop is not None

    @property
    def running_scan(self) -> int | None:
        """The scan whose ``update_map`` runs now, by the frames so far; None before the scans and after them."""
        if not self.scans_began or self.ended or self.count >= self.scans:
            return None
        return self.count

    def take(self, frame: object) -> None:
        if self.ended:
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
            self.scans_began = frame.phase == FIRST_SCAN_PHASE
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
        elif isinstance(frame, StopFrame):
            self.stop = frame
        else:
            raise ChannelError("a second hello frame")

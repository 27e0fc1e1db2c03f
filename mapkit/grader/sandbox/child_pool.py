"""Children started ahead of their runs, so a run does not wait for an interpreter to start.

A child's start (the interpreter, numpy, the kit, the preloaded modules)
takes about a tenth of a second of CPU; in its jail, a few milliseconds more. ``ChildPool`` keeps ``ahead``
children started and waiting for their settings: when a run takes one, the
pool starts the next, which gets ready on an idle core while the run goes
on. It never starts more children than there are runs left, and ``close``
stops those no run took.
"""

from __future__ import annotations

import threading
from types import TracebackType

from mapkit.grader.sandbox.jail import SandboxMode
from mapkit.grader.sandbox.run import SandboxSetupError, StartedChild, discard_child, start_child

__all__ = ["ChildPool"]


class ChildPool:
    """Started children for ``runs`` runs, at most ``ahead`` of them waiting at a time.

    >>> with ChildPool(runs=1, ahead=1, mode=SandboxMode.UNSANDBOXED) as pool:
    ...     child = pool.take()
    ...     pool.waiting
    0
    >>> from mapkit.grader.sandbox.run import discard_child
    >>> discard_child(child)
    """

    def __init__(self, runs: int, ahead: int, mode: SandboxMode) -> None:
        self.mode = mode
        self._lock = threading.Lock()
        self._waiting: list[StartedChild] = []
        self._not_started = max(0, runs)  # runs still without a child, started or not
        self._ahead = max(0, ahead)
        self._closed = False

    @property
    def waiting(self) -> int:
        with self._lock:
            return len(self._waiting)

    def take(self) -> StartedChild:
        """A started child for the next run (started now if none is waiting); the caller owns it."""
        with self._lock:
            child = self._waiting.pop(0) if self._waiting else None
            if child is None:
                self._not_started = max(0, self._not_started - 1)
        if child is None:
            child = start_child(self.mode)
        self._top_up()
        return child

    def _top_up(self) -> None:
        while True:
            with self._lock:
                if self._closed or self._not_started == 0 or len(self._waiting) >= self._ahead:
                    return
                self._not_started -= 1
            try:
                child = start_child(self.mode)
            except (OSError, SandboxSetupError):
                # Starting ahead only saves time: the run that needs this
                # child starts its own, and fails visibly if it cannot.
                with self._lock:
                    self._not_started += 1
                return
            with self._lock:
                if not self._closed:
                    self._waiting.append(child)
                    continue
            discard_child(child)
            return

    def close(self) -> None:
        """Stop the children no run took."""
        with self._lock:
            self._closed = True
            left, self._waiting = self._waiting, []
        for child in left:
            discard_child(child)

    def __enter__(self) -> ChildPool:
        self._top_up()
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self.close()

"""The order runs are started in: a submission's hidden runs never overlap its runs a student sees.

Two runs of one submission that run at once can talk to each other through
whatever the machine shares (a counter, the load, the disk), however well
each is jailed; a hidden run could tell a public run its case, and the
public run's output reaches the student. So ``PhasedRuns`` starts a
submission's hidden runs only once every one of its visible runs has
ended (visible first, then hidden, per submission); runs of different
submissions may still overlap, which leaves only a channel between two
submissions that collude (the README's sandbox section). With
``hidden_alone`` a hidden run starts only after every visible run of
every submission has ended and runs with nothing else running, which
closes that one too, at the cost of grading hidden cases one at a time.

Runs are handed out in the order given (submission by submission), each
to the first of ``jobs`` worker threads that is free; ``results`` yields
each run's result as it ends. ``stop`` starts nothing more (the runs going
on end as their ``work`` ends them; the caller sets its cancel event).

>>> tasks = [RunTask(0, 0, False), RunTask(0, 1, True), RunTask(1, 0, False)]
>>> with PhasedRuns(tasks, 2, lambda task: task.case) as runs:
...     sorted(runs.results())
[(0, 0), (1, 1), (2, 0)]
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Generic, NamedTuple, TypeVar, cast

__all__ = ["PhasedRuns", "RunTask"]

Result = TypeVar("Result")


class RunTask(NamedTuple):
    """One run: a submission (by index), a case (by index), and whether the case is hidden."""

    submission: int
    case: int
    hidden: bool


@dataclass(frozen=True)
class _Ended:
    index: int
    result: object
    error: BaseException | None


class PhasedRuns(Generic[Result]):
    """Runs ``work(task)`` for every task on ``jobs`` threads, in phases (see the module's text)."""

    def __init__(
        self,
        tasks: Sequence[RunTask],
        jobs: int,
        work: Callable[[RunTask], Result],
        hidden_alone: bool = False,
    ) -> None:
        self.tasks = list(tasks)
        self.work = work
        self.hidden_alone = hidden_alone
        self._jobs = max(1, min(jobs, len(self.tasks)) if self.tasks else 1)
        self._condition = threading.Condition()
        self._waiting = list(range(len(self.tasks)))  # indexes not started yet, in order
        self._running: set[int] = set()
        # Visible runs not yet ended, per submission; and of all submissions.
        self._visible_left: dict[int, int] = {}
        for task in self.tasks:
            if not task.hidden:
                self._visible_left[task.submission] = self._visible_left.get(task.submission, 0) + 1
        self._stopped = False
        self._ended: queue.Queue[_Ended] = queue.Queue()
        self._threads: list[threading.Thread] = []

    def _startable(self, index: int) -> bool:
        task = self.tasks[index]
        if not task.hidden:
            return True
        if self.hidden_alone:
            # Once every visible run has ended only hidden ones are left: one at a time is nothing else running.
            return not self._running and not any(self._visible_left.values())
        return self._visible_left.get(task.submission, 0) == 0

    def _take(self) -> int | None:
        with self._condition:
            while True:
                # A worker ends only with the whole batch: a child a worker's thread started (ahead, for a
                # later run) dies with that thread (bubblewrap's --die-with-parent watches the thread).
                if self._stopped or not (self._waiting or self._running):
                    return None
                index = (
                    next((index for index in self._waiting if self._startable(index)), None) if self._waiting else None
                )
                if index is not None:
                    self._waiting.remove(index)
                    self._running.add(index)
                    return index
                self._condition.wait()

    def _finish(self, index: int) -> None:
        with self._condition:
            self._running.discard(index)
            task = self.tasks[index]
            if not task.hidden:
                self._visible_left[task.submission] -= 1
            self._condition.notify_all()

    def _worker(self) -> None:
        while (index := self._take()) is not None:
            try:
                ended = _Ended(index, self.work(self.tasks[index]), None)
            except BaseException as error:  # handed to the caller's thread, which raises it; nothing more starts
                self.stop()
                ended = _Ended(index, None, error)
            # Ended (and so freeing the next phase) only once its result is out of the run's hands.
            self._finish(index)
            self._ended.put(ended)

    def results(self, deadline: float | None = None) -> Iterator[tuple[int, Result]]:
        """(task index, result) of each run as it ends; stops early at ``deadline`` (``time.monotonic``)."""
        expected = len(self.tasks)
        received = 0
        while received < expected:
            with self._condition:
                if self._stopped and not self._running and self._ended.empty():
                    return
            timeout = 0.1 if deadline is None else max(0.0, min(0.1, deadline - time.monotonic()))
            try:
                ended = self._ended.get(timeout=timeout)
            except queue.Empty:
                if deadline is not None and time.monotonic() >= deadline:
                    return
                continue
            received += 1
            if ended.error is not None:
                raise ended.error
            yield ended.index, ended.result  # type: ignore[misc]

    def late_results(self) -> list[tuple[int, Result]]:
        """(task index, result) of the runs that ended after ``results`` stopped at its deadline.

        Call it once the threads have ended (after the ``with`` block): the
        runs stopped then are among them, with the result their stop gave.
        """
        late: list[tuple[int, Result]] = []
        while True:
            try:
                ended = self._ended.get_nowait()
            except queue.Empty:
                return late
            if ended.error is None:
                late.append((ended.index, cast("Result", ended.result)))

    def stop(self) -> None:
        """Start no more runs."""
        with self._condition:
            self._stopped = True
            self._condition.notify_all()

    def __enter__(self) -> PhasedRuns[Result]:
        for number in range(self._jobs):
            thread = threading.Thread(target=self._worker, name=f"grade-{number}", daemon=True)
            thread.start()
            self._threads.append(thread)
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self.stop()
        for thread in self._threads:
            thread.join()

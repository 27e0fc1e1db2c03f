"""Wall-clock timings as medians over several runs, pairs taken in alternation.

Alternating the two sides of a comparison round by round means a burst of
load from another process slows both sides alike instead of one of them.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

__all__ = ["Timing", "from_runs", "time_alternating", "time_pair"]


# Not a NamedTuple, whose tuple.count its ``count`` would hide.
@dataclass(frozen=True)
class Timing:
    """Seconds of every run, and their median."""

    runs: tuple[float, ...]

    @property
    def median(self) -> float:
        return statistics.median(self.runs) if self.runs else float("nan")

    @property
    def count(self) -> int:
        return len(self.runs)


def from_runs(values: Sequence[float]) -> Timing:
    return Timing(tuple(float(value) for value in values))


def _seconds(function: Callable[[], object]) -> float:
    started = time.perf_counter()
    function()
    return time.perf_counter() - started


def time_pair(
    first: Callable[[], object], second: Callable[[], object], rounds: int, second_repeats: int = 1
) -> tuple[Timing, Timing]:
    """Time ``first`` once and ``second`` ``second_repeats`` times in each of ``rounds`` rounds.

    >>> calls = []
    >>> first, second = time_pair(lambda: calls.append("a"), lambda: calls.append("b"), rounds=2, second_repeats=2)
    >>> first.count, second.count, "".join(calls)
    (2, 4, 'abbabb')
    """
    first_runs: list[float] = []
    second_runs: list[float] = []
    for _ in range(rounds):
        first_runs.append(_seconds(first))
        second_runs.extend(_seconds(second) for _ in range(second_repeats))
    return from_runs(first_runs), from_runs(second_runs)


def time_alternating(functions: Sequence[Callable[[], object]], rounds: int) -> tuple[Timing, ...]:
    """Time each of ``functions`` once per round, in order, for ``rounds`` rounds.

    >>> calls = []
    >>> timings = time_alternating([lambda: calls.append("a"), lambda: calls.append("b"), lambda: calls.append("c")], 2)
    >>> [timing.count for timing in timings], "".join(calls)
    ([2, 2, 2], 'abcabc')
    """
    runs: list[list[float]] = [[] for _ in functions]
    for _ in range(rounds):
        for function, times in zip(functions, runs, strict=True):
            times.append(_seconds(function))
    return tuple(from_runs(times) for times in runs)

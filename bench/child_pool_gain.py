"""Whether starting children ahead pays: a small class graded with and without ``grader.child_pool``'s head start.

The same students (``bench.class_fixture``'s class) are graded through
``python -m grader grade STUDENTS --suite all --jobs N`` in the jail
(unsandboxed where bubblewrap cannot run), alternately with the default
(``--jobs`` children started ahead of their runs) and with
``--start-ahead 0`` (each run starts its child when it begins), in the
order ABBA repeated, so a steady drift in the machine's load costs both
alike. The figure is each setting's median wall time of a round, and the
gain is how much faster the default grades.
"""

from __future__ import annotations

import statistics
from pathlib import Path
from typing import NamedTuple

from grader.jail import SandboxMode

from .class_fixture import write_class
from .grader_process import run_grader
from .sandbox_modes import grade_options

__all__ = ["PoolGain", "measure_pool_gain", "round_order"]


class PoolGain(NamedTuple):
    mode: SandboxMode
    students: int
    jobs: int
    rounds: int  # rounds of each setting
    ahead_s: float  # median wall time of a round, children started ahead
    on_demand_s: float  # the same with --start-ahead 0
    same_grades: bool

    @property
    def gain(self) -> float:
        """How much less time the head start takes, as a fraction of the time without it (negative: more)."""
        return 1.0 - self.ahead_s / self.on_demand_s


def round_order(rounds: int) -> list[bool]:
    """Which rounds start children ahead, ABBA repeated: ``rounds`` of each.

    >>> round_order(2)
    [True, False, False, True]
    """
    return [ahead for index in range(rounds) for ahead in ((True, False) if index % 2 == 0 else (False, True))]


def measure_pool_gain(
    testcases: Path, students: int, jobs: int, rounds: int, scratch: Path, mode: SandboxMode
) -> PoolGain:
    """Grade a class of ``students`` ``rounds`` times with the head start and as often without."""
    members = write_class(scratch / "pool_class", students)
    folders = [str(member.path.parent) for member in members]
    arguments = [*folders, "--testcases", str(testcases), "--suite", "all", "--jobs", str(jobs), *grade_options(mode)]
    times: dict[bool, list[float]] = {True: [], False: []}
    grades: dict[bool, list[list[str]]] = {True: [], False: []}
    for index, ahead in enumerate(round_order(rounds)):
        extra = [] if ahead else ["--start-ahead", "0"]
        graded = run_grader([*arguments, *extra], scratch, f"pool-{'ahead' if ahead else 'on-demand'}-{index}")
        times[ahead].append(graded.wall_s)
        grades[ahead].append([str(record["grade"]) for record in graded.records])
    same = all(round_grades == grades[True][0] for setting in grades.values() for round_grades in setting)
    return PoolGain(
        mode,
        len(members),
        jobs,
        rounds,
        statistics.median(times[True]),
        statistics.median(times[False]),
        same,
    )

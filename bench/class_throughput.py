"""A class: a generated class of fast submissions graded on every case with ``--jobs N``, jail and baseline.

The class is ``bench.class_fixture``'s: distinct files, mostly correct, some
with a typical bug, a few crashing. It is graded through ``python -m grader
grade STUDENTS --suite all --jobs N`` once in each sandbox mode compared
(``bench.sandbox_modes``: the bubblewrap jail, and unsandboxed as the
baseline), the class large enough that one grading is already an average
over its runs. To keep the machine's load from favouring one mode, the class
is graded in consecutive parts (each a grader process), the modes taking
turns part by part in the order ABBA, so a load that rises or falls steadily
through the measure costs both alike. A mode's figures are its parts'
together: wall and CPU times summed, peaks the largest, medians over every
run. Peak memory comes from the kernel: the grader process's own maximum
RSS, and the largest maximum RSS of the sandboxed runs it waited for (each a
worker's child; see ``bench.rusage_probe``).
"""

from __future__ import annotations

import statistics
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple, TypeVar

from grader.jail import SandboxMode

from .class_fixture import ClassMember, write_class
from .grader_process import GraderProcess, GraderProcessError, run_grader
from .sandbox_modes import BASELINE, JAIL, grade_options

__all__ = [
    "ClassComparison",
    "ClassThroughput",
    "VariantOutcome",
    "class_parts",
    "measure_class_comparison",
    "part_order",
]

T = TypeVar("T")


class VariantOutcome(NamedTuple):
    variant: str
    expected: str
    students: int
    grades: tuple[tuple[str, int], ...]  # (grade, students), best grade first
    verdicts: tuple[tuple[str, int], ...]  # (verdict, runs)


class ClassThroughput(NamedTuple):
    mode: SandboxMode
    students: int
    cases: int
    jobs: int
    parts: int  # grader processes the class was graded in
    wall_s: float  # of the whole grader processes, summed over the parts
    grader_max_rss_kib: int
    worker_max_rss_kib: int
    grader_cpu_s: float
    workers_cpu_s: float
    run_cpu_s: float  # median over the sandboxed runs, as the kernel counted it
    run_wall_s: float  # median over the sandboxed runs
    outcomes: tuple[VariantOutcome, ...]

    @property
    def submissions_per_minute(self) -> float:
        return 60.0 * self.students / self.wall_s

    @property
    def as_designed(self) -> bool:
        """Every correct submission got a C and no other one did."""
        for outcome in self.outcomes:
            got_c = dict(outcome.grades).get("C", 0)
            if (outcome.variant == "correct") != (got_c == outcome.students):
                return False
            if outcome.variant != "correct" and got_c:
                return False
        return True


class ClassComparison(NamedTuple):
    baseline: ClassThroughput
    jail: ClassThroughput | None  # None: bubblewrap cannot run here
    jail_problem: str  # why not, in the grader's words; "" when the jail ran

    @property
    def throughput_loss(self) -> float | None:
        """How much less the jail grades per minute than the baseline, as a fraction (negative: more)."""
        if self.jail is None:
            return None
        return 1.0 - self.jail.submissions_per_minute / self.baseline.submissions_per_minute


def class_parts(members: Sequence[T], parts: int) -> list[list[T]]:
    """``members`` cut into ``parts`` consecutive parts of sizes as equal as can be (none empty).

    >>> class_parts(list(range(7)), 3)
    [[0, 1, 2], [3, 4], [5, 6]]
    """
    count = max(1, min(parts, len(members)))
    size, extra = divmod(len(members), count)
    cut: list[list[T]] = []
    start = 0
    for index in range(count):
        end = start + size + (1 if index < extra else 0)
        cut.append(list(members[start:end]))
        start = end
    return cut


def part_order(modes: Sequence[SandboxMode], parts: int) -> list[tuple[int, SandboxMode]]:
    """(part, mode) in the order they are graded: the modes' order reversed every other part (ABBA).

    >>> [(part, mode.value) for part, mode in part_order([JAIL, BASELINE], 2)]
    [(0, 'bubblewrap'), (0, 'unsandboxed'), (1, 'unsandboxed'), (1, 'bubblewrap')]
    """
    return [(part, mode) for part in range(parts) for mode in (modes if part % 2 == 0 else list(reversed(modes)))]


def _outcomes(members: Sequence[ClassMember], records: Sequence[dict[str, Any]]) -> tuple[VariantOutcome, ...]:
    by_student = {record["submission"]: record for record in records}
    grades: dict[str, Counter[str]] = {}
    verdicts: dict[str, Counter[str]] = {}
    variants = {}
    for member in members:
        record = by_student[member.student]
        name = member.variant.name
        variants[name] = member.variant
        grades.setdefault(name, Counter())[record["grade"]] += 1
        verdicts.setdefault(name, Counter()).update(case["verdict"] for case in record["cases"])
    return tuple(
        VariantOutcome(
            name,
            variant.expected,
            sum(grades[name].values()),
            tuple(sorted(grades[name].items())),
            tuple(sorted(verdicts[name].items())),
        )
        for name, variant in variants.items()
    )


def _combined(
    mode: SandboxMode, members: Sequence[ClassMember], jobs: int, graded: Sequence[GraderProcess]
) -> ClassThroughput:
    records = [record for part in graded for record in part.records]
    for record in records:
        # A run in another mode than asked (a fallback, a stray $GRADER_SANDBOX) would make the comparison a lie.
        used = record.get("sandbox", {}).get("mode")
        if used != mode.value:
            raise GraderProcessError(f"{record['submission']} was graded with sandbox {used!r}, not {mode.value!r}")
    runs = [case for record in records for case in record["cases"]]
    usage = [part.usage for part in graded]
    return ClassThroughput(
        mode,
        len(members),
        len(records[0]["cases"]) if records else 0,
        jobs,
        len(graded),
        sum(part.wall_s for part in graded),
        max(int(part["self_max_rss_kib"]) for part in usage),
        max(int(part["children_max_rss_kib"]) for part in usage),
        sum(float(part["self_cpu_s"]) for part in usage),
        sum(float(part["children_cpu_s"]) for part in usage),
        statistics.median(float(case["time_s"]) for case in runs),
        statistics.median(float(case["wall_s"]) for case in runs),
        _outcomes(members, records),
    )


def measure_class_comparison(
    testcases: Path, size: int, jobs: int, parts: int, scratch: Path, jail_problem: str
) -> ClassComparison:
    """Write a class of ``size`` students and grade it on every case of ``testcases`` with ``jobs`` jobs,
    in ``parts`` parts, unsandboxed and (when ``jail_problem`` is '') in the jail."""
    members = write_class(scratch / "class", size)
    cut = class_parts(members, parts)
    modes = [BASELINE] if jail_problem else [JAIL, BASELINE]
    graded: dict[SandboxMode, list[GraderProcess]] = {mode: [] for mode in modes}
    for part, mode in part_order(modes, len(cut)):
        students = [str(member.path.parent) for member in cut[part]]
        arguments = [*students, "--testcases", str(testcases), "--suite", "all", "--jobs", str(jobs)]
        graded[mode].append(run_grader([*arguments, *grade_options(mode)], scratch, f"class-{mode.value}-{part}"))
    measured = {mode: _combined(mode, members, jobs, graded[mode]) for mode in modes}
    return ClassComparison(measured[BASELINE], measured.get(JAIL), jail_problem)

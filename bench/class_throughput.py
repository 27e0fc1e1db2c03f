"""A class: a generated class of fast submissions graded on every case with ``--jobs N``, jail against baseline.

The class is ``bench.class_fixture``'s: distinct files, mostly correct, some
with a typical bug, a few crashing. It is graded through ``python -m mapkit.grader
grade STUDENTS --suite all --jobs N --sandbox MODE`` in consecutive parts,
each a grader process: every part in the bubblewrap jail, and the first
parts also unsandboxed, the baseline (``bench.sandbox_modes``), so the jail
is compared with the baseline on the same students without grading the
whole class twice. The compared parts take turns in the order ABBA (jail,
baseline, baseline, jail), so a load that rises or falls steadily through
the measure costs both modes alike. A figure over several parts is their
sum (wall and CPU times), their largest (peaks) or a median over all their
runs. Peak memory comes from the kernel: the grader process's own maximum
RSS, and the largest maximum RSS of the sandboxed runs it waited for (each
a worker's child; see ``bench.rusage_probe``). Where bubblewrap cannot run,
every part is graded unsandboxed and nothing is compared.
"""

from __future__ import annotations

import statistics
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple, TypeVar

from mapkit.grader.sandbox.jail import SandboxMode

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
    whole: ClassThroughput  # the whole class in the jail, or unsandboxed where bubblewrap cannot run
    jail: ClassThroughput | None  # the compared parts in the jail; None: bubblewrap cannot run here
    baseline: ClassThroughput | None  # the same parts unsandboxed; None when the jail is
    jail_problem: str  # why not, in the grader's words; "" when the jail ran

    @property
    def throughput_loss(self) -> float | None:
        """How much less the jail grades per minute than the baseline, as a fraction (negative: more)."""
        if self.jail is None or self.baseline is None:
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


def part_order(modes: Sequence[SandboxMode], parts: int, compared: int) -> list[tuple[int, SandboxMode]]:
    """(part, mode) in the order they are graded: the first ``compared`` parts in every mode, the modes' order
    reversed every other part (ABBA), then the other parts in the first mode only.

    >>> [(part, mode.value[0]) for part, mode in part_order([JAIL, BASELINE], 4, 2)]
    [(0, 'b'), (0, 'u'), (1, 'u'), (1, 'b'), (2, 'b'), (3, 'b')]
    """
    order = []
    for part in range(parts):
        if part >= compared:
            order.append((part, modes[0]))
            continue
        order += [(part, mode) for mode in (modes if part % 2 == 0 else list(reversed(modes)))]
    return order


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
        statistics.median(float(case["cpu_s"]) for case in runs),
        statistics.median(float(case["wall_s"]) for case in runs),
        _outcomes(members, records),
    )


def measure_class_comparison(
    testcases: Path, size: int, jobs: int, parts: int, compared: int, scratch: Path, jail_problem: str
) -> ClassComparison:
    """Write a class of ``size`` students and grade it on every case of ``testcases`` with ``jobs`` jobs, in
    ``parts`` parts: all in the jail, and the first ``compared`` of them unsandboxed too; where
    ``jail_problem`` says the jail cannot run, all unsandboxed and nothing compared."""
    members = write_class(scratch / "class", size)
    cut = class_parts(members, parts)
    compared = max(0, min(compared, len(cut)))
    modes = [BASELINE] if jail_problem else [JAIL, BASELINE]
    graded: dict[SandboxMode, list[GraderProcess]] = {mode: [] for mode in modes}
    for part, mode in part_order(modes, len(cut), compared):
        students = [str(member.path.parent) for member in cut[part]]
        arguments = [*students, "--testcases", str(testcases), "--suite", "all", "--jobs", str(jobs)]
        graded[mode].append(run_grader([*arguments, *grade_options(mode)], scratch, f"class-{mode.value}-{part}"))
    whole = _combined(modes[0], members, jobs, graded[modes[0]])
    if jail_problem:
        return ClassComparison(whole, None, None, jail_problem)
    # part_order grades the compared parts first, so they are the first `compared` processes of each mode.
    same = [member for part in cut[:compared] for member in part]
    jail = _combined(JAIL, same, jobs, graded[JAIL][:compared])
    baseline = _combined(BASELINE, same, jobs, graded[BASELINE])
    return ClassComparison(whole, jail, baseline, jail_problem)

"""A class of distinct fast submissions for the class benchmark: mostly correct, some buggy, a few crashing.

Every student's ``mapping.py`` is ``mapkit/reference/vectorized_mapping.py`` with a
first line naming the student (so no two files are alike and no rerun cache
could skip one) and, for some, one typical bug: five mistakes of the
catalogue (``mapkit.reference.catalogue``) and two crashes of the fixture's own,
each one exact snippet replaced. The pattern repeats every 25 students: 19
correct, one of each of the five bugs, and one crash (the two kinds of crash
take turns), so a class of 100 has 76 correct, 4 of each bug and 2 of each
crash.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

from mapkit.reference.catalogue import BASE, by_name

from .errors import BenchError

__all__ = [
    "CORRECT",
    "SOLUTION",
    "VARIANTS",
    "ClassMember",
    "FixtureError",
    "Variant",
    "class_plan",
    "variant_text",
    "write_class",
]

SOLUTION = BASE


class FixtureError(BenchError, ValueError):
    """A variant's snippet is not in the solution exactly once: update the variant."""


class Variant(NamedTuple):
    name: str
    description: str
    expected: str  # the grade the course's rules give it on the shipped cases
    old: str  # the snippet of the correct solution it replaces (empty: none)
    new: str


def _from_catalogue(name: str, expected: str) -> Variant:
    mistake = by_name(name)
    return Variant(mistake.name, mistake.description, expected, mistake.old, mistake.new)


CORRECT = Variant("correct", "the vectorized solution as it is", "C", "", "")
VARIANTS: tuple[Variant, ...] = (
    CORRECT,
    _from_catalogue("floor_cells", "F (wrong cells left of or below the map)"),
    _from_catalogue("range_max_inclusive", "F (the cases with such readings wrong)"),
    _from_catalogue("occupied_before_free", "F (walls cleared by other beams)"),
    _from_catalogue("square_inflation", "E (inflated maps wrong)"),
    _from_catalogue("rectangle_one_short", "E (updates invalid)"),
    Variant(
        "crash_inflate_typo",
        "a typo in inflate_map (AttributeError after the last scan)",
        "F (RTE on every case)",
        "grid_map.get_height(), grid_map.get_width()",
        "grid_map.get_hieght(), grid_map.get_width()",
    ),
    Variant(
        "crash_end_cells_off_the_map",
        "no bounds check on the end cells (IndexError from the map)",
        "F (RTE where a beam ends off the map)",
        "        end_x, end_y, end_beam = end_x[inside], end_y[inside], end_beam[inside]\n",
        "",
    ),
)
_BY_NAME = {variant.name: variant for variant in VARIANTS}
# One period of the class; "crash" is the two crashes in turn.
_PATTERN = (
    ["correct", "floor_cells", "correct", "crash", "correct", "range_max_inclusive", "correct", "correct"]
    + ["occupied_before_free", "correct", "correct", "square_inflation", "correct", "correct", "rectangle_one_short"]
    + ["correct"] * 10
)
_CRASHES = ("crash_inflate_typo", "crash_end_cells_off_the_map")


class ClassMember(NamedTuple):
    student: str  # the folder name, which the grader takes as the student's name
    variant: Variant
    path: Path


def class_plan(size: int) -> list[tuple[str, Variant]]:
    """The students of a class of ``size`` and the variant each one submits.

    >>> [(student, variant.name) for student, variant in class_plan(4)]
    [('s001', 'correct'), ('s002', 'floor_cells'), ('s003', 'correct'), ('s004', 'crash_inflate_typo')]
    >>> from collections import Counter
    >>> sorted(Counter(variant.name for _, variant in class_plan(100)).items())[:3]
    [('correct', 76), ('crash_end_cells_off_the_map', 2), ('crash_inflate_typo', 2)]
    """
    plan = []
    for index in range(size):
        name = _PATTERN[index % len(_PATTERN)]
        if name == "crash":
            name = _CRASHES[(index // len(_PATTERN)) % len(_CRASHES)]
        plan.append((f"s{index + 1:03d}", _BY_NAME[name]))
    return plan


def variant_text(solution: str, student: str, variant: Variant) -> str:
    """The file ``student`` hands in: ``solution`` with the variant's change and a first line naming them."""
    if variant.old:
        if solution.count(variant.old) != 1:
            raise FixtureError(
                f"{SOLUTION}: variant {variant.name!r} expects its snippet exactly once, found it "
                f"{solution.count(variant.old)} times: {variant.old.strip()[:60]!r}; update the variant"
            )
        solution = solution.replace(variant.old, variant.new)
    return f"# Student {student} (bench class fixture; variant: {variant.name})\n{solution}"


def write_class(folder: Path, size: int, solution_path: Path = SOLUTION) -> Sequence[ClassMember]:
    """Write ``folder/<student>/mapping.py`` for every student of a class of ``size``."""
    solution = solution_path.read_text(encoding="utf-8")
    members = []
    for student, variant in class_plan(size):
        path = folder / student / "mapping.py"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(variant_text(solution, student, variant), encoding="utf-8")
        members.append(ClassMember(student, variant, path))
    return members

"""The first thing a student reads about six typical bugs names the first wrong scan or cell and what was expected."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from grader_cases import TEST_LIMITS, reference_variant
from replay_cases import FLOOR_FOR_INT, ROUND_FOR_INT, edge_records, write_public_case

from mapkit.core.verdict import Verdict
from mapkit.grader.judge.grading import GradeSettings, grade_case
from mapkit.grader.judge.results import CaseResult
from mapkit.grader.judge.submissions import find_submissions
from mapkit.grader.judge.suite import GradingCase, load_cases

_END_CELLS_LAST = (
    "        for x, y in end_cells:\n"
    "            if self.add_to_map(grid_map, x, y, self.occupied_space):\n"
    "                written.append((x, y))\n\n"
    "        update = "
)
_END_CELLS_FIRST = (
    "        written = []\n"
    "        for x, y in end_cells:\n"
    "            if self.add_to_map(grid_map, x, y, self.occupied_space):\n"
    "                written.append((x, y))\n"
    "        if not e_level_only:"
)

BUGS: dict[str, dict[str, str]] = {
    "round_for_int": ROUND_FOR_INT,
    "floor_for_int": FLOOR_FOR_INT,
    "rectangle_one_cell_short": {"max_x = max(x for x, _ in written)": "max_x = max(x for x, _ in written) - 1"},
    "square_inflation": {"if dx * dx + dy * dy <= self.radius * self.radius": "if True"},
    # The later block goes first, so the moved loop is not matched by the removal.
    "occupied_before_free": {
        _END_CELLS_LAST: "\n        update = ",
        "        written = []\n        if not e_level_only:": _END_CELLS_FIRST,
    },
    "transposed_update_data": {
        "for y in range(min_y, max_y + 1) for x in range(min_x, max_x + 1)]": (
            "for x in range(min_x, max_x + 1) for y in range(min_y, max_y + 1)]"
        )
    },
}
# What the first line must name: a scan or a cell, and what the reference has there.
NAMES_A_PLACE = re.compile(r"scan \d+|cell \(\d+, \d+\)|\(\d+, \d+\)")
SAYS_WHAT_WAS_EXPECTED = re.compile(
    r"expected (occupied|free|unknown|C-space)|should (not )?be occupied|reference wrote|must |misses cells"
)


@pytest.fixture(scope="module")
def public_case(tmp_path_factory: pytest.TempPathFactory) -> GradingCase:
    directory = write_public_case(tmp_path_factory.mktemp("first_message") / "public" / "edges", edge_records())
    [case] = load_cases([directory])
    return case


def first_message(case: GradingCase, folder: Path, bug: str) -> tuple[CaseResult, str]:
    path = reference_variant(folder, "mapping.py", BUGS[bug])
    [submission] = find_submissions([path])
    result = grade_case(submission, case, GradeSettings(TEST_LIMITS))
    lines = [*result.detail_lines()]
    return result, lines[0] if lines else result.message


@pytest.mark.parametrize("bug", sorted(BUGS))
def test_first_message_names_the_first_wrong_place_and_what_was_expected(
    public_case: GradingCase, tmp_path: Path, bug: str
) -> None:
    result, line = first_message(public_case, tmp_path, bug)
    assert result.verdict is Verdict.WA, (result.verdict, result.message)
    assert NAMES_A_PLACE.search(line), line
    assert SAYS_WHAT_WAS_EXPECTED.search(line), line

"""A case's details keyed by check: each renderer (terminal, record, Gradescope) takes a level's lines by key."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from mapkit.core.expected import Expected
from mapkit.core.verdict import Verdict
from mapkit.grader import config
from mapkit.grader.judge.results import COURSE_LEVEL, CaseResult, CheckName, SubmissionResult
from mapkit.grader.judge.score_texts import check_details, score_summary
from mapkit.grader.judge.scoring import UpdateSummary, score_maps
from mapkit.grader.levels.course import CourseFacts
from mapkit.grader.outputs.gradescope_results import case_tests
from mapkit.grader.outputs.report import read_record, record, write_json
from mapkit.grader.outputs.table import format_submission

SHAPE = (3, 4)  # height, width
WRONG_SIZE = "the map is 5x0 cells, not the expected size"
WRONG_SIZE_E = f"E: {WRONG_SIZE}, so its occupied cells cannot be the reference's"


def expected_maps() -> Expected:
    c_map = np.full(SHAPE, -1, np.int8)
    c_map[1, 2] = -2
    return Expected(c_map, c_map, np.where(c_map == -2, -2, -128).astype(np.int8), [(2, 1, 2, 1)])


def scored_case(final: np.ndarray, inflated: np.ndarray) -> CaseResult:
    """The public case's result of a run that ended with these maps, its one update valid."""
    expected = expected_maps()
    score = score_maps(expected, final, inflated, UpdateSummary(1, 0, None))
    points = score.e + score.c
    verdict = Verdict.AC if points == config.POINTS_PER_CASE else Verdict.WA
    details = check_details(score, [1])
    facts = CourseFacts(score.e, score.c, score.checks)
    return CaseResult("room", False, COURSE_LEVEL, verdict, points, config.POINTS_PER_CASE, facts, 0.25, 0.5,
                      score_summary(score), details)  # fmt: skip


def wrong_size_case() -> CaseResult:
    return scored_case(np.empty((0, 5), np.int8), np.empty((4, 0), np.int8))


def test_a_map_of_the_wrong_size_is_explained_under_both_its_checks() -> None:
    case = wrong_size_case()
    assert [detail.check for detail in case.details] == [CheckName.OCCUPIED, CheckName.MAP, CheckName.INFLATED]
    assert case.check_lines(CheckName.OCCUPIED) == (WRONG_SIZE_E,)
    assert case.check_lines(CheckName.MAP) == (f"map: {WRONG_SIZE}",)


def test_gradescope_e_test_says_why_a_map_of_the_wrong_size_fails_and_c_test_says_it_once() -> None:
    e_test, c_test = case_tests(wrong_size_case(), 1)
    assert (e_test.score, c_test.score) == (0, 0)
    assert WRONG_SIZE in e_test.output and "map: " not in e_test.output
    c_lines = c_test.output.splitlines()
    assert c_lines.count(f"map: {WRONG_SIZE}") == 1 and len(c_lines) == len(set(c_lines))
    assert not [line for line in c_lines if line.startswith("E:")]


def test_the_terminal_shows_each_line_of_a_map_of_the_wrong_size_once() -> None:
    table = format_submission(SubmissionResult("alice", "alice/mapping.py", "key", (wrong_size_case(),), {}))
    lines = [line.strip() for line in table.splitlines()]
    assert lines.count(f"map: {WRONG_SIZE}") == 1
    assert lines.count(WRONG_SIZE_E) == 1


def test_gradescope_routes_each_check_by_its_key() -> None:
    expected = expected_maps()
    final = expected.c_map.copy()
    final[0, 0] = 0  # not occupied: the E level holds, the map check fails
    case = scored_case(final, expected.inflated)
    assert [detail.check for detail in case.details] == [CheckName.MAP]
    e_test, c_test = case_tests(case, 1)
    assert e_test.score == config.E_POINTS and "cells differ" not in e_test.output
    assert "map: 1 cells differ from the C-level map" in c_test.output


def test_record_keeps_the_flat_details_and_adds_them_by_check_and_cpu_s(tmp_path: Path) -> None:
    result = SubmissionResult("alice", "alice/mapping.py", "key", (wrong_size_case(),), {})
    case_record = record(result)["cases"][0]
    assert case_record["details"] == list(result.cases[0].detail_lines())
    assert case_record["details_by_check"] == {
        "occupied": [WRONG_SIZE_E],
        "map": [f"map: {WRONG_SIZE}"],
        "updates": [],
        "inflated": ["inflated map: the map is 0x4 cells, not the expected size"],
    }
    assert case_record["cpu_s"] == 0.25 and "time_s" not in case_record
    write_json(tmp_path / "alice.json", [result])
    again = read_record(tmp_path / "alice.json")
    assert again is not None and again.reused
    assert again.cases[0].details == result.cases[0].details and again.cases[0].cpu_s == 0.25


def test_a_record_from_before_details_by_check_is_regraded_not_guessed(tmp_path: Path) -> None:
    result = SubmissionResult("alice", "alice/mapping.py", "key", (wrong_size_case(),), {})
    document = record(result)
    old = document["cases"][0]
    del old["cpu_s"], old["details_by_check"]
    (tmp_path / "alice.json").write_text(json.dumps(document), encoding="utf-8")
    assert read_record(tmp_path / "alice.json") is None
    old["details_by_check"] = {"occupied": [], "map": [], "updates": [], "inflated": [], "speed": ["too slow"]}
    (tmp_path / "alice.json").write_text(json.dumps(document), encoding="utf-8")
    assert read_record(tmp_path / "alice.json") is None  # a check this grader does not know

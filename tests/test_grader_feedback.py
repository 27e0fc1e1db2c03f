"""Feedback pictures of a failed case: drawn for maps of the case's size, never for a size the sandbox reported."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from grader import config
from grader.expected import Expected
from grader.feedback import score_details, write_pictures
from grader.results import CaseMaps, CaseResult, SubmissionResult
from grader.scoring import Checks, ScanChecker, score_maps
from grader.verdict import Verdict
from mapping_assignment.run_facts import FrameReader, encode_done, encode_scan

SHAPE = (3, 4)  # height, width


def failed_case(maps: CaseMaps) -> SubmissionResult:
    case = CaseResult("room", False, Verdict.WA, 0, 0, 0, config.POINTS_PER_CASE, Checks(False, True, False), 0.1, 0.1,
                      "failed: map (C)", maps=maps)  # fmt: skip
    return SubmissionResult("alice", "alice/mapping.py", "key", (case,), {})


def expected_maps() -> Expected:
    c_map = np.full(SHAPE, -1, np.int8)
    c_map[1, 2] = -2
    return Expected(c_map, c_map, np.where(c_map == -2, -2, -128).astype(np.int8), [(2, 1, 2, 1)])


def test_write_pictures_draws_nothing_for_a_map_of_0_by_10_to_the_15_cells(tmp_path: Path) -> None:
    expected = expected_maps()
    huge = np.empty((0, 10**15), np.int8)  # no byte: what a hostile child could make a map's shape say
    written = write_pictures(failed_case(CaseMaps(expected.c_map, huge, expected.inflated, huge)), tmp_path)
    folder = tmp_path / "alice" / "room"
    assert written == [folder / "expected_map.png", folder / "expected_inflated_map.png"]
    assert sorted(path.name for path in folder.iterdir()) == ["expected_inflated_map.png", "expected_map.png"]


def test_write_pictures_draws_all_three_pictures_of_a_map_of_the_case_size(tmp_path: Path) -> None:
    expected = expected_maps()
    got = expected.c_map.copy()
    got[0, 0] = 0
    written = write_pictures(failed_case(CaseMaps(expected.c_map, got, expected.inflated, None)), tmp_path)
    assert [path.name for path in written] == [
        "expected_map.png",
        "map.png",
        "map_difference.png",
        "expected_inflated_map.png",
    ]


def test_whole_map_of_no_cell_scores_wa_and_gets_no_picture(tmp_path: Path) -> None:
    """From the channel to the pictures: a 5x0 map passes the reader, loses the map check and is never drawn."""
    empty = np.empty((0, 5), np.int8)
    stream = encode_scan(0, empty, True, np.empty(0), np.empty(0, np.int8), {"error": "no update"})
    stream += encode_done("n0", 1, 0.1, 0.1, np.empty((4, 0), np.int8))
    scan, done = FrameReader(max_cells=SHAPE[0] * SHAPE[1]).feed(stream)
    checker = ScanChecker(SHAPE)
    checker.add(scan)
    expected = expected_maps()
    score = score_maps(expected, checker.cells, done.inflated, checker.summary(expected.touched_bounds))
    assert (score.e, score.c) == (0, 0) and score.checks.map is False and score.checks.inflated is False
    assert "map: the map is 5x0 cells, not the expected size" in score_details(score, [1])
    maps = CaseMaps(expected.c_map, checker.cells.copy(), expected.inflated, done.inflated)
    written = write_pictures(failed_case(maps), tmp_path)
    assert [path.name for path in written] == ["expected_map.png", "expected_inflated_map.png"]

"""The replay page's data and where it is written: make run, the grader's --feedback, and the first difference."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from grader_cases import SMALL_PARAMS, TEST_LIMITS, reference_variant, small_records, write_case
from replay_cases import (
    FLOOR_FOR_INT,
    OCCUPIED_BEFORE_FREE,
    ROUND_FOR_INT,
    data_of_page,
    edge_records,
    page_data,
    track_maps,
    write_public_case,
)

from conftest import REFERENCE, REPO, STUB
from mapkit.core.case import load_case
from mapkit.core.expected import read_expected
from mapkit.core.scan_changes import ChangeRecorder
from mapkit.grader.cli import main as grader_main
from mapkit.grader.judge.grading import GradeSettings, grade_case
from mapkit.grader.judge.results import CheckName
from mapkit.grader.judge.score_texts import first_difference_detail
from mapkit.grader.judge.submissions import find_submissions
from mapkit.grader.judge.suite import load_cases
from mapping_assignment.replay import MAX_RECORDED_CHANGES, ReplayInput, ReplayRecorder, replay_html
from mapping_assignment.run_command import main as run_main
from mapping_assignment.runner import run_case
from mapping_assignment.submission import load_submission, make_mapping

LIMITS = ["--cpu-limit", "5", "--wall-limit", "10", "--jobs", "2"]


def recorded_run(submission: Path, case_path: Path) -> tuple[ReplayRecorder, list[np.ndarray]]:
    """The run of ``submission`` recorded for a replay, and its map after every scan."""
    case = load_case(case_path)
    recorder = ReplayRecorder(case.params)
    maps = []

    def on_scan(index, grid_map, update) -> None:
        recorder(index, grid_map, update)
        maps.append(grid_map.cells())

    run_case(make_mapping(load_submission(submission), case.params.radius), case, submission, on_scan=on_scan)
    return recorder, maps


def test_make_run_writes_a_replay_with_the_run_and_the_reference_scan_by_scan(tmp_path: Path, capsys) -> None:
    case_path = write_public_case(tmp_path / "case", edge_records())
    submission = reference_variant(tmp_path, "rounding.py", ROUND_FOR_INT)
    assert run_main([str(case_path), "--mapping", str(submission), "--out", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    assert f"replay: {tmp_path / 'out' / 'replay.html'}" in printed
    assert "your map first differs from the reference after scan 0 (log line 1): cell (" in printed
    data = page_data(tmp_path / "out" / "replay.html")
    _, wanted = recorded_run(submission, case_path)
    maps = track_maps(data["run"], SMALL_PARAMS.width, SMALL_PARAMS.height)
    assert len(maps) == len(wanted) == data["scans"] == 7
    for got, want in zip(maps, wanted, strict=True):
        np.testing.assert_array_equal(got, want)
    reference = read_expected(case_path / "expected").changes
    for scan, got in enumerate(track_maps(data["reference"], SMALL_PARAMS.width, SMALL_PARAMS.height)):
        np.testing.assert_array_equal(got, reference.changes.map_after(scan))
    assert data["target"] == data["first"]["scan"] == 0
    assert data["lines"] == [1, 2, 3, 4, 5, 6, 7]


def test_a_case_without_the_reference_changes_replays_the_run_alone(tmp_path: Path) -> None:
    case_path = write_case(tmp_path / "hidden_like", small_records(3))
    assert run_main([str(case_path), "--mapping", str(REFERENCE), "--out", str(tmp_path / "out")]) == 0
    data = page_data(tmp_path / "out" / "replay.html")
    assert data["reference"] is None and data["first"] is None and data["target"] is None
    assert len(track_maps(data["run"], SMALL_PARAMS.width, SMALL_PARAMS.height)) == 3


def test_a_failing_run_leaves_a_partial_replay_that_says_so(tmp_path: Path, capsys) -> None:
    case_path = write_public_case(tmp_path / "case", small_records(4))
    crashing = reference_variant(
        tmp_path,
        "crash.py",
        {"        robot_x = pose.pose.position.x": "        robot_x = [1, 2][pose.header.seq - 1]"},
    )
    assert run_main([str(case_path), "--mapping", str(crashing), "--out", str(tmp_path / "out")]) == 1
    assert "replay of the scans before the failure" in capsys.readouterr().err
    data = page_data(tmp_path / "out" / "replay.html")
    assert data["run"]["scans"] == 2 and data["scans"] == 4
    assert data["notes"][0].startswith("partial: crash.py failed in update_map on scan 2")


def test_the_page_is_self_contained_and_its_text_cannot_end_its_script(tmp_path: Path) -> None:
    case = load_case(write_public_case(tmp_path / "case", small_records(2)))
    reference = read_expected(case.path / "expected").changes
    rectangles = [None if box is None else (box[0], box[1], box[2] - box[0] + 1, box[3] - box[1] + 1)
                  for box in reference.bounds]  # fmt: skip
    title = "</script><script>alert(1)</script>"
    page = replay_html(ReplayInput(case, title, reference.changes, rectangles, reference))
    assert "</script><script>alert(1)" not in page and data_of_page(page)["title"] == title
    assert not re.search(r"\b(src|href)\s*=|https?://|@import|url\(", page, flags=re.I)


def test_a_600_scan_replay_stays_under_5_mb_even_at_the_recording_budget() -> None:
    case = load_case(REPO / "testcases" / "public" / "odd_ranges_half_turn")
    assert len(case.records) > 600
    reference = read_expected(case.path / "expected").changes
    rectangles = [None if box is None else (box[0], box[1], box[2] - box[0] + 1, box[3] - box[1] + 1)
                  for box in reference.bounds]  # fmt: skip
    like_the_reference = replay_html(ReplayInput(case, "reference", reference.changes, rectangles, reference))
    assert len(like_the_reference.encode()) < 2 * 2**20
    # A run that rewrites much of its map every scan, recorded up to the budget.
    rng = np.random.default_rng(0)
    size = case.params.width * case.params.height
    recorder = ChangeRecorder(case.params.width, case.params.height, MAX_RECORDED_CHANGES)
    per_scan = MAX_RECORDED_CHANGES // len(case.records)
    for _ in case.records:
        cells = np.sort(rng.choice(size, per_scan, replace=False))
        recorder.add(cells, rng.choice(np.array([0, -2, -1], np.int8), per_scan))
    heavy = replay_html(ReplayInput(case, "heavy", recorder.result(), rectangles, reference))
    assert len(heavy.encode()) < 5 * 2**20


def test_the_recorder_stops_at_a_map_of_another_size(tmp_path: Path) -> None:
    case_path = write_case(tmp_path / "case", small_records(3))
    shrinking = reference_variant(
        tmp_path,
        "shrink.py",
        {"        return grid_map, update\n": (
            "        if pose.header.seq == 2:\n"
            "            from grid_map import GridMap\n"
            "            grid_map = GridMap('odom', 0.05, 10, 10)\n"
            "        return grid_map, update\n")},
    )  # fmt: skip
    recorder, _ = recorded_run(shrinking, case_path)
    assert recorder.recorder.result().scans == 1
    assert "a 10x10 map on scan 1" in recorder.recorder.stopped


@pytest.mark.parametrize(
    ("mistake", "wanted"),
    [
        (ROUND_FOR_INT, r"after scan 0 \(log line 1\): cell \(\d+, \d+\) expected \w+, got \w+ \(beam \d of that scan"),
        (
            OCCUPIED_BEFORE_FREE,
            r"after scan 6 \(log line 7\): cell \(\d+, \d+\) expected occupied, got free \(beam 0 of that",
        ),
        (FLOOR_FOR_INT, r"after scan 4 \(log line 5\): cell \(0, 30\) expected occupied, got free \(beam 0 of"),
    ],
    ids=["round", "occupied-before-free", "floor"],
)
def test_the_first_difference_names_the_scan_the_cell_and_the_beam(
    tmp_path: Path, mistake: dict[str, str], wanted: str
) -> None:
    case_path = write_public_case(tmp_path / "case", edge_records())
    recorder, _ = recorded_run(reference_variant(tmp_path, "mistake.py", mistake), case_path)
    reference = read_expected(case_path / "expected").changes
    detail = first_difference_detail(load_case(case_path), reference, recorder.recorder.result(), None)
    assert detail is not None and detail.check is CheckName.MAP
    assert detail.text.startswith("map: your map first differs from the reference after scan ")
    assert re.search(wanted, detail.text), detail.text


def test_the_reference_itself_has_no_first_difference(tmp_path: Path) -> None:
    case_path = write_public_case(tmp_path / "case", edge_records())
    recorder, _ = recorded_run(REFERENCE, case_path)
    reference = read_expected(case_path / "expected").changes
    assert first_difference_detail(load_case(case_path), reference, recorder.recorder.result(), None) is None


def test_grading_with_feedback_names_the_first_difference_and_writes_replays_of_public_cases_only(
    tmp_path: Path, capsys
) -> None:
    suite = tmp_path / "testcases"
    write_public_case(suite / "public" / "public_1", edge_records())
    write_case(suite / "hidden" / "hidden_1", small_records(4, shift=-0.1))
    submission = reference_variant(tmp_path / "alice", "mapping.py", ROUND_FOR_INT)
    feedback = tmp_path / "feedback"
    assert grader_main(["grade", str(submission), "--testcases", str(suite), "--feedback", str(feedback), *LIMITS]) == 0
    printed = capsys.readouterr().out
    lines = [line.strip() for line in printed.splitlines()]
    first = [line for line in lines if line.startswith("map: your map first differs from the reference after scan 0")]
    assert len(first) == 1 and "(beam " in first[0]
    assert lines.index(first[0]) < next(
        i for i, line in enumerate(lines) if "cells differ from the C-level map" in line
    )
    data = page_data(feedback / "alice" / "public_1" / "replay.html")
    assert data["first"]["text"] in first[0] and data["target"] == 0
    assert len(track_maps(data["run"], SMALL_PARAMS.width, SMALL_PARAMS.height)) == 7
    assert not (feedback / "alice" / "hidden_1").exists()
    assert "1 replay; also feedback.txt" in printed


def test_the_stub_graded_with_feedback_gets_a_replay_too(tmp_path: Path, capsys) -> None:
    suite = tmp_path / "testcases"
    write_public_case(suite / "public" / "public_1", small_records(3))
    feedback = tmp_path / "feedback"
    assert grader_main(["grade", str(STUB), "--testcases", str(suite), "--feedback", str(feedback), *LIMITS]) == 0
    assert "map: your map first differs from the reference after scan 0 (log line 1): cell (" in capsys.readouterr().out
    data = page_data(feedback / "mapping_assignment" / "public_1" / "replay.html")
    assert data["first"]["scan"] == 0 and data["run"]["scans"] == 3


def test_a_graded_run_keeps_its_replay_only_when_asked_but_always_names_its_first_difference(tmp_path: Path) -> None:
    cases = load_cases([write_public_case(tmp_path / "case", edge_records())])
    [submission] = find_submissions([reference_variant(tmp_path / "bob", "mapping.py", ROUND_FOR_INT)])
    plain = grade_case(submission, cases[0], GradeSettings(TEST_LIMITS))
    assert plain.replay is None
    [first] = [line for line in plain.check_lines(CheckName.MAP) if "first differs" in line]
    kept = grade_case(submission, cases[0], GradeSettings(TEST_LIMITS, replays=True))
    assert kept.replay is not None and kept.replay.run.scans == 7 and first in kept.detail_lines()

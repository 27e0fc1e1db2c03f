"""The grader's scoring rules, on hand-made frames (no sandbox)."""

from __future__ import annotations

import numpy as np
import pytest

from mapkit.core.expected import Expected
from mapkit.core.run_facts import ChannelError, ScanFrame, UpdateFacts
from mapkit.grader import config
from mapkit.grader.judge.scoring import ScanChecker, compare_maps, score_maps
from mapping_assignment.local.map_msgs import OccupancyGridUpdate
from mapping_assignment.scan_report import read_update, update_facts

SHAPE = (6, 8)  # height, width


def frame_after(before: np.ndarray, after: np.ndarray, update: UpdateFacts, index: int = 0) -> ScanFrame:
    changed = np.flatnonzero(after != before)
    return ScanFrame(index, after.shape, None, changed, after.reshape(-1)[changed], update)


def facts(x: int, y: int, width: int, height: int, after: np.ndarray, data: np.ndarray | None = None) -> UpdateFacts:
    """The update of the rectangle as a run reports it: its data (``after``'s cells there unless given) compared."""
    if data is None:
        data = after[max(y, 0) : y + height, max(x, 0) : x + width].reshape(-1)
    fields = {"x": x, "y": y, "width": width, "height": height}
    reported = update_facts(fields, np.asarray(data, np.int8).tobytes(), after)
    first = tuple(reported["first"]) if reported["first"] is not None else None
    return UpdateFacts(x, y, width, height, reported["length"], reported["differing"], first, "")


def one_scan() -> tuple[np.ndarray, np.ndarray]:
    before = np.full(SHAPE, -1, np.int8)
    after = before.copy()
    after[2, 3:5] = 0  # free cells at (3, 2), (4, 2)
    after[3, 5] = -2  # occupied at (5, 3)
    return before, after


def check(update: UpdateFacts, touched: tuple[int, int, int, int] | None = (2, 1, 6, 4)) -> str:
    """The reason the update of ``one_scan`` is invalid, or "" when it is valid."""
    before, after = one_scan()
    checker = ScanChecker(SHAPE)
    checker.add(frame_after(before, after, update))
    summary = checker.summary([touched])
    return summary.first.reason if summary.first else ""


@pytest.mark.parametrize("cases", [1, 3, 5, 8, 13])
def test_grade_thresholds_scale_with_case_count(cases: int) -> None:
    every_point, every_e_point = config.POINTS_PER_CASE * cases, config.E_POINTS * cases
    points = (every_point, every_point - 1, every_e_point, every_e_point - 1, 0)
    assert [config.grade_for(total, cases) for total in points] == ["C", "E", "E", "F", "F"]
    assert config.grade_for(0, 0) == config.FAIL_GRADE


def test_update_of_exactly_the_changed_cells_is_valid() -> None:
    _, after = one_scan()
    assert check(facts(3, 2, 3, 2, after)) == ""


def test_update_within_the_written_cells_is_valid() -> None:
    _, after = one_scan()
    assert check(facts(2, 1, 5, 4, after)) == ""


def test_update_reaching_outside_the_map_is_invalid() -> None:
    _, after = one_scan()
    assert "outside the 8x6 map" in check(facts(3, 2, 6, 2, after))


def test_update_with_negative_width_is_invalid() -> None:
    assert "negative" in check(UpdateFacts(3, 2, -1, 2, 0, None, None, ""))


def test_update_with_wrong_data_length_is_invalid() -> None:
    _, after = one_scan()
    assert "width·height is 6" in check(facts(3, 2, 3, 2, after, after[2:4, 3:6].reshape(-1)[:-1]))


def test_update_data_that_differs_from_the_map_is_invalid() -> None:
    _, after = one_scan()
    data = after[2:4, 3:6].reshape(-1).copy()
    data[1] = -1
    reason = check(facts(3, 2, 3, 2, after, data))
    assert "update.data differs from the map after this scan in 1 of 6 cells" in reason
    assert "(the first at cell (4, 2), update.data[1]: unknown in update.data, free in the map;" in reason
    assert "-1" not in reason


def test_update_claiming_a_difference_that_is_the_maps_value_is_a_false_report() -> None:
    _, after = one_scan()
    update = facts(3, 2, 3, 2, after)._replace(differing=1, first=(1, 0))
    with pytest.raises(ChannelError, match="is the map's"):
        check(update)


def test_update_data_compares_as_int8_so_254_is_occupied() -> None:
    _, data = read_update(OccupancyGridUpdate(x=5, y=3, width=1, height=1, data=[254]), 48)
    assert data == np.array([-2], np.int8).tobytes()
    _, after = one_scan()
    as_ros_bytes = (after[2:4, 3:6].reshape(-1).astype(np.int64) % 256).astype(np.uint8).view(np.int8)
    assert check(facts(3, 2, 3, 2, after, as_ros_bytes)) == ""


def test_update_missing_a_changed_cell_is_invalid() -> None:
    _, after = one_scan()
    assert "misses cells this scan changed" in check(facts(3, 2, 2, 1, after))


def test_update_of_the_whole_map_is_invalid() -> None:
    _, after = one_scan()
    assert "beyond the cells the reference wrote in this scan" in check(facts(0, 0, 8, 6, after))


def test_first_invalid_update_is_the_earliest_scan_whichever_check_finds_it() -> None:
    before, after = one_scan()
    checker = ScanChecker(SHAPE)
    # Scan 0 reaches beyond the reference's bounds: found only once they are known, in summary().
    checker.add(frame_after(before, after, facts(0, 0, 8, 6, after), index=0))
    data = after[2:4, 3:6].reshape(-1).copy()
    data[0] = 5
    # Scan 1 changes nothing and sends wrong data: found at once, in add().
    checker.add(frame_after(after, after, facts(3, 2, 3, 2, after, data), index=1))
    touched = [(2, 1, 6, 4), (2, 1, 6, 4)]
    summary = checker.summary(touched)
    assert (summary.scans, summary.invalid) == (2, 2)
    assert summary.first is not None
    assert (summary.first.scan, summary.first.allowed) == (0, touched[0])
    assert "beyond the cells the reference wrote in this scan" in summary.first.reason


def test_summary_against_other_bounds_judges_again() -> None:
    before, after = one_scan()
    checker = ScanChecker(SHAPE)
    checker.add(frame_after(before, after, facts(2, 1, 5, 4, after)))
    assert checker.summary([(2, 1, 6, 4)]).invalid == 0
    assert checker.summary([(3, 2, 5, 3)]).invalid == 1
    assert checker.summary([]).first.reason.endswith("so the update must be empty")  # type: ignore[union-attr]


def test_empty_update_is_invalid_when_the_scan_changed_cells() -> None:
    _, after = one_scan()
    assert "empty" in check(facts(0, 0, 0, 0, after))


def test_empty_update_is_valid_when_nothing_changed_and_nothing_was_written() -> None:
    cells = np.full(SHAPE, -1, np.int8)
    checker = ScanChecker(SHAPE)
    checker.add(frame_after(cells, cells, facts(0, 0, 0, 0, cells)))
    assert checker.summary([None]).invalid == 0


def test_non_empty_update_is_invalid_when_the_reference_wrote_nothing() -> None:
    cells = np.full(SHAPE, -1, np.int8)
    checker = ScanChecker(SHAPE)
    checker.add(frame_after(cells, cells, facts(0, 0, 1, 1, cells)))
    problem = checker.summary([None]).first
    assert problem is not None and "must be empty" in problem.reason


def test_unreadable_update_is_invalid_and_says_why() -> None:
    assert check(UpdateFacts(0, 0, 0, 0, 0, None, None, "update.x is a float")) == "update.x is a float"


def test_read_update_explains_wrong_types() -> None:
    assert "must be a whole number" in read_update(OccupancyGridUpdate(x=1.5), 10)[0]["error"]
    assert "not an integer" in read_update(OccupancyGridUpdate(width=1, height=1, data=[0.5]), 10)[0]["error"]
    assert "more than the map" in read_update(OccupancyGridUpdate(data=[0] * 11), 10)[0]["error"]
    assert "cannot be read" in read_update(object(), 10)[0]["error"]


def test_changes_that_change_nothing_are_refused() -> None:
    cells = np.full(SHAPE, -1, np.int8)
    forged = ScanFrame(0, SHAPE, None, np.array([3]), np.array([-1], np.int8), facts(0, 0, 0, 0, cells))
    with pytest.raises(ChannelError, match="did not change"):
        ScanChecker(SHAPE).add(forged)


def test_changes_out_of_order_are_refused() -> None:
    cells = np.full(SHAPE, -1, np.int8)
    forged = ScanFrame(0, SHAPE, None, np.array([5, 2]), np.array([0, 0], np.int8), facts(0, 0, 0, 0, cells))
    with pytest.raises(ChannelError, match="out of order"):
        ScanChecker(SHAPE).add(forged)


def test_map_of_another_size_makes_the_update_invalid() -> None:
    small = np.full((3, 3), 0, np.int8)
    frame = ScanFrame(0, (3, 3), small, np.empty(0), np.empty(0, np.int8), facts(0, 0, 1, 1, small))
    checker = ScanChecker(SHAPE)
    checker.add(frame)
    problem = checker.summary([(0, 0, 2, 2)]).first
    assert problem is not None and "3x3 cells" in problem.reason


def expected_maps() -> Expected:
    e_map = np.full(SHAPE, -1, np.int8)
    e_map[3, 5] = -2
    _, c_map = one_scan()
    inflated = c_map.copy()
    inflated[2:5, 4:7] = np.where(inflated[2:5, 4:7] == -2, -2, -128)
    return Expected(e_map, c_map, inflated, [(2, 1, 6, 4)])


def updates_ok(scans: int = 1):
    from mapkit.grader.judge.scoring import UpdateSummary

    return UpdateSummary(scans, 0, None)


def test_exact_maps_score_every_point() -> None:
    expected = expected_maps()
    score = score_maps(expected, expected.c_map.copy(), expected.inflated.copy(), updates_ok())
    assert (score.e, score.c) == (config.E_POINTS, config.C_POINTS)


def test_e_points_need_only_the_occupied_cells_of_the_e_map() -> None:
    expected = expected_maps()
    score = score_maps(expected, expected.e_map.copy(), None, updates_ok(), "inflate_map returned None")
    assert (score.e, score.c) == (config.E_POINTS, 0)
    assert score.checks == (False, True, False) and score.inflated_error


def test_a_missing_occupied_cell_loses_every_point() -> None:
    expected = expected_maps()
    final = expected.c_map.copy()
    final[3, 5] = 0
    score = score_maps(expected, final, expected.inflated.copy(), updates_ok())
    assert (score.e, score.c) == (0, 0)
    assert score.occupancy is not None and score.occupancy.first == ((5, 3, 1, 0),)


def test_c_point_needs_valid_updates_of_every_scan() -> None:
    expected = expected_maps()
    score = score_maps(expected, expected.c_map.copy(), expected.inflated.copy(), updates_ok(scans=0))
    assert (score.e, score.c) == (config.E_POINTS, 0)


def test_compare_maps_lists_the_first_cells_in_row_order() -> None:
    expected = np.zeros((3, 4), np.int8)
    got = expected.copy()
    got[2, 0] = got[0, 3] = -1
    assert compare_maps(expected, got).first == ((3, 0, 0, -1), (0, 2, 0, -1))
    assert compare_maps(expected, np.zeros((2, 2), np.int8)).shape == (2, 2)


def test_whole_map_larger_than_the_case_is_refused() -> None:
    large = np.full((SHAPE[0] + 1, SHAPE[1]), 0, np.int8)
    frame = ScanFrame(0, large.shape, large, np.empty(0), np.empty(0, np.int8), facts(0, 0, 1, 1, large))
    with pytest.raises(ChannelError, match="larger than the case's"):
        ScanChecker(SHAPE).add(frame)

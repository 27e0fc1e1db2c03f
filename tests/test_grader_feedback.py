"""Feedback pictures of a failed case: drawn for maps of the case's size, never for a size the sandbox reported."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
from PIL import Image

from mapkit.core.cells import (
    CELL_COLOURS,
    CELL_VALUES,
    DIFFERENCE_KINDS,
    FREE,
    OCCUPIED,
    UNKNOWN,
    UNUSUAL_DIFFERENCE,
    difference_kind,
)
from mapkit.core.expected import Expected
from mapkit.core.render import MIN_CELL_PIXELS, picture_scale, read_map_png
from mapkit.core.run_facts import FrameReader, encode_done, encode_scan
from mapkit.core.verdict import Verdict
from mapkit.grader import config
from mapkit.grader.judge.results import COURSE_LEVEL, CaseResult, SubmissionResult
from mapkit.grader.judge.score_texts import score_details
from mapkit.grader.judge.scoring import Checks, ScanChecker, UpdateProblem, UpdateSummary, score_maps
from mapkit.grader.levels.course import CaseMaps, CourseFacts
from mapkit.grader.levels.difference_pictures import difference_picture, zoom_window
from mapkit.grader.outputs.feedback import write_pictures

SHAPE = (3, 4)  # height, width


def failed_case(maps: CaseMaps) -> SubmissionResult:
    facts = CourseFacts(0, 0, Checks(False, True, False))
    case = CaseResult("room", False, COURSE_LEVEL, Verdict.WA, 0, config.POINTS_PER_CASE, facts, 0.1, 0.1,
                      "failed: map (C)", maps=maps)  # fmt: skip
    return SubmissionResult("alice", "alice/mapping.py", "key", (case,), {})


def drawn_paths(result: SubmissionResult, directory: Path) -> list[Path]:
    """Every picture ``write_pictures`` drew, in order."""
    return [path for drawn in write_pictures(result, directory) for path in drawn.paths]


def expected_maps() -> Expected:
    c_map = np.full(SHAPE, -1, np.int8)
    c_map[1, 2] = -2
    return Expected(c_map, c_map, np.where(c_map == -2, -2, -128).astype(np.int8), [(2, 1, 2, 1)])


def test_write_pictures_draws_nothing_for_a_map_of_0_by_10_to_the_15_cells(tmp_path: Path) -> None:
    expected = expected_maps()
    huge = np.empty((0, 10**15), np.int8)  # no byte: what a hostile child could make a map's shape say
    written = drawn_paths(failed_case(CaseMaps(expected.c_map, huge, expected.inflated, huge)), tmp_path)
    folder = tmp_path / "alice" / "room"
    assert written == [folder / "expected_map.png", folder / "expected_inflated_map.png"]
    assert sorted(path.name for path in folder.iterdir()) == ["expected_inflated_map.png", "expected_map.png"]


def test_write_pictures_draws_all_three_pictures_of_a_map_of_the_case_size(tmp_path: Path) -> None:
    expected = expected_maps()
    got = expected.c_map.copy()
    got[0, 0] = 0
    written = drawn_paths(failed_case(CaseMaps(expected.c_map, got, expected.inflated, None)), tmp_path)
    assert [path.name for path in written] == [
        "expected_map.png",
        "map.png",
        "map_difference.png",
        "map_difference_zoom.png",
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
    written = drawn_paths(failed_case(maps), tmp_path)
    assert [path.name for path in written] == ["expected_map.png", "expected_inflated_map.png"]


def rgb(path: Path) -> np.ndarray:
    with Image.open(path) as picture:
        return np.asarray(picture.convert("RGB"))


def test_each_pair_of_cell_values_that_differ_is_one_kind_with_its_own_colour() -> None:
    kinds = {difference_kind(want, got) for want, got in itertools.permutations(CELL_VALUES, 2)}
    assert kinds == set(DIFFERENCE_KINDS)
    assert difference_kind(OCCUPIED, FREE).name == "missing occupied"
    assert difference_kind(FREE, OCCUPIED).name == "extra occupied"  # walls first: also missing free
    assert difference_kind(7, FREE) is UNUSUAL_DIFFERENCE
    colours = [kind.colour for kind in (*DIFFERENCE_KINDS, UNUSUAL_DIFFERENCE)]
    faded = [tuple(int(c * 0.4 + 255 * 0.6) for c in colour) for colour in CELL_COLOURS.values()]
    assert len(set(colours)) == len(colours) and not set(colours) & {*CELL_COLOURS.values(), *faded}


def test_pictures_for_people_are_at_least_900_pixels_wide_and_3_a_cell() -> None:
    assert picture_scale((300, 300)) == MIN_CELL_PIXELS and picture_scale((60, 60)) == 15
    assert picture_scale((2, 2000)) == MIN_CELL_PIXELS and picture_scale((8000, 8000)) == 1


def difference_maps() -> tuple[np.ndarray, np.ndarray]:
    """A 60x50 map: a missing wall cell at (20, 10), an extra one at (40, 30), a free cell left unknown at (5, 5)."""
    expected = np.full((50, 60), FREE, np.int8)
    expected[10, 20] = OCCUPIED
    got = expected.copy()
    got[10, 20] = FREE
    got[30, 40] = OCCUPIED
    got[5, 5] = UNKNOWN
    return expected, got


def test_difference_picture_is_scaled_coloured_by_kind_with_a_legend_under_it(tmp_path: Path) -> None:
    expected, got = difference_maps()
    drawn_paths(failed_case(CaseMaps(expected, got, expected, got, focus=(20, 10))), tmp_path)
    folder = tmp_path / "alice" / "room"
    scale = 15
    assert np.array_equal(read_map_png(folder / "map.png")[::scale, ::scale], got)
    image = rgb(folder / "map_difference.png")
    assert image.shape[1] == 900 and image.shape[0] > 50 * scale
    drawn, legend = image[: 50 * scale], image[50 * scale :]

    def cell(x: int, y: int) -> tuple[int, ...]:
        return tuple(drawn[(49 - y) * scale + scale // 2, x * scale + scale // 2].tolist())

    kinds = {kind.name: kind.colour for kind in DIFFERENCE_KINDS}
    assert cell(20, 10) == kinds["missing occupied"]
    assert cell(40, 30) == kinds["extra occupied"]
    assert cell(5, 5) == kinds["missing free"]
    assert cell(50, 45) == (255, 255, 255)  # free and the same: white, faded
    for colour in (*kinds.values(), UNUSUAL_DIFFERENCE.colour):
        assert (legend == colour).all(axis=2).any(), f"the legend has no swatch of {colour}"


def test_zoomed_crop_is_around_the_first_difference_with_that_cell_outlined(tmp_path: Path) -> None:
    expected, got = difference_maps()
    drawn_paths(failed_case(CaseMaps(expected, got, expected, got, focus=(21, 11))), tmp_path)
    window = zoom_window(expected.shape, (20, 10))  # the differing cell nearest the first difference
    assert window == (0, 0, 39, 39)
    zoomed = rgb(tmp_path / "alice" / "room" / "map_difference_zoom.png")
    scale = picture_scale((40, 40))
    assert scale == 23 and zoomed.shape[1] == 40 * scale
    row, column = (39 - 10) * scale, 20 * scale  # the top left pixel of cell (20, 10) in the crop
    inside = tuple(zoomed[row + scale // 2, column + scale // 2].tolist())
    assert inside == next(kind.colour for kind in DIFFERENCE_KINDS if kind.name == "missing occupied")
    assert tuple(zoomed[row + scale // 2, column].tolist()) == (0, 0, 0)  # the outline
    crop = difference_picture(expected, got)[10:50, 0:40]
    assert np.array_equal(zoomed[1 : 40 * scale : scale, 1 : 40 * scale : scale][:3, :3], crop[:3, :3])


def test_map_text_counts_each_expected_and_got_pair() -> None:
    expected = expected_maps()
    final = expected.c_map.copy()
    final[0, :3] = FREE
    final[1, 2] = UNKNOWN
    score = score_maps(expected, final, expected.inflated, UpdateSummary(1, 0, None))
    [line] = [text for text in score_details(score, [1]) if text.startswith("map:")]
    assert line.startswith(
        "map: 4 cells differ from the C-level map: 3 expected unknown, got free; 1 expected occupied, got unknown"
    )


def test_update_text_gives_the_rectangle_as_ranges_and_the_cells_the_reference_wrote() -> None:
    expected = expected_maps()
    reason = "the rectangle reaches beyond the cells the reference wrote in this scan"
    problem = UpdateProblem(0, (76, 76, 148, 148), reason, (80, 80, 200, 200), (78, 78, 210, 210))
    score = score_maps(expected, expected.c_map, expected.inflated, UpdateSummary(1, 1, problem))
    [line] = [text for text in score_details(score, [7]) if text.startswith("updates:")]
    assert "scan 0 (log line 7): update x=76, y=76, width=148, height=148 (yours covers x 76..223, y 76..223)" in line
    assert "holding x 80..200, y 80..200 (the cells this scan changed)" in line
    assert "within x 78..210, y 78..210 (the cells the reference wrote)" in line

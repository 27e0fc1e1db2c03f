"""The vectorized reference against the readable one run through the runner, and against the course's maps."""

from __future__ import annotations

import math
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from mapkit.core.case import COURSE_PARAMS, Case, MapParams, load_case
from mapkit.core.course_log import ScanRecord
from mapkit.core.render import read_map_png
from mapkit.reference.fast import (
    C_SPACE,
    FREE,
    OCCUPIED,
    UNKNOWN,
    ReferenceMaps,
    ReferenceMapsError,
    beam_end_cells,
    build_reference_maps,
    inflate,
    trace_beams,
)
from mapping_assignment.runner import new_grid_map, run_case
from mapping_assignment.submission import load_submission, make_mapping

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "dd2410"
REFERENCE_PATH = REPO / "mapkit" / "reference" / "mapping.py"
needs_course_data = pytest.mark.skipif(not SHARED.is_dir(), reason=f"the course's data is absent: {SHARED}")

CHARACTERS = {"?": UNKNOWN, "_": FREE, "+": C_SPACE, "#": OCCUPIED}


@pytest.fixture(scope="module")
def reference() -> ModuleType:
    return load_submission(REFERENCE_PATH)


def scan_record(
    line: int,
    x: float,
    y: float,
    yaw: float,
    ranges: list[float] | np.ndarray,
    angle_min: float = 0.0,
    angle_increment: float = 2 * math.pi / 90,
    range_min: float = 0.12,
    range_max: float = 3.5,
) -> ScanRecord:
    """One log line: the robot at (x, y) heading ``yaw``, and its scan."""
    ranges = np.asarray(ranges, dtype=np.float64)
    return ScanRecord(
        line,
        line,
        line * 100_000_000,
        "odom",
        (x, y, 0.0),
        (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)),
        line,
        line * 100_000_000,
        "base_scan",
        angle_min,
        angle_min + angle_increment * max(ranges.size - 1, 0),
        angle_increment,
        0.0,
        0.0,
        range_min,
        range_max,
        ranges,
        np.empty(0),
    )


def make_case(records: list[ScanRecord], params: MapParams = COURSE_PARAMS) -> Case:
    return Case("generated", Path("generated.txt"), params, records, "")


def run_reference(reference: ModuleType, case: Case) -> ReferenceMaps:
    """The readable reference through the runner: C level with its update rectangles, then E level."""
    bounds: list[tuple[int, int, int, int] | None] = []

    def on_scan(index: int, grid_map: Any, update: Any) -> None:
        assert index == len(bounds)
        if update.width == 0 or update.height == 0:
            bounds.append(None)
        else:
            bounds.append((update.x, update.y, update.x + update.width - 1, update.y + update.height - 1))

    c_level = run_case(make_mapping(reference, case.params.radius), case, REFERENCE_PATH, on_scan=on_scan)
    e_level = run_case(make_mapping(reference, case.params.radius, "E"), case, REFERENCE_PATH)
    return ReferenceMaps(e_level.grid_map.cells(), c_level.grid_map.cells(), c_level.inflated.cells(), bounds)


def assert_same_maps(actual: ReferenceMaps, expected: ReferenceMaps) -> None:
    assert_array_equal(actual.e_map, expected.e_map, err_msg="E-level map")
    assert_array_equal(actual.c_map, expected.c_map, err_msg="C-level map")
    assert_array_equal(actual.inflated, expected.inflated, err_msg="inflated map")
    assert actual.touched_bounds == expected.touched_bounds
    assert actual.c_map.dtype == actual.e_map.dtype == actual.inflated.dtype == np.int8


def cells_from_text(picture: str) -> np.ndarray:
    """The inverse of ``grid_text``: top line is the highest y."""
    rows = [[CHARACTERS[c] for c in line.strip()] for line in picture.strip().splitlines()]
    return np.array(rows[::-1], dtype=np.int8)


# --- random cases -----------------------------------------------------------

SPECIAL_RANGES = ("inf", "nan", "zero", "range_min", "range_max", "below_min", "negative", "-inf")


def random_params(rng: np.random.Generator) -> MapParams:
    resolution = float(rng.choice([0.05, 0.1, 0.13, 0.25, 0.5, 1.0]))
    width, height = (int(n) for n in rng.integers(3, 41, size=2))
    origin_yaw = float(rng.choice([0.0, 0.0, 0.0, math.pi / 2, -math.pi / 4, math.pi, rng.uniform(-math.pi, math.pi)]))
    origin_x, origin_y = (float(v) for v in rng.uniform(-3.0, 3.0, size=2))
    return MapParams("odom", resolution, width, height, origin_x, origin_y, origin_yaw, int(rng.integers(0, 5)))


def random_record(rng: np.random.Generator, params: MapParams, line: int) -> ScanRecord:
    extent_x, extent_y = params.width * params.resolution, params.height * params.resolution
    # The robot in the map's axes, inside or up to 30 % beyond its edges, then in the world.
    u, v = rng.uniform(-0.3, 1.3) * extent_x, rng.uniform(-0.3, 1.3) * extent_y
    cos_o, sin_o = math.cos(params.origin_yaw), math.sin(params.origin_yaw)
    x = params.origin_x + u * cos_o - v * sin_o
    y = params.origin_y + u * sin_o + v * cos_o
    yaw = float(rng.choice([rng.uniform(-math.pi, math.pi), rng.integers(-4, 5) * math.pi / 4]))
    beams = int(rng.integers(1, 25))
    range_max = float(rng.uniform(0.3, 1.2) * max(extent_x, extent_y))
    range_min = float(rng.uniform(0.0, 0.2) * range_max)
    ranges = rng.uniform(0.0, 1.1 * range_max, size=beams)
    specials = {
        "inf": math.inf,
        "-inf": -math.inf,
        "nan": math.nan,
        "zero": 0.0,
        "range_min": range_min,
        "range_max": range_max,
        "below_min": range_min / 2,
        "negative": -0.5 * range_max,
    }
    for index in np.flatnonzero(rng.random(beams) < 0.25):
        ranges[index] = specials[str(rng.choice(SPECIAL_RANGES))]
    angle_min = float(rng.uniform(-math.pi, math.pi))
    increment = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.01, 0.8))
    return scan_record(line, x, y, yaw, ranges, angle_min, increment, range_min, range_max)


@pytest.mark.parametrize("seed", range(150))
def test_random_cases_match_readable_reference(reference: ModuleType, seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(3):
        params = random_params(rng)
        records = [random_record(rng, params, line) for line in range(1, int(rng.integers(1, 5)) + 1)]
        case = make_case(records, params)
        assert_same_maps(build_reference_maps(records, params), run_reference(reference, case))


@pytest.mark.parametrize("seed", range(10))
def test_ties_and_octants_match_readable_reference(reference: ModuleType, seed: int) -> None:
    """Beams that end on cell centres at exact 45 degrees and other odd ratios: the raytrace's ties."""
    rng = np.random.default_rng(1000 + seed)
    params = MapParams("odom", 0.1, 31, 27, -1.55, -1.35, 0.0, int(rng.integers(0, 4)))
    records = []
    for line in range(1, 13):
        # The robot at a cell centre; one beam to the centre of a cell (a, b) cells away.
        cell_x, cell_y = (int(n) for n in rng.integers(-3, 33, size=2))
        x = params.origin_x + (cell_x + 0.5) * params.resolution
        y = params.origin_y + (cell_y + 0.5) * params.resolution
        k = int(rng.integers(1, 8))
        a, b = (k * int(n) for n in [(1, 1), (3, 1), (1, 3), (5, 3), (3, 5), (1, 0), (0, 1), (2, 1)][line % 8])
        a, b = a * int(rng.choice([-1, 1])), b * int(rng.choice([-1, 1]))
        yaw = float(rng.uniform(-math.pi, math.pi))
        distance = params.resolution * math.hypot(a, b)
        records.append(scan_record(line, x, y, yaw, [distance], math.atan2(b, a) - yaw, 0.1, 0.01, 5.0))
    assert_same_maps(build_reference_maps(records, params), run_reference(reference, make_case(records, params)))


@pytest.mark.slow
def test_stage_start_matches_readable_reference(reference: ModuleType) -> None:
    """Real scans on the course's map; random ones like them when the course's data is absent."""
    if SHARED.is_dir():
        records = load_case(SHARED / "txt" / "stage_3.txt").records[:40]
    else:
        rng = np.random.default_rng(7)
        records = [
            scan_record(line, *rng.uniform(-1, 1, size=2), rng.uniform(-3, 3), rng.uniform(0.1, 3.6, size=90))
            for line in range(1, 41)
        ]
    case = make_case(records)
    assert_same_maps(build_reference_maps(records, COURSE_PARAMS), run_reference(reference, case))


def test_later_beam_of_a_scan_never_clears_an_end_cell(reference: ModuleType) -> None:
    # Two beams along the same bearing: the longer one passes through the shorter one's end.
    records = [scan_record(1, 0.01, 0.01, 0.0, [0.5, 1.0], angle_increment=0.0)]
    maps = build_reference_maps(records, COURSE_PARAMS)
    assert maps.c_map[150, 170] == OCCUPIED
    assert maps.c_map[150, 190] == OCCUPIED
    assert maps.c_map[150, 180] == FREE
    assert_same_maps(maps, run_reference(reference, make_case(records)))


def test_later_scan_clears_an_earlier_end_cell(reference: ModuleType) -> None:
    records = [
        scan_record(1, 0.01, 0.01, 0.0, [0.5]),
        scan_record(2, 0.01, 0.01, 0.0, [1.0]),
    ]
    maps = build_reference_maps(records, COURSE_PARAMS)
    assert maps.e_map[150, 170] == OCCUPIED
    assert maps.c_map[150, 170] == FREE
    assert maps.c_map[150, 190] == OCCUPIED
    assert maps.touched_bounds == [(150, 150, 170, 150), (150, 150, 190, 150)]
    assert_same_maps(maps, run_reference(reference, make_case(records)))


def test_robot_outside_the_map_writes_only_cells_inside(reference: ModuleType) -> None:
    params = MapParams("odom", 0.5, 6, 4, 0.0, 0.0, 0.0, 1)
    records = [
        scan_record(1, -1.2, 1.1, 0.0, [2.0, 9.0], angle_increment=0.0, range_max=10.0),  # enters the map
        scan_record(2, -1.2, 1.1, math.pi, [2.0], range_max=10.0),  # stays outside
        scan_record(3, 1.1, 1.1, 0.0, [0.0, math.inf, math.nan, 0.12, 3.5]),  # no beam in range
    ]
    maps = build_reference_maps(records, params)
    assert maps.touched_bounds == [(0, 2, 5, 2), None, None]
    assert_same_maps(maps, run_reference(reference, make_case(records, params)))


def test_zero_length_beam_marks_only_its_end_cell(reference: ModuleType) -> None:
    params = MapParams("odom", 1.0, 5, 5, 0.0, 0.0, 0.0, 0)
    records = [scan_record(1, 2.1, 2.1, 0.0, [0.3], range_min=0.1)]  # ends in the robot's own cell
    maps = build_reference_maps(records, params)
    expected = np.full((5, 5), UNKNOWN, dtype=np.int8)
    expected[2, 2] = OCCUPIED
    assert_array_equal(maps.c_map, expected)
    assert maps.touched_bounds == [(2, 2, 2, 2)]
    assert_same_maps(maps, run_reference(reference, make_case(records, params)))


def test_negative_coordinates_truncate_toward_zero() -> None:
    params = MapParams("odom", 1.0, 4, 4, 0.0, 0.0, 0.0, 0)
    # Hits at x = -0.5 and y = -0.5: int() makes both 0, so both end cells are in the map.
    records = [scan_record(1, 0.5, 0.5, 0.0, [1.0, 1.0], angle_min=math.pi, angle_increment=math.pi / 2)]
    ends = beam_end_cells(records, params)
    assert ends.end_x.tolist() == [0, 0]
    assert ends.end_y.tolist() == [0, 0]


def test_no_scans_give_unknown_maps() -> None:
    maps = build_reference_maps([], COURSE_PARAMS)
    assert_array_equal(maps.c_map, np.full((300, 300), UNKNOWN, dtype=np.int8))
    assert_array_equal(maps.e_map, maps.c_map)
    assert_array_equal(maps.inflated, maps.c_map)
    assert maps.touched_bounds == []


def test_non_finite_pose_names_the_line() -> None:
    records = [scan_record(1, 0.0, 0.0, 0.0, [1.0]), scan_record(7, math.nan, 0.0, 0.0, [1.0])]
    with pytest.raises(ReferenceMapsError, match="log line 7: the robot"):
        build_reference_maps(records, COURSE_PARAMS)


def test_absurdly_far_hit_names_the_line() -> None:
    records = [scan_record(3, 0.0, 0.0, 0.0, [1e12], range_max=math.inf)]
    with pytest.raises(ReferenceMapsError, match="log line 3: a beam's hit"):
        build_reference_maps(records, COURSE_PARAMS)


# --- the raytrace -------------------------------------------------------------


def assert_walks_match(reference: ModuleType, starts: list[tuple[int, int]], ends: list[tuple[int, int]]) -> None:
    mapping = make_mapping(reference, 0)
    start_x, start_y = np.array(starts).T
    end_x, end_y = np.array(ends).T
    walk = trace_beams(start_x, start_y, end_x, end_y)
    assert walk.starts.size == len(starts) + 1
    for beam, (start, end) in enumerate(zip(starts, ends, strict=True)):
        entries = slice(walk.starts[beam], walk.starts[beam + 1])
        cells = list(zip(walk.x[entries].tolist(), walk.y[entries].tolist(), strict=True))
        assert cells[-1] == end and not walk.recorded[entries][-1]
        assert walk.recorded[entries][:-1].all()
        assert cells[:-1] == mapping.raytrace(start, end), f"beam {start} -> {end}"


def test_raytrace_every_direction_up_to_eight_cells(reference: ModuleType) -> None:
    ends = [(3 + dx, -2 + dy) for dx in range(-8, 9) for dy in range(-8, 9)]
    assert_walks_match(reference, [(3, -2)] * len(ends), ends)


def test_raytrace_random_long_beams(reference: ModuleType) -> None:
    rng = np.random.default_rng(42)
    starts = [tuple(int(v) for v in rng.integers(-50, 50, size=2)) for _ in range(300)]
    ends = [(x + int(rng.integers(-200, 201)), y + int(rng.integers(-200, 201))) for x, y in starts]
    assert_walks_match(reference, starts, ends)


def test_raytrace_beams_too_long_for_int32_products(reference: ModuleType) -> None:
    assert_walks_match(reference, [(0, 0), (5, -3), (0, 0)], [(30_000, 7), (-9_000, 24_003), (15_000, -15_000)])


def test_raytrace_reversed_segment_is_not_the_same_cells(reference: ModuleType) -> None:
    # The walk breaks ties towards y, so reversing a beam changes its cells; both must match.
    assert_walks_match(reference, [(0, 0), (3, 1)], [(3, 1), (0, 0)])


def test_raytrace_of_no_beams() -> None:
    walk = trace_beams(
        np.array([], dtype=int), np.array([], dtype=int), np.array([], dtype=int), np.array([], dtype=int)
    )
    assert walk.x.size == walk.y.size == walk.recorded.size == 0
    assert walk.starts.tolist() == [0]


# --- inflation ----------------------------------------------------------------

MIXED = """
?_??_??
??_____
?__#___
???????
#______
"""


def test_inflate_radius_zero_changes_nothing() -> None:
    cells = cells_from_text(MIXED)
    assert_array_equal(inflate(cells, 0), cells)


def test_inflate_radius_one_is_a_cross() -> None:
    expected = """
    ?_??_??
    ??_+___
    ?_+#+__
    +??+???
    #+_____
    """
    assert_array_equal(inflate(cells_from_text(MIXED), 1), cells_from_text(expected))


def test_inflate_radius_two_is_a_disc_of_thirteen() -> None:
    expected = """
    ?_?+_??
    ??+++__
    +++#++_
    +++++??
    #+++___
    """
    assert_array_equal(inflate(cells_from_text(MIXED), 2), cells_from_text(expected))


def test_inflate_obstacle_at_the_corner_stays_inside_the_map() -> None:
    cells = cells_from_text("????\n????\n#???")
    assert_array_equal(inflate(cells, 2), cells_from_text("+???\n++??\n#++?"))


def test_inflate_never_overwrites_occupied_cells() -> None:
    cells = cells_from_text("_##_\n____\n#__#")
    assert_array_equal(inflate(cells, 1), cells_from_text("+##+\n++++\n#++#"))


def test_inflate_radius_beyond_the_map_covers_it() -> None:
    cells = cells_from_text("__?\n?#_")
    assert_array_equal(inflate(cells, 10), cells_from_text("+++\n+#+"))


def test_inflate_leaves_its_input_alone() -> None:
    cells = cells_from_text(MIXED)
    before = cells.copy()
    inflated = inflate(cells, 3)
    assert_array_equal(cells, before)
    assert inflated.dtype == np.int8 and inflated.shape == cells.shape


def test_inflate_matches_readable_reference_on_random_maps(reference: ModuleType) -> None:
    rng = np.random.default_rng(5)
    for radius in range(6):
        params = MapParams("odom", 0.1, int(rng.integers(1, 30)), int(rng.integers(1, 30)), 0.0, 0.0, 0.0, radius)
        values = rng.choice(
            [UNKNOWN, FREE, OCCUPIED, C_SPACE], p=[0.4, 0.4, 0.05, 0.15], size=(params.height, params.width)
        )
        grid = new_grid_map(params)
        for (y, x), value in np.ndenumerate(values):
            grid[x, y] = value
        expected = make_mapping(reference, radius).inflate_map(grid).cells()
        assert_array_equal(inflate(values.astype(np.int8), radius), expected)


# --- the course's own maps ------------------------------------------------------


@needs_course_data
@pytest.mark.parametrize("stage", [1, 2, 3, 4])
def test_official_stage_maps(stage: int) -> None:
    case = load_case(SHARED / "txt" / f"stage_{stage}.txt")
    maps = build_reference_maps(case.records, case.params)
    correct = SHARED / "correct_maps" / f"stage_{stage}"
    assert_array_equal(maps.e_map, read_map_png(correct / "e_map.png"))
    assert_array_equal(maps.c_map, read_map_png(correct / "c_map.png"))
    assert_array_equal(maps.inflated, read_map_png(correct / "c_inflated_map.png"))
    assert len(maps.touched_bounds) == len(case.records)

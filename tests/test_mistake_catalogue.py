"""Every entry of ``mapkit/reference/catalogue.py`` is a real mistake, and does what its description says.

Each entry has a proof: a tiny input built for it (``PROOFS``), on which the
reference (``mapkit/reference/mapping.py``) and the entry's variant of
``mapkit/reference/vectorized_mapping.py`` run in this process through the
runner. Its test writes out by hand what each returns where they differ,
and checks that they agree everywhere the description implies: a mistake
in the update or the inflation never changes the final map, one in the
inflation changes the inflated map only. The base the variants are made
from must be the reference bit for bit, or a proof would show the base's
difference instead of the mistake's.

Maps are text pictures, top line the highest row: ``?`` unknown, ``_``
free, ``#`` occupied, ``+`` C-space. Nearly every input is drawn on an 8x4
map of 1 m cells with its corner at (0, 0), where a point's cell is its
coordinates truncated.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest
from catalogue_probes import (
    BASE,
    REFERENCE,
    Outcome,
    Update,
    assert_map,
    assert_own_updates_and_inflation,
    assert_same,
    map_params,
    run,
    run_file,
    scan,
)
from numpy.testing import assert_array_equal

from mapkit.core.case import MapParams, load_case
from mapkit.core.cells import FREE, OCCUPIED, UNKNOWN
from mapkit.core.course_log import ScanRecord
from mapkit.reference.catalogue import MISTAKES, CatalogueError, Mistake, Step, by_name, mistake_text
from mapkit.reference.fast import build_reference_maps

PUBLIC = Path(__file__).resolve().parents[1] / "testcases" / "public"
SMALL = map_params(8, 4)
F, W, U = FREE, OCCUPIED, UNKNOWN  # free, wall, unknown: short, so a row of update data fits on a line
NAN, INF = math.nan, math.inf
DIAGONAL = 2 * math.sqrt(2)  # two cells along x and two along y


class Proof(NamedTuple):
    """An input built to show one mistake: the scans, in order, and the map they are drawn on."""

    scans: tuple[ScanRecord, ...]
    params: MapParams


def proof(*scans: ScanRecord, params: MapParams = SMALL) -> Proof:
    # Numbered as log lines, so an error names the scan that raised it.
    return Proof(tuple(record._replace(line=n) for n, record in enumerate(scans, start=1)), params)


# Several mistakes of one step share their input: the step done right makes one picture, each mistake another.
_UPDATE = proof(scan((2.5, 1.5), [3.0, 2.0]))  # a beam east and one north: a 4x3 rectangle from (2, 1)
_INFLATION = proof(scan((0.5, 1.5), [3.0]))  # one wall at (3, 1), free cells left of it
_LATER_BEAM_CROSSES = proof(scan((0.5, 1.5), [2.0, 5.0], angle_increment=0.1))
_EARLIER_BEAM_CROSSES = proof(scan((0.5, 1.5), [5.0, 2.0], angle_min=0.1, angle_increment=-0.1))
_TIE = scan((0.5, 0.5), [DIAGONAL], angle_min=math.pi / 4)  # exactly through the corners of cells

# Each entry's inputs: the first is the one its main test draws; an entry whose walls move only when the
# run revisits a cell also has an input where they do, so that every entry's level can be checked here.
PROOFS: dict[str, tuple[Proof, ...]] = {
    "round_cells": (proof(scan((0.2, 2.2), [4.4])),),
    "floor_cells": (proof(scan((2.5, 1.5), [3.0], angle_min=math.pi)),),
    "int_before_origin": (proof(scan((0.2, 1.5), [3.5]), params=map_params(8, 4, origin=(-0.5, 0.0))),),
    "origin_added": (proof(scan((1.5, 1.5), [3.0]), params=map_params(8, 4, origin=(1.0, 0.0))),),
    "cells_transposed": (proof(scan((0.5, 0.5), [3.0]), params=map_params(6, 6)),),
    "range_min_inclusive": (proof(scan((0.5, 1.5), [1.0, 2.0], range_min=1.0)),),
    "range_max_inclusive": (proof(scan((0.5, 1.5), [3.0, 2.0], range_max=3.0)),),
    "nan_not_skipped": (proof(scan((0.5, 1.5), [NAN, 2.0])),),
    "range_max_not_checked": (
        proof(scan((0.5, 1.5), [5.0, 2.0], range_max=3.0)),
        proof(scan((0.5, 1.5), [INF, 2.0], range_max=3.0)),
    ),
    "inf_as_range_max": (proof(scan((0.5, 1.5), [INF, 2.0], range_max=3.0)),),
    "bearing_without_yaw": (proof(scan((0.5, 0.5), [3.0], yaw=math.pi / 2)),),
    "bearing_without_angle_min": (proof(scan((0.5, 0.5), [3.0], angle_min=math.pi / 2)),),
    "beams_counted_from_one": (proof(scan((0.5, 0.5), [3.0])),),
    "increment_from_angle_max": (proof(scan((0.5, 0.5), [3.0, 2.0], angle_max=math.pi / 4)),),
    "cos_sin_swapped": (proof(scan((3.5, 3.5), [3.0], angle_min=math.pi)),),
    "right_edge_inclusive": (proof(scan((5.5, 1.5), [3.0])),),
    "top_edge_inclusive": (proof(scan((1.5, 1.5), [3.0], angle_min=math.pi / 2)),),
    "left_column_excluded": (proof(scan((3.5, 1.5), [3.0], angle_min=math.pi)),),
    "bottom_row_excluded": (proof(scan((1.5, 2.5), [2.0], angle_min=-math.pi / 2)),),
    "last_column_excluded": (proof(scan((4.5, 1.5), [3.0])),),
    "last_row_excluded": (proof(scan((1.5, 0.5), [3.0], angle_min=math.pi / 2)),),
    "occupied_before_free": (_EARLIER_BEAM_CROSSES,),
    "free_overwrites_walls": (_LATER_BEAM_CROSSES,),
    "robot_cell_rounded": (
        proof(scan((0.7, 1.2), [3.0])),
        proof(scan((3.2, 1.2), [2.7], angle_min=math.pi), scan((0.7, 1.2), [3.0])),
    ),
    "raytrace_without_tie_cell": (
        proof(_TIE),
        proof(scan((3.5, 0.5), [2.0], angle_min=math.pi), _TIE),
    ),
    "rectangle_from_end_cells": (_INFLATION,),
    "rectangle_one_short": (_UPDATE,),
    "rectangle_from_map_origin": (_UPDATE,),
    "rectangle_transposed": (_UPDATE,),
    "rectangle_whole_map": (_UPDATE,),
    "data_in_column_order": (_UPDATE,),
    "square_inflation": (_INFLATION,),
    "inflation_radius_exclusive": (_INFLATION,),
    "inflation_half_open": (_INFLATION,),
    "inflation_from_c_space": (_INFLATION,),
    "inflation_overwrites_walls": (_INFLATION,),
    "inflation_of_free_cells_only": (_INFLATION,),
    "inflation_wraps_at_the_edges": (proof(scan((3.5, 1.5), [3.0], angle_min=math.pi)),),
}


def outcomes(name: str, folder: Path, which: int = 0) -> tuple[Outcome, Outcome]:
    """The reference's and the variant ``name``'s outcome on the entry's proof number ``which``."""
    chosen = PROOFS[name][which]
    return run(name, folder, list(chosen.scans), chosen.params)


def wall_moved(reference: Outcome, variant: Outcome) -> bool:
    """Whether the variant would lose the E points here: a run that fails, or an occupied cell that differs."""
    return variant.error is not None or not np.array_equal(variant.walls, reference.walls)


# --- every entry is proven --------------------------------------------------------------------------------


def test_every_entry_has_a_proof_input():
    assert set(PROOFS) == {mistake.name for mistake in MISTAKES}


def test_every_entry_has_a_test_named_after_it():
    tests = [name for name, value in globals().items() if name.startswith("test_") and callable(value)]
    unproven = [m.name for m in MISTAKES if not any(test.startswith(f"test_{m.name}_") for test in tests)]
    assert unproven == []


@pytest.mark.parametrize("mistake", MISTAKES, ids=[m.name for m in MISTAKES])
def test_every_entry_differs_from_the_reference_on_its_proof(tmp_path: Path, mistake: Mistake):
    reference, variant = outcomes(mistake.name, tmp_path)
    assert reference.error is None
    assert (
        variant.error is not None
        or variant.updates != reference.updates
        or not np.array_equal(variant.c_map, reference.c_map)
        or not np.array_equal(variant.inflated, reference.inflated)
    ), "the variant returned what the reference did: not a mistake on this input"


@pytest.mark.parametrize("mistake", MISTAKES, ids=[m.name for m in MISTAKES])
def test_every_entry_costs_its_level_on_its_proofs(tmp_path: Path, mistake: Mistake):
    # The audit grades the level on the graded cases; on the proofs, an E entry must move a wall (or fail)
    # somewhere, a C entry nowhere, and one of both levels must do each on one of its inputs.
    moved = []
    for which in range(len(PROOFS[mistake.name])):
        folder = tmp_path / str(which)
        folder.mkdir()
        moved.append(wall_moved(*outcomes(mistake.name, folder, which)))
    if mistake.costs == "C":
        assert not any(moved), "a C-level entry moved a wall or failed"
    else:
        assert any(moved), "an E-level entry moved no wall on any of its inputs"
    if mistake.costs == "both":
        assert not all(moved), "an entry of both levels needs an input where it costs the C point alone"


def test_mistake_text_refuses_a_snippet_not_in_the_base():
    missing = Mistake("missing", "a snippet the base lacks", Step.UPDATE, "C", "update.width = 42\n", "")
    with pytest.raises(CatalogueError, match=r"'missing' expects its snippet exactly once, found it 0 times"):
        mistake_text(BASE.read_text(encoding="utf-8"), missing)


def test_mistake_text_refuses_a_snippet_twice_in_the_base():
    base = BASE.read_text(encoding="utf-8")
    twice = "return grid_map, update\n"
    assert base.count(twice) == 2  # the early return of a scan that wrote nothing, and the last line
    doubled = Mistake("doubled", "a snippet the base has twice", Step.UPDATE, "C", twice, "return None\n")
    with pytest.raises(CatalogueError, match=r"'doubled' expects its snippet exactly once, found it 2 times"):
        mistake_text(base, doubled)


def test_mistake_text_is_the_base_with_one_replacement_and_a_first_line():
    base = BASE.read_text(encoding="utf-8")
    mistake = by_name("round_cells")
    text = mistake_text(base, mistake)
    first, rest = text.split("\n", 1)
    assert first == f"# Mistake round_cells: {mistake.description}"
    assert rest.replace(mistake.new, mistake.old) == base


def test_by_name_refuses_an_unknown_name():
    with pytest.raises(CatalogueError, match=r"no mistake 'rounded_cells' in the catalogue"):
        by_name("rounded_cells")


# --- the base is the reference ----------------------------------------------------------------------------


def run_public(name: str, path: Path) -> tuple[Outcome, MapParams, list[ScanRecord]]:
    case = load_case(PUBLIC / name)
    records = case.records[:60]
    return run_file(path, records, case.params), case.params, records


# The readable reference takes about a second a case for 60 scans: two cases with it, every case against
# the fast reference, which is tested bit for bit against the readable one in test_fast_reference.py.
@pytest.mark.slow
@pytest.mark.parametrize("name", ["coarse_map_thin_walls", "corridor_past_the_map_edge"])
def test_base_is_the_reference_bit_for_bit_on_public_cases(name: str):
    base, _, _ = run_public(name, BASE)
    reference, _, _ = run_public(name, REFERENCE)
    assert base.error is None and base.warned == ()
    assert_same(base, reference, "c_map", "updates", "inflated")


@pytest.mark.parametrize("name", sorted(p.name for p in PUBLIC.iterdir() if (p / "case.txt").is_file()))
def test_base_gives_the_fast_references_maps_and_rectangles_on_public_cases(name: str):
    base, params, records = run_public(name, BASE)
    expected = build_reference_maps(records, params)
    assert base.error is None
    assert_array_equal(base.c_map, expected.c_map)
    assert_array_equal(base.inflated, expected.inflated)
    rectangles = [(u.x, u.y, u.x + u.width - 1, u.y + u.height - 1) if u.width else None for u in base.updates]
    assert rectangles == expected.touched_bounds
    assert_own_updates_and_inflation(base, params.radius)


def random_case(rng: np.random.Generator) -> tuple[list[ScanRecord], MapParams]:
    """A few scans on a small map with any origin, beams of any direction and the readings that need care."""
    resolution = float(rng.choice([0.25, 0.5, 1.0]))
    width, height = (int(n) for n in rng.integers(2, 13, size=2))
    origin_yaw = float(rng.choice([0.0, 0.0, math.pi / 2, -math.pi / 4, rng.uniform(-math.pi, math.pi)]))
    origin = (float(v) for v in rng.uniform(-2.0, 2.0, size=2))
    params = MapParams("odom", resolution, width, height, *origin, origin_yaw, int(rng.integers(0, 3)))
    extent = max(width, height) * resolution
    cos_o, sin_o = math.cos(origin_yaw), math.sin(origin_yaw)
    records = []
    for _ in range(int(rng.integers(1, 4))):
        # Robots near the map and beams past its edges: the bounds checks and negative offsets.
        u, v = rng.uniform(-0.3, 1.3, size=2) * (width * resolution, height * resolution)
        robot = params.origin_x + u * cos_o - v * sin_o, params.origin_y + u * sin_o + v * cos_o
        range_min, range_max = 0.1 * extent, extent
        ranges = rng.uniform(0.0, 1.2 * range_max, size=int(rng.integers(1, 13)))
        special = rng.random(ranges.size) < 0.3
        ranges[special] = rng.choice([INF, -INF, NAN, 0.0, range_min, range_max, -1.0], size=int(special.sum()))
        increment = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.05, 1.0))
        yaw, angle_min = (float(a) for a in rng.uniform(-math.pi, math.pi, size=2))
        records.append(scan(robot, ranges.tolist(), yaw, angle_min, increment, None, range_min, range_max))
    return [record._replace(line=n) for n, record in enumerate(records, start=1)], params


@pytest.mark.parametrize("seed", range(40))
def test_base_is_the_reference_bit_for_bit_on_random_small_inputs(seed: int):
    records, params = random_case(np.random.default_rng(seed))
    base = run_file(BASE, records, params)
    reference = run_file(REFERENCE, records, params)
    assert base.error is None
    assert_same(base, reference, "c_map", "updates", "inflated")


AFTER_THE_MAP = [m for m in MISTAKES if m.step in (Step.UPDATE, Step.INFLATION)]


@pytest.mark.parametrize("mistake", AFTER_THE_MAP, ids=[m.name for m in AFTER_THE_MAP])
def test_update_and_inflation_entries_never_change_the_final_map(tmp_path: Path, mistake: Mistake):
    # What the proofs show on one input, on a few random ones: these steps read the map, never write it.
    rng = np.random.default_rng(sum(map(ord, mistake.name)))
    for which in range(6):
        records, params = random_case(rng)
        folder = tmp_path / str(which)
        folder.mkdir()
        reference, variant = run(mistake.name, folder, records, params)
        assert variant.error is None
        assert_same(variant, reference, "c_map")
        if mistake.step is Step.INFLATION:
            assert_same(variant, reference, "updates")


# --- where a point lands: world to cell -------------------------------------------------------------------


def test_round_cells_moves_the_end_cell_right_of_a_half(tmp_path: Path):
    # The beam ends at x = 4.6: truncated to cell 4, rounded to cell 5.
    reference, variant = outcomes("round_cells", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ____#???
        ????????
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        _____#??
        ????????
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_round_cells_keeps_cells_below_a_half(tmp_path: Path):
    # Offsets 0.2 and 4.4 round down as they truncate: no difference, hence the proof's 4.6.
    records = [scan((0.2, 2.2), [4.2])]
    reference, variant = run("round_cells", tmp_path, records, SMALL)
    assert_same(variant, reference, "c_map", "updates", "inflated")


def test_floor_cells_drops_the_wall_half_a_cell_left_of_the_map(tmp_path: Path):
    # The beam west ends at x = -0.5: int() puts it in column 0, floor() in column -1, outside the map,
    # and the beam's free cells then run on into column 0.
    reference, variant = outcomes("floor_cells", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ????????
        #__?????
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ????????
        ___?????
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_int_before_origin_moves_the_wall_on_a_map_with_its_corner_between_cells(tmp_path: Path):
    # The corner at x = -0.5: the hit at 3.7 is 4.2 cells in (cell 4), but int(3.7) - int(-0.5) = 3.
    reference, variant = outcomes("int_before_origin", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ????????
        ____#???
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ????????
        ___#????
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_origin_added_shifts_the_map_by_twice_the_origin(tmp_path: Path):
    # The corner at x = 1: the robot at 1.5 is in cell 0 and its hit at 4.5 in cell 3; adding the
    # origin puts them at 2.5 and 5.5, two cells further.
    reference, variant = outcomes("origin_added", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ????????
        ___#????
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ????????
        ??___#??
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_cells_transposed_draws_the_beam_along_row_0_up_column_0(tmp_path: Path):
    # grid_map[y, x]: the beam east along row 0 lands in column 0, its wall at (0, 3).
    reference, variant = outcomes("cells_transposed", tmp_path)
    assert_map(
        reference.c_map,
        """
        ??????
        ??????
        ??????
        ??????
        ??????
        ___#??
        """,
    )
    assert_map(
        variant.c_map,
        """
        ??????
        ??????
        #?????
        _?????
        _?????
        _?????
        """,
    )
    assert reference.updates == (Update(0, 0, 4, 1, (F, F, F, W)),)
    # Its update still describes row 0, which no longer holds what the map does.
    assert variant.updates == (Update(0, 0, 4, 1, (F, F, F, W)),)


def test_cells_transposed_fails_on_a_map_wider_than_high(tmp_path: Path):
    # Cell (6, 0) of an 8x6 map is written as (0, 6): row 6 of a map with 6 rows, which the map refuses.
    reference, variant = run("cells_transposed", tmp_path, [scan((0.5, 0.5), [7.0])], map_params(8, 6))
    assert_map(
        reference.c_map,
        """
        ????????
        ????????
        ????????
        ????????
        ????????
        _______#
        """,
    )
    assert variant.error == (
        "IndexError: cell (0, 6) is outside the 8x6 map; check is_in_bounds before reading or writing a cell"
    )
    assert variant.updates == ()  # update_map raised on the first scan


# --- which beams count ------------------------------------------------------------------------------------


def test_range_min_inclusive_draws_a_reading_of_exactly_range_min(tmp_path: Path):
    # Beam 0 reads range_min (1.0) east; beam 1, north, is an ordinary reading both draw.
    reference, variant = outcomes("range_min_inclusive", tmp_path)
    assert_map(
        reference.c_map,
        """
        #???????
        _???????
        _???????
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        #???????
        _???????
        _#??????
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_range_max_inclusive_draws_a_reading_of_exactly_range_max(tmp_path: Path):
    reference, variant = outcomes("range_max_inclusive", tmp_path)
    assert_map(
        reference.c_map,
        """
        #???????
        _???????
        _???????
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        #???????
        _???????
        ___#????
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_nan_not_skipped_raises_value_error_on_a_nan_reading(tmp_path: Path):
    reference, variant = outcomes("nan_not_skipped", tmp_path)
    assert_map(
        reference.c_map,
        """
        #???????
        _???????
        _???????
        ????????
        """,
    )
    assert variant.error == "ValueError: cannot convert float NaN to integer"
    assert variant.updates == ()  # update_map raised on the first scan


def test_nan_not_skipped_still_skips_readings_out_of_range(tmp_path: Path):
    # The check is the reference's but for nan: range_min, range_max, inf and below range_min are skipped.
    records = [scan((0.5, 1.5), [0.1, 9.0, INF, 0.05, 2.0], angle_increment=math.pi / 8, range_min=0.1)]
    reference, variant = run("nan_not_skipped", tmp_path, records, SMALL)
    assert_same(variant, reference, "c_map", "updates", "inflated")


def test_range_max_not_checked_draws_a_reading_past_range_max(tmp_path: Path):
    # Beam 0 reads 5.0 past range_max 3.0: the reference skips it, the variant draws it.
    reference, variant = outcomes("range_max_not_checked", tmp_path)
    assert_map(
        reference.c_map,
        """
        #???????
        _???????
        _???????
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        #???????
        _???????
        _____#??
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_range_max_not_checked_fails_on_an_inf_reading(tmp_path: Path):
    # The inf end's y is inf * sin(0), nan, which makes its map x nan too: int() of it raises.
    reference, variant = outcomes("range_max_not_checked", tmp_path, 1)
    assert reference.error is None
    assert variant.error == "ValueError: cannot convert float NaN to integer"


def test_inf_as_range_max_draws_a_wall_at_range_max_for_inf(tmp_path: Path):
    # Beam 0 saw nothing (inf) east; range_max is 3.0, so the variant puts a wall 3 cells east.
    reference, variant = outcomes("inf_as_range_max", tmp_path)
    assert_map(
        reference.c_map,
        """
        #???????
        _???????
        _???????
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        #???????
        _???????
        ___#????
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_inf_as_range_max_also_draws_a_reading_of_exactly_range_max(tmp_path: Path):
    # Not in the description: to draw the inf it counts readings up to range_max inclusive, so a reading of
    # exactly range_max (3.0 here) gets a wall as in range_max_inclusive.
    records = list(PROOFS["range_max_inclusive"][0].scans)
    reference, variant = run("inf_as_range_max", tmp_path, records, SMALL)
    assert_map(
        variant.c_map,
        """
        #???????
        _???????
        ___#????
        ????????
        """,
    )
    assert not np.array_equal(variant.c_map, reference.c_map)


# --- the bearing and the end point ------------------------------------------------------------------------


def test_bearing_without_yaw_draws_a_robot_facing_north_as_facing_east(tmp_path: Path):
    reference, variant = outcomes("bearing_without_yaw", tmp_path)
    assert_map(
        reference.c_map,
        """
        #???????
        _???????
        _???????
        _???????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ????????
        ????????
        ___#????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_bearing_without_angle_min_turns_a_scan_starting_north_east(tmp_path: Path):
    reference, variant = outcomes("bearing_without_angle_min", tmp_path)
    assert_map(
        reference.c_map,
        """
        #???????
        _???????
        _???????
        _???????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ????????
        ????????
        ___#????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_beams_counted_from_one_turns_beam_0_by_one_increment(tmp_path: Path):
    # Beam 0 points east (bearing 0); counted from one it points one increment (90 degrees) further: north.
    reference, variant = outcomes("beams_counted_from_one", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ????????
        ????????
        ___#????
        """,
    )
    assert_map(
        variant.c_map,
        """
        #???????
        _???????
        _???????
        _???????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_increment_from_angle_max_misplaces_a_beam_when_the_span_disagrees(tmp_path: Path):
    # Two beams 90 degrees apart (angle_increment) in a scan whose angle_max says 45: the variant puts beam 1
    # at 45 degrees, 2 m out at (1.9, 1.9), instead of north.
    reference, variant = outcomes("increment_from_angle_max", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        #???????
        _???????
        ___#????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ????????
        _#??????
        ___#????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_increment_from_angle_max_matches_when_the_span_agrees(tmp_path: Path):
    records = [scan((0.5, 0.5), [3.0, 2.0], angle_max=math.pi / 2)]
    reference, variant = run("increment_from_angle_max", tmp_path, records, SMALL)
    assert_same(variant, reference, "c_map", "updates", "inflated")


def test_cos_sin_swapped_mirrors_a_beam_west_to_south(tmp_path: Path):
    # Bearing 180 degrees: x + 3 cos, y + 3 sin is west; x + 3 sin, y + 3 cos is south.
    reference, variant = outcomes("cos_sin_swapped", tmp_path)
    assert_map(
        reference.c_map,
        """
        #___????
        ????????
        ????????
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ???_????
        ???_????
        ???_????
        ???#????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


# --- the bounds check -------------------------------------------------------------------------------------


def test_right_edge_inclusive_fails_on_a_beam_ending_in_column_width(tmp_path: Path):
    # The beam ends at x = 8.5, column 8 of an 8-wide map: the reference writes its free cells only.
    reference, variant = outcomes("right_edge_inclusive", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ????????
        ?????___
        ????????
        """,
    )
    assert variant.error == "IndexError: index 8 is out of bounds for axis 1 with size 8"
    assert variant.updates == ()  # update_map raised on the first scan


def test_top_edge_inclusive_fails_on_a_beam_ending_in_row_height(tmp_path: Path):
    reference, variant = outcomes("top_edge_inclusive", tmp_path)
    assert_map(
        reference.c_map,
        """
        ?_??????
        ?_??????
        ?_??????
        ????????
        """,
    )
    assert variant.error == "IndexError: index 4 is out of bounds for axis 0 with size 4"
    assert variant.updates == ()  # update_map raised on the first scan


def test_left_column_excluded_leaves_a_wall_in_column_0_unknown(tmp_path: Path):
    reference, variant = outcomes("left_column_excluded", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ????????
        #___????
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ????????
        ?___????
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_bottom_row_excluded_leaves_a_wall_in_row_0_unknown(tmp_path: Path):
    reference, variant = outcomes("bottom_row_excluded", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ?_??????
        ?_??????
        ?#??????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ?_??????
        ?_??????
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_last_column_excluded_leaves_a_wall_in_the_last_column_unknown(tmp_path: Path):
    reference, variant = outcomes("last_column_excluded", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ????????
        ????___#
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ????????
        ????___?
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_last_row_excluded_leaves_a_wall_in_the_last_row_unknown(tmp_path: Path):
    reference, variant = outcomes("last_row_excluded", tmp_path)
    assert_map(
        reference.c_map,
        """
        ?#??????
        ?_??????
        ?_??????
        ?_??????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ?_??????
        ?_??????
        ?_??????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


# --- free cells and their order ---------------------------------------------------------------------------


def test_occupied_before_free_lets_an_earlier_beam_clear_a_later_beams_wall(tmp_path: Path):
    # Beam 0 (5 m, just north of east) runs through (2, 1), where beam 1 (2 m east) ends.
    reference, variant = outcomes("occupied_before_free", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ????????
        __#__#??
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ????????
        _____#??
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_occupied_before_free_lets_a_later_beam_clear_an_earlier_beams_wall(tmp_path: Path):
    reference, variant = run("occupied_before_free", tmp_path, list(_LATER_BEAM_CROSSES.scans), SMALL)
    assert_map(reference.c_map, "????????\n????????\n__#__#??\n????????")
    assert_map(variant.c_map, "????????\n????????\n_____#??\n????????")


def test_free_overwrites_walls_lets_a_later_beam_clear_an_earlier_beams_wall(tmp_path: Path):
    # Beam 0 (2 m east) ends at (2, 1); beam 1 (5 m, just north of east) then runs through it.
    reference, variant = outcomes("free_overwrites_walls", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ????????
        __#__#??
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ????????
        _____#??
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_free_overwrites_walls_keeps_a_later_beams_wall_an_earlier_beam_crossed(tmp_path: Path):
    # Beam by beam, the later beam's end cell is written last: only earlier walls are cleared.
    reference, variant = run("free_overwrites_walls", tmp_path, list(_EARLIER_BEAM_CROSSES.scans), SMALL)
    assert_map(variant.c_map, "????????\n????????\n__#__#??\n????????")
    assert_same(variant, reference, "c_map", "updates", "inflated")


def test_robot_cell_rounded_leaves_the_robots_own_cell_unknown(tmp_path: Path):
    # The robot at x = 0.7 is in cell 0; rounded, its raytrace starts in cell 1. The wall is the same.
    reference, variant = outcomes("robot_cell_rounded", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ????????
        ___#????
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ????????
        ?__#????
        ????????
        """,
    )
    assert_array_equal(variant.walls, reference.walls)
    assert reference.updates == (Update(0, 1, 4, 1, (F, F, F, W)),)
    assert variant.updates == (Update(1, 1, 3, 1, (F, F, W)),)


def test_robot_cell_rounded_keeps_a_wall_the_reference_clears_on_a_revisit(tmp_path: Path):
    # Scan 1 walls cell (0, 1); scan 2, from inside that cell, clears it in the reference only.
    reference, variant = outcomes("robot_cell_rounded", tmp_path, 1)
    assert_map(
        reference.c_map,
        """
        ????????
        ????????
        ___#????
        ????????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ????????
        #__#????
        ????????
        """,
    )
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_raytrace_without_tie_cell_leaves_the_tie_cells_unknown(tmp_path: Path):
    # The diagonal from (0, 0) to (2, 2) passes exactly through cell corners; the course's walk then
    # also records the cell beside in x: (1, 0) and (2, 1).
    reference, variant = outcomes("raytrace_without_tie_cell", tmp_path)
    assert_map(
        reference.c_map,
        """
        ????????
        ?_#?????
        ___?????
        __??????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ?_#?????
        __??????
        _???????
        """,
    )
    assert_array_equal(variant.walls, reference.walls)
    assert_own_updates_and_inflation(variant, SMALL.radius)


def test_raytrace_without_tie_cell_keeps_a_wall_in_a_tie_cell_on_a_revisit(tmp_path: Path):
    # Scan 1 walls the tie cell (1, 0); scan 2's diagonal clears it in the reference only.
    reference, variant = outcomes("raytrace_without_tie_cell", tmp_path, 1)
    assert_map(
        reference.c_map,
        """
        ????????
        ?_#?????
        ___?????
        ____????
        """,
    )
    assert_map(
        variant.c_map,
        """
        ????????
        ?_#?????
        __??????
        _#__????
        """,
    )


# --- the update: never the map ----------------------------------------------------------------------------


def assert_only_the_updates_differ(reference: Outcome, variant: Outcome) -> None:
    assert_same(variant, reference, "c_map", "inflated")
    assert variant.updates != reference.updates


UPDATE_MAP = """
    ??#?????
    ??_?????
    ??___#??
    ????????
"""
UPDATE_REFERENCE = Update(2, 1, 4, 3, (F, F, F, W, F, U, U, U, W, U, U, U))


def test_update_proofs_share_the_reference_rectangle():
    reference = run_file(REFERENCE, list(_UPDATE.scans), _UPDATE.params)
    assert_map(reference.c_map, UPDATE_MAP)
    assert reference.updates == (UPDATE_REFERENCE,)


def test_rectangle_from_end_cells_leaves_out_the_free_cells(tmp_path: Path):
    reference, variant = outcomes("rectangle_from_end_cells", tmp_path)
    assert_only_the_updates_differ(reference, variant)
    assert reference.updates == (Update(0, 1, 4, 1, (F, F, F, W)),)
    assert variant.updates == (Update(3, 1, 1, 1, (W,)),)


def test_rectangle_one_short_is_one_cell_narrower_and_lower(tmp_path: Path):
    reference, variant = outcomes("rectangle_one_short", tmp_path)
    assert_only_the_updates_differ(reference, variant)
    assert_map(variant.c_map, UPDATE_MAP)
    assert variant.updates == (Update(2, 1, 3, 2, (F, F, F, F, U, U)),)


def test_rectangle_one_short_sends_nothing_for_a_single_row(tmp_path: Path):
    reference, variant = run("rectangle_one_short", tmp_path, list(_INFLATION.scans), SMALL)
    assert_only_the_updates_differ(reference, variant)
    assert variant.updates == (Update(0, 1, 3, 0, ()),)


def test_rectangle_from_map_origin_starts_at_cell_0_0(tmp_path: Path):
    reference, variant = outcomes("rectangle_from_map_origin", tmp_path)
    assert_only_the_updates_differ(reference, variant)
    rows = (U, U, U, U, U, U), (U, U, F, F, F, W), (U, U, F, U, U, U), (U, U, W, U, U, U)
    assert variant.updates == (Update(0, 0, 6, 4, sum(rows, ())),)


def test_rectangle_transposed_swaps_the_corner_and_the_size(tmp_path: Path):
    reference, variant = outcomes("rectangle_transposed", tmp_path)
    assert_only_the_updates_differ(reference, variant)
    assert variant.updates == (Update(1, 2, 3, 4, UPDATE_REFERENCE.data),)


def test_rectangle_whole_map_sends_every_cell(tmp_path: Path):
    reference, variant = outcomes("rectangle_whole_map", tmp_path)
    assert_only_the_updates_differ(reference, variant)
    (update,) = variant.updates
    assert update[:4] == (0, 0, 8, 4)
    assert_map(np.array(update.data, dtype=np.int8).reshape(4, 8), UPDATE_MAP)


def test_data_in_column_order_sends_the_rectangle_column_by_column(tmp_path: Path):
    reference, variant = outcomes("data_in_column_order", tmp_path)
    assert_only_the_updates_differ(reference, variant)
    columns = (F, F, W), (F, U, U), (F, U, U), (W, U, U)  # x = 2 to 5, each from y = 1 up
    assert variant.updates == (Update(2, 1, 4, 3, sum(columns, ())),)


# --- inflation: only the inflated map ---------------------------------------------------------------------


INFLATION_REFERENCE = """
    ????????
    ???+????
    __+#+???
    ???+????
"""


def inflated_only(name: str, folder: Path) -> Outcome:
    """The variant's outcome on the inflation proof, after checking it differs from the reference's there only."""
    reference, variant = outcomes(name, folder)
    assert_map(reference.inflated, INFLATION_REFERENCE)
    assert_same(variant, reference, "c_map", "updates")
    return variant


def test_square_inflation_adds_the_disc_s_corners(tmp_path: Path):
    variant = inflated_only("square_inflation", tmp_path)
    assert_map(
        variant.inflated,
        """
        ????????
        ??+++???
        __+#+???
        ??+++???
        """,
    )


def test_inflation_radius_exclusive_marks_nothing_at_radius_1(tmp_path: Path):
    # dx*dx + dy*dy < 1 holds for the wall itself only.
    variant = inflated_only("inflation_radius_exclusive", tmp_path)
    assert_map(
        variant.inflated,
        """
        ????????
        ????????
        ___#????
        ????????
        """,
    )


def test_inflation_half_open_misses_the_cells_right_of_and_above_a_wall(tmp_path: Path):
    variant = inflated_only("inflation_half_open", tmp_path)
    assert_map(
        variant.inflated,
        """
        ????????
        ????????
        __+#????
        ???+????
        """,
    )


def test_inflation_from_c_space_inflates_to_twice_the_radius(tmp_path: Path):
    # Radius 1 twice over is the disc of radius 2 (cut at the map's bottom edge).
    variant = inflated_only("inflation_from_c_space", tmp_path)
    assert_map(
        variant.inflated,
        """
        ???+????
        ??+++???
        _++#++??
        ??+++???
        """,
    )


def test_inflation_overwrites_walls_turns_the_wall_into_c_space(tmp_path: Path):
    variant = inflated_only("inflation_overwrites_walls", tmp_path)
    assert_map(
        variant.inflated,
        """
        ????????
        ???+????
        __+++???
        ???+????
        """,
    )


def test_inflation_of_free_cells_only_leaves_unknown_cells_near_a_wall(tmp_path: Path):
    variant = inflated_only("inflation_of_free_cells_only", tmp_path)
    assert_map(
        variant.inflated,
        """
        ????????
        ????????
        __+#????
        ????????
        """,
    )


def test_inflation_wraps_at_the_edges_inflates_the_far_column(tmp_path: Path):
    # The wall in column 0: its neighbour at dx = -1 wraps to column 7.
    reference, variant = outcomes("inflation_wraps_at_the_edges", tmp_path)
    assert_same(variant, reference, "c_map", "updates")
    assert_map(
        reference.inflated,
        """
        ????????
        +???????
        #+__????
        +???????
        """,
    )
    assert_map(
        variant.inflated,
        """
        ????????
        +???????
        #+__???+
        +???????
        """,
    )

"""The course API given to students: raytrace, add_to_map, is_in_bounds, get_yaw.

The expected traversals are worked out by hand from the course's algorithm
(start included, end excluded, the extra cell on every tie).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import REFERENCE, STUB
from mapping_assignment.grid_map import GridMap
from mapping_assignment.local.geometry_msgs import Quaternion
from mapping_assignment.submission import load_submission, make_mapping

TRAVERSALS = {
    "east": ((0, 0), (3, 0), [(0, 0), (1, 0), (2, 0)]),
    "west_reversed": ((3, 0), (0, 0), [(3, 0), (2, 0), (1, 0)]),
    "north": ((0, 0), (0, 3), [(0, 0), (0, 1), (0, 2)]),
    "south_reversed": ((0, 3), (0, 0), [(0, 3), (0, 2), (0, 1)]),
    "diagonal_ties": ((0, 0), (2, 2), [(0, 0), (1, 0), (0, 1), (1, 1), (2, 1), (1, 2)]),
    "diagonal_ties_reversed": ((0, 0), (-1, -1), [(0, 0), (-1, 0), (0, -1)]),
    "shallow_first_octant": ((0, 0), (3, 1), [(0, 0), (1, 0), (2, 0), (1, 1), (2, 1)]),
    "steep_second_octant": ((0, 0), (1, 3), [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2)]),
    "third_octant": ((0, 0), (-1, 2), [(0, 0), (0, 1), (-1, 1)]),
    "fifth_octant": ((0, 0), (-2, -1), [(0, 0), (-1, 0), (-1, -1)]),
    "seventh_octant": ((0, 0), (1, -2), [(0, 0), (0, -1), (1, -1)]),
    "eighth_octant": ((0, 0), (2, -1), [(0, 0), (1, 0), (1, -1)]),
    "zero_length": ((2, 2), (2, 2), []),
    "offset_start": ((5, 7), (7, 7), [(5, 7), (6, 7)]),
}


@pytest.fixture(params=["stub", "reference"])
def mapping(request):
    path = STUB if request.param == "stub" else REFERENCE
    return make_mapping(load_submission(path), radius=5)


@pytest.mark.parametrize("name", sorted(TRAVERSALS))
def test_raytrace_matches_hand_built_cells(mapping, name):
    start, end, expected = TRAVERSALS[name]
    assert mapping.raytrace(start, end) == expected


def test_raytrace_stub_equals_reference_on_random_segments():
    stub = make_mapping(load_submission(STUB), radius=5)
    reference = make_mapping(load_submission(REFERENCE), radius=5)
    rng = np.random.default_rng(7)
    for start_x, start_y, end_x, end_y in rng.integers(-20, 20, size=(300, 4)).tolist():
        assert stub.raytrace((start_x, start_y), (end_x, end_y)) == reference.raytrace(
            (start_x, start_y), (end_x, end_y)
        )


def test_raytrace_length_is_dx_plus_dy_plus_ties():
    stub = make_mapping(load_submission(STUB), radius=5)
    cells = stub.raytrace((0, 0), (4, 4))
    assert len(cells) == 8 + 4  # every diagonal step is a tie


def test_add_to_map_rejects_values_that_are_not_the_four(mapping):
    grid = GridMap("odom", 0.025, 3, 3)
    with pytest.raises(Exception, match="not an allowed value"):
        mapping.add_to_map(grid, 1, 1, 254)
    assert grid[1, 1] == -1


def test_add_to_map_skips_cells_outside_the_map(mapping):
    grid = GridMap("odom", 0.025, 3, 3)
    assert mapping.add_to_map(grid, 2, 2, mapping.occupied_space) is True
    assert mapping.add_to_map(grid, 3, 0, mapping.occupied_space) is False
    assert mapping.add_to_map(grid, -1, 0, mapping.free_space) is False
    assert grid.cells().tolist() == [[-1, -1, -1], [-1, -1, -1], [-1, -1, -2]]


def test_is_in_bounds_edges(mapping):
    grid = GridMap("odom", 0.025, 3, 2)
    inside = [(x, y) for x in range(-1, 5) for y in range(-1, 4) if mapping.is_in_bounds(grid, x, y)]
    assert inside == [(x, y) for x in range(3) for y in range(2)]


def test_cell_values_are_int8_course_values(mapping):
    values = (mapping.unknown_space, mapping.free_space, mapping.c_space, mapping.occupied_space)
    assert [type(v) for v in values] == [np.int8] * 4
    assert [int(v) for v in values] == [-1, 0, -128, -2]
    assert mapping.radius == 5


@pytest.mark.parametrize("yaw", [0.0, 0.5, -2.0, math.pi - 0.01])
def test_get_yaw_inverts_a_z_rotation(mapping, yaw):
    assert mapping.get_yaw(Quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))) == pytest.approx(yaw)


def test_add_to_map_names_the_allowed_values(mapping):
    grid = GridMap("odom", 0.025, 3, 3)
    with pytest.raises(Exception) as raised:
        mapping.add_to_map(grid, 1, 1, 7)
    names = "self.unknown_space, self.free_space, self.c_space, self.occupied_space"
    assert f"Allowed values are: {names}." in str(raised.value) and "dict_keys" not in str(raised.value)

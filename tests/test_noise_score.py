"""Scoring a map of a noisy run against the truth: precision and recall within one cell, and the points."""

from __future__ import annotations

import re

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from mapkit.grader import config
from mapkit.grader.levels.noise_score import NoiseBandError, near_cells, noise_points, score_noisy_map

UNKNOWN, FREE, OCCUPIED, C_SPACE = -1, 0, -2, -128


def grid(text: str) -> np.ndarray:
    """A map from rows of ``?`` unknown, ``_`` free, ``#`` occupied, ``+`` C-space; top row the highest y."""
    values = {"?": UNKNOWN, "_": FREE, "#": OCCUPIED, "+": C_SPACE}
    rows = [[values[char] for char in line.strip()] for line in text.strip().splitlines()]
    return np.array(rows[::-1], dtype=np.int8)


def no_movers(cells: np.ndarray) -> np.ndarray:
    return np.zeros(cells.shape, dtype=bool)


TRUTH = grid(
    """
    ?????
    ?___?
    ?_#_?
    ?___?
    ?????
    """
)


def score(predicted, truth=TRUTH, dynamic=None):
    return score_noisy_map(predicted, truth, no_movers(truth) if dynamic is None else dynamic)


def test_score_the_truth_itself_is_perfect():
    result = score(TRUTH)
    assert (result.precision, result.recall, result.f1, result.free_mapped_free) == (1.0, 1.0, 1.0, 1.0)
    assert (result.predicted_occupied, result.true_occupied) == (1, 1)


@pytest.mark.parametrize("offset", [(0, 1), (1, 0), (-1, 0), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)])
def test_score_off_by_one_neighbours_count_as_right(offset):
    predicted = np.full(TRUTH.shape, UNKNOWN, dtype=np.int8)
    predicted[2 + offset[1], 2 + offset[0]] = OCCUPIED
    result = score(predicted)
    assert (result.precision, result.recall, result.f1) == (1.0, 1.0, 1.0)


@pytest.mark.parametrize("offset", [(2, 0), (0, -2), (2, 2), (-2, 1)])
def test_score_two_cells_away_is_wrong_and_misses(offset):
    predicted = np.full(TRUTH.shape, UNKNOWN, dtype=np.int8)
    predicted[2 + offset[1], 2 + offset[0]] = OCCUPIED
    result = score(predicted)
    assert (result.precision, result.recall, result.f1) == (0.0, 0.0, 0.0)


def test_score_empty_map_claims_nothing_and_finds_nothing():
    result = score(grid("?????\n?___?\n?___?\n?___?\n?????"))
    assert (result.precision, result.recall, result.f1, result.free_mapped_free) == (1.0, 0.0, 0.0, 1.0)


def test_score_all_unknown_against_an_all_unknown_truth_is_perfect():
    nothing = np.full((3, 4), UNKNOWN, dtype=np.int8)
    result = score(nothing, nothing)
    assert (result.precision, result.recall, result.f1, result.free_mapped_free) == (1.0, 1.0, 1.0, 1.0)


def test_score_walls_where_the_truth_has_none_are_all_wrong():
    empty_truth = np.full((3, 4), FREE, dtype=np.int8)
    predicted = empty_truth.copy()
    predicted[1, 1] = OCCUPIED
    result = score(predicted, empty_truth)
    assert (result.precision, result.recall, result.f1) == (0.0, 1.0, 0.0)
    assert result.free_mapped_free == pytest.approx(11 / 12)


def test_score_counts_precision_and_recall_cell_by_cell():
    truth = grid(
        """
        ######
        ______
        ______
        """
    )
    predicted = grid(
        """
        ##?+##
        ___#__
        _?_#__
        """
    )
    result = score(predicted, truth)
    # Predicted walls: 4 on the top row and one just below it are right, the one two rows down is not.
    assert result.precision == pytest.approx(5 / 6)
    # Every true wall cell has a predicted one within a cell, even the two above the gap.
    assert result.recall == 1.0
    assert result.f1 == pytest.approx(2 * (5 / 6) / (5 / 6 + 1))
    # C-space is no wall and not free: of the 12 true free cells, 9 are mapped free.
    assert result.free_mapped_free == pytest.approx(9 / 12)


def test_score_near_cells_do_not_wrap_round_the_map_edge():
    cells = np.zeros((3, 5), dtype=bool)
    cells[0, 0] = True
    assert_array_equal(near_cells(cells).astype(int), [[1, 1, 0, 0, 0], [1, 1, 0, 0, 0], [0, 0, 0, 0, 0]])
    assert_array_equal(near_cells(cells, reach=0), cells)


def test_score_trail_counts_a_movers_cells_left_occupied_away_from_walls():
    truth = grid("______\n______\n_____#")
    dynamic = np.zeros(truth.shape, dtype=bool)
    dynamic[1, :] = True  # the middle row
    predicted = truth.copy()
    predicted[1, 0] = OCCUPIED  # left behind by the mover
    predicted[1, 5] = OCCUPIED  # beside the wall: the wall is there, not counted as trail
    result = score(predicted, truth, dynamic)
    assert (result.trail_cells, result.trail_left_occupied) == (4, 1)


def test_score_maps_of_different_shapes_are_refused():
    with pytest.raises(ValueError, match="must be 2-D arrays of one shape"):
        score_noisy_map(TRUTH[:4], TRUTH, no_movers(TRUTH))


def test_points_full_at_the_counting_reference_less_the_margin_and_above():
    full_at = 0.9 - config.NOISE_FULL_POINTS_MARGIN
    assert noise_points(full_at, 0.6, 0.9) == config.NOISE_POINTS_PER_CASE == 10
    assert noise_points(0.95, 0.6, 0.9) == 10
    assert noise_points(full_at - 1e-9, 0.6, 0.9) < 10


def test_points_zero_at_and_below_the_naive_f1():
    assert noise_points(0.6, 0.6, 0.9) == 0.0
    assert noise_points(0.1, 0.6, 0.9) == 0.0
    assert noise_points(0.6 + 1e-9, 0.6, 0.9) > 0


def test_points_are_linear_in_between():
    full_at = 0.9 - config.NOISE_FULL_POINTS_MARGIN
    for share in (0.25, 0.5, 0.75):
        assert noise_points(0.6 + share * (full_at - 0.6), 0.6, 0.9) == pytest.approx(10 * share)


def test_points_of_a_case_without_a_band_are_refused():
    with pytest.raises(NoiseBandError, match=re.escape("naive F1 0.8900 is not below the full-points F1 0.8800")):
        noise_points(0.95, 0.89, 0.90)

"""How close a map of a noisy run is to the truth, and the points that earns (the rules: ``mapkit.grader.config``).

Maps are int8 ``[y, x]`` arrays of the course's cell values. Only cells
that are occupied or free count; unknown and C-space cells are neither.
Where a share has nothing to count (no predicted occupied cell, no true
occupied cell, no true free cell) it is 1: a map that claims nothing has
made no false claim, so an empty map has precision 1, recall 0 and F1 0,
and an empty map of an empty truth has F1 1.

>>> from mapkit.core.cells import UNKNOWN
>>> truth = np.full((3, 5), UNKNOWN, np.int8); truth[1, 1] = OCCUPIED
>>> guess = truth.copy(); guess[1, 1] = UNKNOWN; guess[1, 2] = OCCUPIED; guess[1, 4] = OCCUPIED
>>> score = score_noisy_map(guess, truth, np.zeros((3, 5), bool))
>>> score.precision, score.recall, round(score.f1, 3)
(0.5, 1.0, 0.667)
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mapkit.core.cells import FREE, OCCUPIED
from mapkit.grader import config
from mapkit.grader.levels.errors import LevelError

__all__ = [
    "NoiseBandError",
    "NoiseScore",
    "near_cells",
    "noise_points",
    "score_noisy_map",
]


class NoiseBandError(LevelError):
    """The points of a case cannot be given: its naive F1 is not below its full-points F1."""


class NoiseScore(NamedTuple):
    precision: float  # predicted occupied cells near a true occupied cell / predicted occupied cells
    recall: float  # true occupied cells near a predicted occupied cell / true occupied cells
    f1: float
    free_mapped_free: float  # true free cells mapped free / true free cells
    trail_cells: int  # cells a mover passed through, not near a true occupied cell
    trail_left_occupied: int  # of those, the ones the map leaves occupied
    predicted_occupied: int
    true_occupied: int


def near_cells(cells: np.ndarray, reach: int = config.NOISE_NEAR_CELLS) -> np.ndarray:
    """The cells (bool ``[y, x]``) within ``reach`` cells in x and in y of a True cell of ``cells``.

    >>> near_cells(np.array([[0, 0, 0, 0], [0, 0, 0, 1]], bool)).astype(int).tolist()
    [[0, 0, 1, 1], [0, 0, 1, 1]]
    """
    cells = np.asarray(cells, dtype=bool)
    height, width = cells.shape
    padded = np.pad(cells, reach)
    near = np.zeros_like(cells)
    for dy in range(2 * reach + 1):
        for dx in range(2 * reach + 1):
            near |= padded[dy : dy + height, dx : dx + width]
    return near


def _share(part: int, whole: int) -> float:
    return part / whole if whole else 1.0


def score_noisy_map(predicted: np.ndarray, truth: np.ndarray, dynamic: np.ndarray) -> NoiseScore:
    """Compare a final map with the truth; ``dynamic`` (bool ``[y, x]``) marks the cells a mover passed through.

    Raises ``ValueError`` when the three are not of one shape.
    """
    predicted, truth, dynamic = np.asarray(predicted), np.asarray(truth), np.asarray(dynamic, dtype=bool)
    if not predicted.shape == truth.shape == dynamic.shape or predicted.ndim != 2:
        raise ValueError(
            f"the map {predicted.shape}, the truth {truth.shape} and the mover cells {dynamic.shape} "
            "must be 2-D arrays of one shape"
        )
    guessed = predicted == OCCUPIED
    actual = truth == OCCUPIED
    near_actual = near_cells(actual)
    right = int(np.count_nonzero(guessed & near_actual))
    found = int(np.count_nonzero(actual & near_cells(guessed)))
    predicted_count, true_count = int(np.count_nonzero(guessed)), int(np.count_nonzero(actual))
    precision, recall = _share(right, predicted_count), _share(found, true_count)
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    true_free = truth == FREE
    free_share = _share(int(np.count_nonzero(true_free & (predicted == FREE))), int(np.count_nonzero(true_free)))
    # A mover's cells beside a wall may rightly be occupied: the wall is there.
    trail = dynamic & ~near_actual
    return NoiseScore(
        precision,
        recall,
        f1,
        free_share,
        int(np.count_nonzero(trail)),
        int(np.count_nonzero(trail & guessed)),
        predicted_count,
        true_count,
    )


def noise_points(f1: float, naive_f1: float, counting_f1: float) -> float:
    """The points of a map with ``f1`` on a case whose naive and counting references reach the other two.

    >>> noise_points(0.90, 0.60, 0.92), noise_points(0.60, 0.60, 0.92), noise_points(0.75, 0.60, 0.92)
    (10.0, 0.0, 5.0)
    """
    most = config.NOISE_POINTS_PER_CASE
    full_at = counting_f1 - config.NOISE_FULL_POINTS_MARGIN
    if full_at <= naive_f1:
        raise NoiseBandError(
            f"naive F1 {naive_f1:.4f} is not below the full-points F1 {full_at:.4f} "
            f"(counting F1 {counting_f1:.4f} - {config.NOISE_FULL_POINTS_MARGIN}): the case cannot grade noise"
        )
    if f1 >= full_at:
        return float(most)
    if f1 <= naive_f1:
        return 0.0
    return most * (f1 - naive_f1) / (full_at - naive_f1)

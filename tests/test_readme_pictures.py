"""docs/students.md's picture of the noise level is what ``scripts.readme_pictures`` makes of the committed case."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_array_equal
from PIL import Image

from mapkit.core.case import load_case
from mapkit.core.cells import OCCUPIED
from mapkit.core.render import read_map_png
from mapkit.reference.counting import build_counting_map
from scripts.readme_pictures import CASE, PICTURE, noise_picture


def test_the_committed_picture_equals_a_regeneration() -> None:
    with Image.open(PICTURE) as committed:
        assert_array_equal(np.asarray(committed.convert("RGB")), noise_picture())


def false_walls(cells: np.ndarray, truth: np.ndarray) -> int:
    """Occupied cells with no true wall within one cell."""
    wall = np.pad(truth == OCCUPIED, 1)
    near = np.zeros(truth.shape, dtype=bool)
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            near |= wall[dy : dy + truth.shape[0], dx : dx + truth.shape[1]]
    return int(((cells == OCCUPIED) & ~near).sum())


def test_the_pictured_counting_map_holds_fewer_false_walls_than_the_naive_one() -> None:
    case = load_case(CASE)
    truth = read_map_png(CASE / "expected" / "truth_map.png")
    naive = read_map_png(CASE / "expected" / "c_map.png")
    assert false_walls(build_counting_map(case.records, case.params), truth) < false_walls(naive, truth) // 2

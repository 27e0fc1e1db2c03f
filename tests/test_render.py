"""Map pictures: the course's colours and orientation."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from mapkit.core.cells import OTHER_COLOUR
from mapkit.core.render import (
    MAX_PICTURE_CELLS,
    cells_to_rgb,
    read_map_png,
    rgb_to_cells,
    write_map_png,
)


def test_row_zero_of_the_picture_is_the_top_of_the_map():
    cells = np.full((3, 2), -1, dtype=np.int8)
    cells[2, 0] = -2  # y = 2 is the top row
    image = cells_to_rgb(cells)
    assert image.shape == (3, 2, 3)
    assert image[0, 0].tolist() == [255, 255, 0]
    assert image[2, 0].tolist() == [128, 128, 128]


def test_values_outside_the_four_are_blue():
    image = cells_to_rgb(np.array([[5, 100, -3]], dtype=np.int8))
    assert image.reshape(-1, 3).tolist() == [list(OTHER_COLOUR)] * 3


def test_png_round_trip(tmp_path):
    cells = np.array([[-1, 0, -2], [-128, 0, -1]], dtype=np.int8)
    write_map_png(tmp_path / "map.png", cells)
    np.testing.assert_array_equal(read_map_png(tmp_path / "map.png"), cells)
    assert [p.name for p in tmp_path.iterdir()] == ["map.png"]


def test_reading_a_picture_with_a_foreign_colour_names_the_pixel(tmp_path):
    image = np.full((2, 2, 3), 255, dtype=np.uint8)
    image[1, 0] = (10, 20, 30)
    Image.fromarray(image).save(tmp_path / "odd.png")
    with pytest.raises(ValueError, match=r"odd\.png: pixel \(row 1, column 0\) has colour \(10, 20, 30\)"):
        read_map_png(tmp_path / "odd.png")


def test_rgb_to_cells_rejects_a_grey_scale_array():
    with pytest.raises(ValueError, match="expected an RGB picture"):
        rgb_to_cells(np.zeros((2, 2), dtype=np.uint8))


def test_map_of_0_by_10_to_the_15_cells_is_refused_before_a_pixel_is_allocated(tmp_path):
    cells = np.empty((0, 10**15), dtype=np.int8)  # no byte, but no picture either
    with pytest.raises(ValueError, match="cannot draw a map of 1000000000000000x0 cells"):
        cells_to_rgb(cells)
    with pytest.raises(ValueError, match="cannot draw"):
        write_map_png(tmp_path / "map.png", cells)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("shape", [(5, 0), (0, 5), (1, MAX_PICTURE_CELLS + 1), (MAX_PICTURE_CELLS // 2 + 1, 2)])
def test_map_with_an_empty_or_too_long_side_is_refused(shape):
    cells = np.broadcast_to(np.int8(0), shape)  # a view of one byte, whatever the shape
    with pytest.raises(ValueError, match=f"cannot draw a map of {shape[1]}x{shape[0]} cells"):
        cells_to_rgb(cells)


def test_an_array_that_is_not_two_dimensional_is_refused():
    with pytest.raises(ValueError, match="a map has two dimensions"):
        cells_to_rgb(np.zeros((2, 2, 2), dtype=np.int8))

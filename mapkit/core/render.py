"""Draw a map as a PNG in the course's colours, and read such a PNG back.

Image row 0 is the top of the map (cell row ``height - 1``), so the picture
looks like the world seen from above with y pointing up. A map is drawn
only when it is two-dimensional with 1 to ``MAX_PICTURE_CELLS`` cells;
anything else raises ``ValueError`` before a pixel is allocated. A picture
for people (the grader's feedback) draws each cell as a square of
``picture_scale`` pixels; one to be read back (the expected maps) draws a
pixel per cell.

>>> import numpy as np
>>> cells = np.array([[-1, 0], [-2, -128]], dtype=np.int8)  # [y, x]
>>> image = cells_to_rgb(cells)
>>> image[0].tolist()  # top row: occupied (yellow), C-space (red)
[[255, 255, 0], [255, 0, 0]]
>>> np.array_equal(rgb_to_cells(image), cells)
True
>>> scale_up(image, 2).shape, picture_scale((300, 300)), picture_scale((60, 40))
((4, 4, 3), 3, 23)
>>> cells_to_rgb(np.empty((0, 10**15), dtype=np.int8))
Traceback (most recent call last):
...
ValueError: cannot draw a map of 1000000000000000x0 cells: a picture holds 1 to 67108864 cells
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import numpy as np
from PIL import Image

from mapkit.core.atomic_write import write_bytes_atomically
from mapkit.core.cells import CELL_COLOURS, OTHER_COLOUR

__all__ = [
    "MAX_PICTURE_CELLS",
    "MIN_CELL_PIXELS",
    "MIN_PICTURE_WIDTH",
    "cells_to_rgb",
    "check_drawable",
    "picture_scale",
    "read_map_png",
    "rgb_to_cells",
    "scale_up",
    "write_map_png",
    "write_rgb_png",
]

# Below Pillow's decompression-bomb limit (about 89 million pixels), so every picture written here reads back.
MAX_PICTURE_CELLS = 1 << 26
# A picture for people: every cell at least this many pixels wide, and the picture at least this wide.
MIN_CELL_PIXELS = 3
MIN_PICTURE_WIDTH = 900


def check_drawable(shape: tuple[int, ...]) -> None:
    """Raise ``ValueError`` unless a map of ``shape`` (height, width) can be drawn.

    Each side is checked on its own, since a side of 0 makes any product pass.
    """
    if len(shape) != 2:
        raise ValueError(f"cannot draw an array of shape {shape}: a map has two dimensions")
    height, width = (int(side) for side in shape)
    if not (0 < height <= MAX_PICTURE_CELLS and 0 < width <= MAX_PICTURE_CELLS and height * width <= MAX_PICTURE_CELLS):
        raise ValueError(f"cannot draw a map of {width}x{height} cells: a picture holds 1 to {MAX_PICTURE_CELLS} cells")


def cells_to_rgb(cells: np.ndarray) -> np.ndarray:
    """An (height, width, 3) ``uint8`` picture of ``cells`` (indexed ``[y, x]``); see ``check_drawable``."""
    check_drawable(np.shape(cells))
    cells = np.asarray(cells, dtype=np.int8)
    palette = np.empty((256, 3), dtype=np.uint8)
    palette[:] = OTHER_COLOUR
    for value, colour in CELL_COLOURS.items():
        palette[value % 256] = colour
    return palette[np.flipud(cells).view(np.uint8)]


def rgb_to_cells(image: np.ndarray) -> np.ndarray:
    """The cells drawn in a course-coloured picture; raises on any other colour."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] < 3:
        raise ValueError(f"expected an RGB picture, got an array of shape {image.shape}")
    rgb = image[:, :, :3].astype(np.int32)
    packed = (rgb[:, :, 0] << 16) | (rgb[:, :, 1] << 8) | rgb[:, :, 2]
    cells = np.zeros(packed.shape, dtype=np.int8)
    known = np.zeros(packed.shape, dtype=bool)
    for value, (red, green, blue) in CELL_COLOURS.items():
        here = packed == (red << 16) | (green << 8) | blue
        cells[here] = value
        known |= here
    if not known.all():
        row, column = np.argwhere(~known)[0]
        colour = tuple(rgb[row, column].tolist())
        raise ValueError(f"pixel (row {row}, column {column}) has colour {colour}, not a map colour")
    return np.flipud(cells)


def picture_scale(shape: tuple[int, int], width: int = MIN_PICTURE_WIDTH) -> int:
    """Pixels per cell of a picture for people of a map of ``shape`` (height, width).

    At least ``MIN_CELL_PIXELS``, or enough for ``width`` pixels, but never so
    many that the picture holds more than ``MAX_PICTURE_CELLS`` pixels.
    """
    check_drawable(shape)
    height, cells_wide = (int(side) for side in shape)
    wanted = max(MIN_CELL_PIXELS, math.ceil(width / cells_wide))
    fits = math.isqrt(MAX_PICTURE_CELLS // (height * cells_wide))
    return max(1, min(wanted, fits))


def scale_up(picture: np.ndarray, scale: int) -> np.ndarray:
    """``picture`` with every pixel a ``scale`` x ``scale`` square."""
    return np.repeat(np.repeat(picture, scale, axis=0), scale, axis=1) if scale > 1 else picture


def write_rgb_png(path: str | os.PathLike[str], picture: np.ndarray) -> None:
    """Write an (height, width, 3) ``uint8`` picture to ``path`` atomically."""
    buffer = io.BytesIO()
    Image.fromarray(picture).save(buffer, format="PNG")
    write_bytes_atomically(path, buffer.getvalue())


def write_map_png(path: str | os.PathLike[str], cells: np.ndarray, scale: int = 1) -> None:
    """Write the picture of ``cells`` to ``path`` atomically, ``scale`` pixels per cell."""
    write_rgb_png(path, scale_up(cells_to_rgb(cells), scale))


def read_map_png(path: str | os.PathLike[str]) -> np.ndarray:
    """The cells (indexed ``[y, x]``) drawn in a course-coloured PNG."""
    with Image.open(Path(path)) as picture:
        image = np.asarray(picture.convert("RGB"))
    try:
        return rgb_to_cells(image)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None

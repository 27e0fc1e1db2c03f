"""Pictures of where a map differs from the reference's, for a person to read.

``difference_picture`` draws the submission's map faded, and every cell
that differs from the reference's in the colour of its kind
(``mapkit.core.cells.DIFFERENCE_KINDS``: missing or extra occupied,
C-space or free). ``write_difference_pictures`` writes it scaled up
(``mapkit.core.render.picture_scale``) with a legend under the map
that counts each kind, and a zoomed crop of ``ZOOM_CELLS`` cells around one
cell (the first difference), that cell outlined and the crop's cells named
in its caption; the full picture outlines where the crop is.

>>> expected = np.full((2, 3), -1, np.int8); got = expected.copy(); got[0, 1] = -2
>>> counts = kind_counts(expected, got)
>>> [(kind.name, count) for kind, count in counts.items() if count]
[('extra occupied', 1)]
>>> difference_picture(expected, got)[1, 1].tolist()  # image row 1 is cell row 0
[0, 0, 0]
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from mapkit.core.cells import CELL_VALUES, DIFFERENCE_KINDS, UNUSUAL_DIFFERENCE, DifferenceKind, cell_name
from mapkit.core.render import cells_to_rgb, picture_scale, scale_up, write_rgb_png

__all__ = [
    "ZOOM_CELLS",
    "Window",
    "difference_picture",
    "kind_counts",
    "nearest_difference",
    "write_difference_pictures",
    "zoom_window",
]

ZOOM_CELLS = 40  # cells across the zoomed crop (fewer where the map is smaller)
_FADE = 0.4  # of the map's own colour left under the differences
_FONT_PIXELS = 15
_PADDING = 8
_SWATCH = 14
_GRID_COLOUR = (150, 150, 150)
_MIN_GRID_SCALE = 8  # pixels per cell from which the crop draws lines between cells
_TEXT_COLOUR = (0, 0, 0)


class Window(NamedTuple):
    """A rectangle of cells: the zoomed crop, inclusive bounds."""

    min_x: int
    min_y: int
    max_x: int
    max_y: int


def _kind_masks(expected: np.ndarray, got: np.ndarray) -> list[tuple[DifferenceKind, np.ndarray]]:
    """Every differing cell in exactly one mask: the first kind that applies, else the unusual one."""
    differ = expected != got
    unusual = differ & ~(np.isin(expected, CELL_VALUES) & np.isin(got, CELL_VALUES))
    left = differ & ~unusual
    masks = []
    for kind in DIFFERENCE_KINDS:
        here = left & ((expected if kind.side == "missing" else got) == kind.value)
        left &= ~here
        masks.append((kind, here))
    masks.append((UNUSUAL_DIFFERENCE, unusual | left))
    return masks


def kind_counts(expected: np.ndarray, got: np.ndarray) -> dict[DifferenceKind, int]:
    """How many cells of each kind differ, every kind listed, in the legend's order."""
    return {kind: int(np.count_nonzero(mask)) for kind, mask in _kind_masks(expected, got)}


def difference_picture(expected: np.ndarray, got: np.ndarray) -> np.ndarray:
    """RGB picture, a pixel per cell: ``got`` faded, every cell that differs from ``expected`` in its kind's colour."""
    picture = (cells_to_rgb(got).astype(np.float32) * _FADE + 255 * (1 - _FADE)).astype(np.uint8)
    for kind, mask in _kind_masks(expected, got):
        picture[np.flipud(mask)] = kind.colour
    return picture


def nearest_difference(expected: np.ndarray, got: np.ndarray, near: tuple[int, int] | None) -> tuple[int, int] | None:
    """The differing cell (x, y) nearest to ``near``, else the first in row-major order; None if none differs."""
    ys, xs = np.nonzero(expected != got)
    if not ys.size:
        return None
    if near is None:
        return int(xs[0]), int(ys[0])
    index = int(np.argmin((xs - near[0]) ** 2 + (ys - near[1]) ** 2))
    return int(xs[index]), int(ys[index])


def zoom_window(shape: tuple[int, int], focus: tuple[int, int], cells: int = ZOOM_CELLS) -> Window:
    """The ``cells`` x ``cells`` window centred on ``focus`` (x, y), moved inside a map of ``shape``.

    >>> zoom_window((300, 300), (5, 150)), zoom_window((10, 300), (5, 5))
    (Window(min_x=0, min_y=130, max_x=39, max_y=169), Window(min_x=0, min_y=0, max_x=39, max_y=9))
    """
    height, width = shape

    def side(centre: int, length: int) -> tuple[int, int]:
        span = min(cells, length)
        start = min(max(0, centre - span // 2), length - span)
        return start, start + span - 1

    min_x, max_x = side(focus[0], width)
    min_y, max_y = side(focus[1], height)
    return Window(min_x, min_y, max_x, max_y)


def _font() -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    try:
        return ImageFont.load_default(size=_FONT_PIXELS)
    except (TypeError, OSError, ImportError):  # Pillow before 10.1, or without FreeType: its small bitmap font
        return ImageFont.load_default()


def _text_height(font: ImageFont.ImageFont | ImageFont.FreeTypeFont) -> int:
    box = ImageDraw.Draw(Image.new("RGB", (1, 1))).textbbox((0, 0), "Ay(8)", font=font)
    return int(box[3] - box[1]) + 4


def _legend(width: int, title: list[str], counts: dict[DifferenceKind, int]) -> np.ndarray:
    """A white strip ``width`` pixels wide: the title lines, then a swatch and a count for every kind."""
    font = _font()
    line = max(_text_height(font), _SWATCH + 4)
    columns = 2 if width >= 600 else 1
    rows = -(-len(counts) // columns)
    notes = [
        "missing X: the reference's cell is X and yours is not; extra X: yours is X and the reference's is not;",
        "a cell that is both (expected free, got occupied) takes the first colour in this list.",
    ]
    height = _PADDING * 2 + line * (len(title) + rows + len(notes))
    strip = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(strip)
    y = _PADDING
    for text in title:
        draw.text((_PADDING, y), text, fill=_TEXT_COLOUR, font=font)
        y += line
    column_width = (width - 2 * _PADDING) // columns
    for index, (kind, count) in enumerate(counts.items()):
        x = _PADDING + (index // rows) * column_width
        row_y = y + (index % rows) * line
        draw.rectangle((x, row_y + 1, x + _SWATCH, row_y + 1 + _SWATCH), fill=kind.colour, outline=(0, 0, 0))
        draw.text((x + _SWATCH + 6, row_y), f"{kind.name}: {count} cells", fill=_TEXT_COLOUR, font=font)
    y += rows * line
    for text in notes:
        draw.text((_PADDING, y), text, fill=_TEXT_COLOUR, font=font)
        y += line
    return np.asarray(strip)


def _outline(picture: np.ndarray, box: tuple[int, int, int, int], thickness: int) -> None:
    """A black frame with a white one inside it around ``box`` (left, top, right, bottom pixels, inclusive)."""
    image = Image.fromarray(picture)
    draw = ImageDraw.Draw(image)
    left, top, right, bottom = box
    for step in range(2 * thickness):
        colour = (0, 0, 0) if step < thickness else (255, 255, 255)
        draw.rectangle((left + step, top + step, right - step, bottom - step), outline=colour)
    picture[:] = np.asarray(image)


def _pixel_box(window: Window, map_height: int, scale: int, origin: Window | None = None) -> tuple[int, int, int, int]:
    """The pixels of ``window``'s cells in a picture of a map (or of the crop ``origin``) drawn ``scale`` per cell."""
    left_cell, top_row = (origin.min_x, origin.max_y) if origin is not None else (0, map_height - 1)
    left = (window.min_x - left_cell) * scale
    top = (top_row - window.max_y) * scale
    right = (window.max_x - left_cell + 1) * scale - 1
    bottom = (top_row - window.min_y + 1) * scale - 1
    return left, top, right, bottom


def _with_grid(picture: np.ndarray, scale: int) -> np.ndarray:
    if scale < _MIN_GRID_SCALE:
        return picture
    picture = picture.copy()
    picture[::scale, :] = _GRID_COLOUR
    picture[:, ::scale] = _GRID_COLOUR
    return picture


def write_difference_pictures(
    folder: Path, name: str, expected: np.ndarray, got: np.ndarray, focus: tuple[int, int] | None
) -> list[Path]:
    """``<name>_difference.png`` and, when a cell differs, ``<name>_difference_zoom.png`` around ``focus``.

    ``focus`` is the cell (x, y) to zoom on; the differing cell nearest to it
    is taken (the first in row-major order without one). Both maps are
    ``[y, x]`` of one drawable shape.
    """
    height, width = expected.shape
    counts = kind_counts(expected, got)
    differing = sum(counts.values())
    cell = nearest_difference(expected, got, focus)
    whole = difference_picture(expected, got)
    scale = picture_scale((height, width))
    picture = scale_up(whole, scale)
    title = [f"{name}: your map, faded, with the {differing} cells that differ from the reference's in colour"]
    window = zoom_window((height, width), cell) if cell is not None else None
    if window is not None and window != Window(0, 0, width - 1, height - 1):
        _outline(picture, _pixel_box(window, height, scale), max(1, scale // 3))
        title.append(f"the black and white frame: the zoomed crop ({name}_difference_zoom.png)")
    written = [folder / f"{name}_difference.png"]
    write_rgb_png(written[0], np.concatenate([picture, _legend(picture.shape[1], title, counts)]))
    if window is None or cell is None:
        return written
    rows = slice(height - 1 - window.max_y, height - window.min_y)
    crop = whole[rows, window.min_x : window.max_x + 1]
    crop_scale = picture_scale(crop.shape[:2])
    zoomed = _with_grid(scale_up(crop, crop_scale), crop_scale)
    focus_window = Window(cell[0], cell[1], cell[0], cell[1])
    _outline(zoomed, _pixel_box(focus_window, height, crop_scale, window), max(1, crop_scale // 6))
    x, y = cell
    zoom_title = [
        f"{name}, zoomed: cells x {window.min_x}..{window.max_x}, y {window.min_y}..{window.max_y} "
        f"({crop_scale} px a cell, the top is the largest y)",
        f"outlined: cell ({x}, {y}), expected {cell_name(expected[y, x])}, got {cell_name(got[y, x])}",
    ]
    written.append(folder / f"{name}_difference_zoom.png")
    write_rgb_png(written[1], np.concatenate([zoomed, _legend(zoomed.shape[1], zoom_title, counts)]))
    return written

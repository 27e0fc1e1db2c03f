"""The noise level's picture: a submission's final map drawn against the truth, for a person to read.

The picture (``--feedback DIR``, public cases) is the submission's final
map, faded, in the course's colours, marked with the colours of
``mapkit.core.cells``:

* ``FALSE_OCCUPIED_COLOUR``: occupied cells with no true wall within a
  cell of them (noise taken for a wall, or a mover's trail left behind);
* ``MISSED_WALL_COLOUR``: true walls with no occupied cell within a cell;
* ``TRAIL_COLOUR``: the outline (just outside) of the cells a mover passed
  through, drawn under the two marks above.

>>> from mapkit.core.cells import FREE, UNKNOWN
>>> truth = np.full((5, 6), UNKNOWN, np.int8); truth[0, 0] = OCCUPIED
>>> got = np.full((5, 6), FREE, np.int8); got[4, 5] = OCCUPIED
>>> dynamic = np.zeros((5, 6), bool); dynamic[2, 2] = True
>>> marks = noise_marks(got, truth, dynamic)
>>> int(marks.false_occupied.sum()), int(marks.missed.sum()), int(marks.trail_outline.sum())
(1, 1, 8)
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import NamedTuple

import numpy as np
from PIL import Image

from mapkit.core.atomic_write import write_bytes_atomically
from mapkit.core.cells import FALSE_OCCUPIED_COLOUR, MISSED_WALL_COLOUR, OCCUPIED, TRAIL_COLOUR
from mapkit.core.render import cells_to_rgb, write_map_png
from mapkit.grader.levels.noise_score import near_cells

__all__ = [
    "NOISE_PICTURE_NAMES",
    "NoiseMarks",
    "noise_legend",
    "noise_marks",
    "noise_picture",
    "write_noise_pictures",
]

# The files of a public noisy case in --feedback DIR/<student>/<case>/: the truth, the map, the map against the truth.
NOISE_PICTURE_NAMES = ("truth_map.png", "noise_map.png", "noise_map_against_truth.png")
_FADE = 0.4  # the share of the map's own colour kept under the marks


class NoiseMarks(NamedTuple):
    """Bool ``[y, x]`` masks of what the picture marks."""

    false_occupied: np.ndarray
    missed: np.ndarray
    trail_outline: np.ndarray


def noise_marks(got: np.ndarray, truth: np.ndarray, dynamic: np.ndarray) -> NoiseMarks:
    """The cells the picture marks, by the scores' own rule of a cell's reach (``near_cells``)."""
    guessed, actual = got == OCCUPIED, truth == OCCUPIED
    dynamic = np.asarray(dynamic, dtype=bool)
    return NoiseMarks(guessed & ~near_cells(actual), actual & ~near_cells(guessed), near_cells(dynamic) & ~dynamic)


def noise_picture(got: np.ndarray, truth: np.ndarray, dynamic: np.ndarray) -> np.ndarray:
    """The RGB picture of ``got`` against ``truth`` (all ``[y, x]`` of one shape); see the module's docstring."""
    marks = noise_marks(got, truth, dynamic)
    picture = (cells_to_rgb(got).astype(np.float32) * _FADE + 255 * (1 - _FADE)).astype(np.uint8)
    for mask, colour in (
        (marks.trail_outline, TRAIL_COLOUR),
        (marks.false_occupied, FALSE_OCCUPIED_COLOUR),
        (marks.missed, MISSED_WALL_COLOUR),
    ):
        picture[np.flipud(mask)] = colour
    return picture


def noise_legend() -> str:
    """What the marks of the picture mean, in one line."""
    return (
        f"magenta {FALSE_OCCUPIED_COLOUR}: occupied with no true wall near; "
        f"blue {MISSED_WALL_COLOUR}: a wall missed; green {TRAIL_COLOUR}: around a mover's trail"
    )


def _write_picture(path: Path, picture: np.ndarray) -> None:
    buffer = io.BytesIO()
    Image.fromarray(picture).save(buffer, format="PNG")
    write_bytes_atomically(path, buffer.getvalue())


def write_noise_pictures(folder: Path, got: np.ndarray, truth: np.ndarray, dynamic: np.ndarray) -> list[Path]:
    """The truth, the map and the map against the truth (``NOISE_PICTURE_NAMES``) in ``folder``.

    A map that is not the truth's size is not drawn (its size came from the
    sandbox); the truth still is.
    """
    folder.mkdir(parents=True, exist_ok=True)
    truth_name, map_name, against_name = NOISE_PICTURE_NAMES
    write_map_png(folder / truth_name, truth)
    paths = [folder / truth_name]
    if got.shape == truth.shape:
        write_map_png(folder / map_name, got)
        _write_picture(folder / against_name, noise_picture(got, truth, dynamic))
        paths += [folder / map_name, folder / against_name]
    return paths

"""The four values a cell of the course's map holds: their numbers, names and colours; a cell and a rectangle.

A cell is named ``(x, y)`` (``Cell``), as ``grid_map[x, y]`` does, and a
rectangle of cells by its inclusive corners (``Bounds``).

The grid stores cells as ``int8``. The course's ``Mapping`` receives them as
keyword arguments (``MAPPING_ARGUMENTS``); the course wrote ``np.int8(128)``
and ``np.int8(254)`` there, which numpy 2 refuses, so they are given as the
int8 values those numbers wrap to. Every module that names, draws or checks a
cell value takes it from here, and so does the noise level's picture of a
map against the truth (``mapkit.grader.levels.noise_pictures``) for its three marks.

>>> [cell_name(value) for value in (UNKNOWN, FREE, OCCUPIED, C_SPACE, 7)]
['unknown', 'free', 'occupied', 'C-space', '7']
>>> MAPPING_ARGUMENTS["c_space"]
np.int8(-128)

A cell that differs from the reference's is drawn, in the grader's
difference pictures, in the colour of what it misses or has in excess: the
first of ``DIFFERENCE_KINDS`` that applies.

>>> [difference_kind(expected, got).name for expected, got in ((OCCUPIED, FREE), (FREE, OCCUPIED), (UNKNOWN, FREE))]
['missing occupied', 'extra occupied', 'extra free']
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np

__all__ = [
    "CELL_COLOURS",
    "CELL_NAMES",
    "CELL_VALUES",
    "C_SPACE",
    "DIFFERENCE_KINDS",
    "FALSE_OCCUPIED_COLOUR",
    "FREE",
    "MAPPING_ARGUMENTS",
    "MISSED_WALL_COLOUR",
    "OCCUPIED",
    "OTHER_COLOUR",
    "TRAIL_COLOUR",
    "UNKNOWN",
    "UNUSUAL_DIFFERENCE",
    "Bounds",
    "Cell",
    "DifferenceKind",
    "cell_name",
    "difference_kind",
]

Cell = tuple[int, int]  # x, y
Bounds = tuple[int, int, int, int]  # min_x, min_y, max_x, max_y, inclusive

UNKNOWN = -1
FREE = 0
OCCUPIED = -2
C_SPACE = -128

CELL_VALUES: tuple[int, ...] = (UNKNOWN, FREE, OCCUPIED, C_SPACE)
CELL_NAMES: dict[int, str] = {UNKNOWN: "unknown", FREE: "free", OCCUPIED: "occupied", C_SPACE: "C-space"}
# The course's rviz colours, which the expected maps' PNGs are drawn in (and read back by).
CELL_COLOURS: dict[int, tuple[int, int, int]] = {
    UNKNOWN: (128, 128, 128),
    FREE: (255, 255, 255),
    OCCUPIED: (255, 255, 0),
    C_SPACE: (255, 0, 0),
}
OTHER_COLOUR = (0, 0, 255)  # a value that is none of the four
# A map against the truth: none is a cell colour above, so each mark stands out on a faded map.
FALSE_OCCUPIED_COLOUR = (255, 0, 255)  # occupied, but no true wall within a cell of it
MISSED_WALL_COLOUR = (0, 170, 255)  # a true wall with no occupied cell within a cell of it
TRAIL_COLOUR = (0, 160, 0)  # the outline of the cells a mover passed through

MAPPING_ARGUMENTS: dict[str, np.int8] = {
    "unknown_space": np.int8(UNKNOWN),
    "free_space": np.int8(FREE),
    "c_space": np.int8(C_SPACE),
    "occupied_space": np.int8(OCCUPIED),
}


def cell_name(value: int) -> str:
    """The name of a cell value, or the number itself when it is none of the four."""
    return CELL_NAMES.get(int(value), str(int(value)))


Colour = tuple[int, int, int]


class DifferenceKind(NamedTuple):
    """How a cell differs from the reference's: the reference's value is missing, or the run's is in excess."""

    side: Literal["missing", "extra", "unusual"]
    value: int  # the cell value missing or in excess
    colour: Colour

    @property
    def name(self) -> str:
        return f"{self.side} {cell_name(self.value)}" if self.side != "unusual" else "a value none of the four"


# In the order that decides a cell that is two kinds at once (expected free, got occupied: extra occupied):
# occupied first, as walls matter most, then C-space, then free. Dark or saturated colours, none of them a
# cell's own colour, so they stand out on the faded map beneath them.
DIFFERENCE_KINDS: tuple[DifferenceKind, ...] = (
    DifferenceKind("missing", OCCUPIED, (230, 120, 0)),
    DifferenceKind("extra", OCCUPIED, (0, 0, 0)),
    DifferenceKind("missing", C_SPACE, (140, 0, 140)),
    DifferenceKind("extra", C_SPACE, (0, 150, 100)),
    DifferenceKind("missing", FREE, (0, 90, 200)),
    DifferenceKind("extra", FREE, (0, 200, 230)),
)
# A differing cell that holds (or should hold) a value none of the four: a bug, in magenta.
UNUSUAL_DIFFERENCE = DifferenceKind("unusual", UNKNOWN, (255, 0, 255))


def difference_kind(expected: int, got: int) -> DifferenceKind:
    """The kind of a cell the reference holds as ``expected`` and a run as ``got`` (they differ)."""
    expected, got = int(expected), int(got)
    if expected not in CELL_NAMES or got not in CELL_NAMES:
        return UNUSUAL_DIFFERENCE
    for kind in DIFFERENCE_KINDS:
        if (expected if kind.side == "missing" else got) == kind.value:
            return kind
    return UNUSUAL_DIFFERENCE  # expected and got are both unknown: they do not differ

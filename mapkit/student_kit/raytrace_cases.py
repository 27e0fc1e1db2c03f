"""The segments of the RAYTRACE=stub kit's raytrace check, and their expected cells, as data (staff side).

The kit's check (``mapkit/student_kit/raytrace_check.py``, shipped as
``mapping_assignment/raytrace_check.py``) holds no traversal of its own: a
working one would be the very method students write. Instead the build
writes ``mapping_assignment/raytrace_segments.json`` with
``traversal_data``: every segment and the cells the course's raytrace (the
reference solution's, which this module may load because it never ships)
returns for it.

The file is JSON: ``{"format": ..., "segments": [[start_x, start_y, end_x,
end_y, cells], ...]}``, where ``cells`` is ``null`` for an empty list and
otherwise the cells in the reference's order, written as moves: the first
cell is the start, each later one is reached from the one before by the
move of a letter (``raytrace_check.MOVES``; the check decodes them with
``raytrace_check.decode_moves``), a letter with a count in front of it
repeating that move.

>>> encode_cells((5, 5), [(5, 5), (6, 5), (7, 5), (6, 6)])
'2EG'
>>> decode_moves((5, 5), "2EG")
[(5, 5), (6, 5), (7, 5), (6, 6)]
"""

from __future__ import annotations

import itertools
import json
import random
from collections.abc import Callable, Sequence
from pathlib import Path

from mapkit.core.cells import Cell
from mapkit.student_kit.raytrace_check import MOVES, decode_moves
from mapping_assignment.submission import load_submission, make_mapping

__all__ = [
    "DATA_FILE",
    "DEFAULT_SEED",
    "DEFAULT_SEGMENTS",
    "FORMAT",
    "encode_cells",
    "segments",
    "traversal_data",
]

Segment = tuple[Cell, Cell]

DEFAULT_SEGMENTS = 3000
DEFAULT_SEED = 2410
DATA_FILE = "mapping_assignment/raytrace_segments.json"  # in the kit
FORMAT = "raytrace segments 1: [start_x, start_y, end_x, end_y, cells as moves from the start, or null for none]"
_LETTERS = {move: letter for letter, move in MOVES.items()}


class _NotMoves(ValueError):
    """Two cells in a row are not neighbours: the list cannot be written as moves."""


def encode_cells(start: Cell, cells: Sequence[Cell]) -> str | None:
    """``cells`` (which begin at ``start``) as moves; None for no cell."""
    if not cells:
        return None
    if tuple(cells[0]) != tuple(start):
        raise _NotMoves(f"the cells begin at {cells[0]}, not at the start {start}")
    letters = []
    for (x0, y0), (x1, y1) in itertools.pairwise(cells):
        letter = _LETTERS.get((x1 - x0, y1 - y0))
        if letter is None:
            raise _NotMoves(f"({x0}, {y0}) and ({x1}, {y1}) are not neighbours")
        letters.append(letter)
    return "".join(f"{count if count > 1 else ''}{letter}" for letter, count in _runs(letters))


def _runs(letters: Sequence[str]) -> list[tuple[str, int]]:
    return [(letter, len(list(group))) for letter, group in itertools.groupby(letters)]


def segments(count: int = DEFAULT_SEGMENTS, seed: int = DEFAULT_SEED) -> list[Segment]:
    """``count`` segments, the same for the same seed: systematic ones first, then random ones.

    >>> len(segments(500)), segments(500) == segments(500)
    (500, True)
    >>> ((10, 10), (10, 10)) in segments(100)
    True
    """
    found: list[Segment] = []
    # Every offset up to 3 cells: all octants, zero length, the diagonals.
    found += [((10, 10), (10 + dx, 10 + dy)) for dx in range(-3, 4) for dy in range(-3, 4)]
    generator = random.Random(seed)
    makers: tuple[Callable[[random.Random], Segment], ...] = (_tie, _axis_parallel, _short, _long, _outside_the_map)
    while len(found) < count:
        found.append(makers[len(found) % len(makers)](generator))
    return found[:count]


def _cell(generator: random.Random, low: int = 0, high: int = 299) -> Cell:
    return generator.randint(low, high), generator.randint(low, high)


def _offset(start: Cell, dx: int, dy: int) -> Segment:
    return start, (start[0] + dx, start[1] + dy)


def _signs(generator: random.Random) -> tuple[int, int]:
    return generator.choice((-1, 1)), generator.choice((-1, 1))


def _tie(generator: random.Random) -> Segment:
    """Offsets (k, k), (2k, k), (k, 2k), (3k, k)...: the line runs through cell corners on the way."""
    step, (sx, sy) = generator.randint(1, 40), _signs(generator)
    a, b = generator.choice(((1, 1), (2, 1), (1, 2), (3, 1), (1, 3), (3, 2), (2, 3)))
    return _offset(_cell(generator), sx * a * step, sy * b * step)


def _axis_parallel(generator: random.Random) -> Segment:
    length, sign = generator.randint(1, 150), generator.choice((-1, 1))
    if generator.random() < 0.5:
        return _offset(_cell(generator), sign * length, 0)
    return _offset(_cell(generator), 0, sign * length)


def _short(generator: random.Random) -> Segment:
    return _offset(_cell(generator), generator.randint(-30, 30), generator.randint(-30, 30))


def _long(generator: random.Random) -> Segment:
    """Up to 400 cells: a 3.5 m beam on a map of 1 cm cells, longer than the course's maps."""
    return _offset(_cell(generator), generator.randint(-400, 400), generator.randint(-400, 400))


def _outside_the_map(generator: random.Random) -> Segment:
    """Negative and far cells: a robot near the edge sees beams that end outside the map."""
    return _cell(generator, -200, 500), _cell(generator, -200, 500)


def traversal_data(reference: Path, count: int = DEFAULT_SEGMENTS, seed: int = DEFAULT_SEED) -> bytes:
    """The kit's ``DATA_FILE``: ``segments(count, seed)`` with the cells of the raytrace of ``reference``.

    ``reference`` is the reference solution's file; ``ValueError`` names it
    when its raytrace returns cells that cannot be written as moves.
    """
    raytrace = make_mapping(load_submission(reference), 5).raytrace
    rows = []
    for start, end in segments(count, seed):
        cells = [(int(x), int(y)) for x, y in raytrace(start, end)]
        try:
            moves = encode_cells(start, cells)
            if decode_moves(start, moves) != cells:
                raise _NotMoves(f"the moves {moves!r} do not give back its cells")
        except _NotMoves as error:
            raise ValueError(f"{reference}: raytrace({start}, {end}): {error}") from None
        rows.append(f"[{start[0]},{start[1]},{end[0]},{end[1]},{json.dumps(moves)}]")
    # One segment a line: a reader can find one, and a diff of two builds shows which changed.
    return ('{"format": ' + json.dumps(FORMAT) + ',\n"segments": [\n' + ",\n".join(rows) + "\n]}\n").encode("utf-8")

"""The expected outputs of a case, shared by the grader and the test-case generator.

A case's expected outputs are the reference solution's maps and the
rectangle each scan wrote, computed by ``mapkit.reference.outputs`` and kept
in a directory as:

* ``e_map.png``, ``c_map.png``, ``c_inflated_map.png``: the E-level,
  C-level and inflated maps in the course's colours
  (``mapkit.core.render``; image row 0 is the top of the map).
* ``touched_bounds.json``: one line,
  ``{"format":1,"scans":N,"bounds":[[min_x,min_y,max_x,max_y],null,...]}``
  with one entry per scan in log order: the inclusive cell rectangle of
  every cell of the map the C-level reference wrote in that scan (free or
  occupied, changed or not), or ``null`` when it wrote none. ``format``
  changes only if this layout does.
* ``scan_changes.json`` (public cases only, optional): the cells each scan
  of the C-level reference changed, and the cells it wrote
  (``mapkit.core.scan_changes``), for the replay and the
  first-difference message. Hidden cases never have it.

Every file is written atomically and the same input always gives the same
bytes, so regenerated outputs can be compared file by file.
"""

from __future__ import annotations

import json
import zlib
from pathlib import Path
from typing import NamedTuple

import numpy as np

from mapkit.core.atomic_write import write_text_atomically
from mapkit.core.cells import CELL_VALUES, Bounds
from mapkit.core.errors import CoreError
from mapkit.core.json_fields import cell_box, exact_keys, is_whole_number, json_object
from mapkit.core.render import read_map_png, write_map_png
from mapkit.core.scan_changes import CHANGES_NAME, ChangesError, ReferenceChanges, read_changes, write_changes

__all__ = [
    "BOUNDS_FORMAT",
    "BOUNDS_NAME",
    "C_MAP_NAME",
    "E_MAP_NAME",
    "INFLATED_NAME",
    "Expected",
    "ExpectedError",
    "bounds_json",
    "parse_bounds_json",
    "read_expected",
    "read_expected_map",
    "write_expected",
]

E_MAP_NAME = "e_map.png"
C_MAP_NAME = "c_map.png"
INFLATED_NAME = "c_inflated_map.png"
BOUNDS_NAME = "touched_bounds.json"
BOUNDS_FORMAT = 1


class ExpectedError(CoreError):
    """Expected outputs are missing or malformed; the message names the file and what to do."""


class Expected(NamedTuple):
    e_map: np.ndarray  # int8 [y, x]
    c_map: np.ndarray  # int8 [y, x]
    inflated: np.ndarray  # int8 [y, x]
    touched_bounds: list[Bounds | None]
    changes: ReferenceChanges | None = None  # scan by scan, for the public cases that ship it


def bounds_json(bounds: list[Bounds | None]) -> str:
    """The text of ``touched_bounds.json`` for ``bounds``.

    >>> bounds_json([(0, 1, 4, 2), None])
    '{"format":1,"scans":2,"bounds":[[0,1,4,2],null]}\\n'
    """
    entries = [None if box is None else [int(value) for value in box] for box in bounds]
    document = {"format": BOUNDS_FORMAT, "scans": len(entries), "bounds": entries}
    return json.dumps(document, separators=(",", ":")) + "\n"


def parse_bounds_json(text: str, source: str, width: int, height: int) -> list[Bounds | None]:
    """The bounds in a ``touched_bounds.json`` of a ``width`` x ``height`` map.

    >>> parse_bounds_json('{"format":1,"scans":2,"bounds":[[0,1,4,2],null]}', "b.json", 5, 3)
    [(0, 1, 4, 2), None]
    >>> parse_bounds_json('{"format":1,"scans":1,"bounds":[[0,1,5,2]]}', "b.json", 5, 3)
    Traceback (most recent call last):
    ...
    mapkit.core.expected.ExpectedError: b.json: bounds[0] is [0, 1, 5, 2], outside the 5x3 map or min > max
    """
    document = json_object(text, source, ExpectedError)
    exact_keys(document, ("format", "scans", "bounds"), source, ExpectedError)
    if not is_whole_number(document["format"]) or document["format"] != BOUNDS_FORMAT:
        raise ExpectedError(
            f"{source}: format {document['format']!r} is not {BOUNDS_FORMAT}; regenerate it with this kit's version"
        )
    entries = document["bounds"]
    if not isinstance(entries, list):
        raise ExpectedError(f'{source}: "bounds" must be a list, one entry per scan')
    if not is_whole_number(document["scans"]) or document["scans"] != len(entries):
        raise ExpectedError(f'{source}: "scans" is {document["scans"]!r} but "bounds" has {len(entries)} entries')
    return [
        cell_box(entry, f"{source}: bounds[{index}]", width, height, ExpectedError)
        for index, entry in enumerate(entries)
    ]


def _check(expected: Expected, where: str) -> None:
    """Refuse to write what ``read_expected`` would refuse to read."""
    maps = {E_MAP_NAME: expected.e_map, C_MAP_NAME: expected.c_map, INFLATED_NAME: expected.inflated}
    shapes = {np.shape(cells) for cells in maps.values()}
    if len(shapes) != 1 or len(next(iter(shapes))) != 2:
        raise ExpectedError(f"{where}: the three maps must be 2-D and of one size, not {sorted(shapes)}")
    for name, cells in maps.items():
        if not np.isin(cells, CELL_VALUES).all():
            raise ExpectedError(f"{where}: the cells for {name} hold values other than {sorted(CELL_VALUES)}")
    height, width = expected.c_map.shape
    for index, box in enumerate(expected.touched_bounds):
        values = None if box is None else [int(v) if isinstance(v, int | np.integer) else v for v in box]
        cell_box(values, f"{where}: bounds[{index}]", width, height, ExpectedError)
    if expected.changes is not None:
        _check_changes(expected.changes, expected, where)


def _check_changes(changes: ReferenceChanges, expected: Expected, where: str) -> None:
    height, width = expected.c_map.shape
    if (changes.changes.width, changes.changes.height) != (width, height):
        raise ExpectedError(
            f"{where}: {CHANGES_NAME} is for a {changes.changes.width}x{changes.changes.height} map, "
            f"the maps are {width}x{height}; regenerate the expected outputs"
        )
    if changes.changes.scans != len(expected.touched_bounds):
        raise ExpectedError(
            f"{where}: {CHANGES_NAME} holds {changes.changes.scans} scans, {BOUNDS_NAME} "
            f"{len(expected.touched_bounds)}; regenerate the expected outputs"
        )


def write_expected(directory: Path, expected: Expected) -> None:
    """Write the expected outputs into ``directory`` (created if missing), each file atomically."""
    directory = Path(directory)
    _check(expected, str(directory))
    directory.mkdir(parents=True, exist_ok=True)
    write_map_png(directory / E_MAP_NAME, expected.e_map)
    write_map_png(directory / C_MAP_NAME, expected.c_map)
    write_map_png(directory / INFLATED_NAME, expected.inflated)
    write_text_atomically(directory / BOUNDS_NAME, bounds_json(expected.touched_bounds))
    if expected.changes is not None:
        write_changes(directory / CHANGES_NAME, expected.changes)


def read_expected_map(path: Path, remedy: str = "regenerate the expected outputs of this case") -> np.ndarray:
    """The map PNG at ``path`` of a case's ``expected/``; ``ExpectedError`` naming it, and ``remedy``, when unusable."""
    if not path.is_file():
        raise ExpectedError(f"{path}: missing; {remedy}")
    try:
        return read_map_png(path)
    except (OSError, SyntaxError, ValueError, zlib.error) as err:
        # PIL reports a damaged PNG as any of these.
        raise ExpectedError(f"{path}: not a map PNG in the course's colours ({err}); regenerate it") from None


def read_expected(directory: Path) -> Expected:
    """Read what ``write_expected`` wrote; ``ExpectedError`` naming the file when it is missing or malformed."""
    directory = Path(directory)
    e_map = read_expected_map(directory / E_MAP_NAME)
    c_map = read_expected_map(directory / C_MAP_NAME)
    inflated = read_expected_map(directory / INFLATED_NAME)
    for path, cells in ((directory / E_MAP_NAME, e_map), (directory / INFLATED_NAME, inflated)):
        if cells.shape != c_map.shape:
            raise ExpectedError(
                f"{path}: {cells.shape[1]}x{cells.shape[0]} cells, but {C_MAP_NAME} has "
                f"{c_map.shape[1]}x{c_map.shape[0]}; regenerate the expected outputs"
            )
    bounds_path = directory / BOUNDS_NAME
    if not bounds_path.is_file():
        raise ExpectedError(f"{bounds_path}: missing; regenerate the expected outputs of this case")
    try:
        text = bounds_path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ExpectedError(f"{bounds_path}: not UTF-8 text ({err.reason} at byte {err.start})") from None
    height, width = c_map.shape
    bounds = parse_bounds_json(text, str(bounds_path), width, height)
    expected = Expected(e_map, c_map, inflated, bounds)
    changes_path = directory / CHANGES_NAME
    if not changes_path.is_file():
        return expected
    try:
        changes = read_changes(changes_path)
    except ChangesError as err:
        raise ExpectedError(str(err)) from None
    _check_changes(changes, expected, str(directory))
    return expected._replace(changes=changes)

"""The cells a map changed, scan by scan, and the file that ships them for the reference.

``ScanChanges`` holds, for every scan of a run, the cells whose value the
scan changed and their new values: enough to rebuild the map after any
scan from the empty (all unknown) map. ``ChangeRecorder`` builds it while a
run goes on, within a budget of cells. The public cases ship the
reference's changes as ``expected/scan_changes.json``, one line of JSON::

    {"format": 1, "width": W, "height": H, "scans": N, "cells": C,
     "counts": "...", "indices": "...", "values": "...",
     "bounds": [[min_x, min_y, max_x, max_y], null, ...]}

``counts``, ``indices`` and ``values`` are base64 of zlib-compressed bytes:

* ``counts``: per scan, how many cells it changed, as unsigned LEB128
  varints (``N`` of them, summing to ``C``);
* ``indices``: per scan, the flat indices ``y * W + x`` of its changed
  cells in increasing order, each written as its difference from the
  previous one of the same scan (the first from 0), as unsigned LEB128
  varints;
* ``values``: per changed cell, its new value as one signed byte (int8).

``bounds`` is the reference's update rectangle of each scan (the cells it
wrote, as in ``touched_bounds.json``), ``null`` when it wrote none.
``format`` changes only if this layout does. The same changes always give
the same bytes.

>>> changes = ScanChanges(3, 2, np.array([0, 2, 2, 3]), np.array([0, 4, 1]), np.array([0, -2, -2], np.int8))
>>> text = changes_json(ReferenceChanges(changes, [(0, 0, 1, 1), None, (1, 0, 1, 0)]))
>>> again = parse_changes_json(text, "scan_changes.json")
>>> again.changes.of_scan(0), again.bounds
((array([0, 4]), array([ 0, -2], dtype=int8)), [(0, 0, 1, 1), None, (1, 0, 1, 0)])
"""

from __future__ import annotations

import base64
import binascii
import json
import os
import zlib
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from mapkit.core.atomic_write import write_text_atomically
from mapkit.core.cells import Bounds
from mapkit.core.errors import CoreError
from mapkit.core.json_fields import cell_box, exact_keys, is_whole_number, json_object, whole_number

__all__ = [
    "CHANGES_FORMAT",
    "CHANGES_NAME",
    "ChangeRecorder",
    "ChangesError",
    "ReferenceChanges",
    "ScanChanges",
    "changes_json",
    "decode_varints",
    "encode_varints",
    "parse_changes_json",
    "read_changes",
    "write_changes",
]

CHANGES_NAME = "scan_changes.json"
CHANGES_FORMAT = 1
_ZLIB_LEVEL = 9
_MAX_VARINT_BYTES = 5  # 35 bits: more than any flat index of a map that can be drawn


class ChangesError(CoreError):
    """A changes file is missing or malformed; the message names the file and the field."""


class ScanChanges(NamedTuple):
    """Scan ``s`` changed the cells ``cells[starts[s]:starts[s + 1]]`` to ``values[...]`` (same slice)."""

    width: int
    height: int
    starts: np.ndarray  # int64 [scans + 1]
    cells: np.ndarray  # int64 flat indices y * width + x, increasing within a scan
    values: np.ndarray  # int8

    @property
    def scans(self) -> int:
        return len(self.starts) - 1

    def of_scan(self, scan: int) -> tuple[np.ndarray, np.ndarray]:
        """The flat indices scan ``scan`` changed and their new values."""
        part = slice(int(self.starts[scan]), int(self.starts[scan + 1]))
        return self.cells[part], self.values[part]

    def map_after(self, scan: int) -> np.ndarray:
        """The map ([y, x] int8) after scan ``scan``, from the all-unknown map; ``scan = -1`` is before any."""
        flat = np.full(self.width * self.height, -1, dtype=np.int8)
        for index in range(scan + 1):
            cells, values = self.of_scan(index)
            flat[cells] = values
        return flat.reshape(self.height, self.width)


class ReferenceChanges(NamedTuple):
    """The reference's run: what each scan changed, and the cells it wrote (``None``: none)."""

    changes: ScanChanges
    bounds: list[Bounds | None]


class ChangeRecorder:
    """Collects a run's changes scan by scan, up to ``budget`` changed cells in all.

    Once the budget is spent, or ``stop`` says why the map cannot be
    followed (it changed size, say), later scans are not recorded: the
    result covers the scans before, and ``stopped`` says why.

    >>> recorder = ChangeRecorder(2, 2, budget=3)
    >>> recorder.add(np.array([1, 3]), np.array([0, -2], np.int8))
    >>> recorder.add(np.array([0, 2]), np.array([0, 0], np.int8))
    >>> recorder.result().scans, recorder.stopped
    (1, 'the scans changed more than 3 cells in all by scan 1; the rest is not recorded')
    """

    def __init__(self, width: int, height: int, budget: int) -> None:
        self.width, self.height, self.budget = width, height, budget
        self.stopped = ""
        self._counts: list[int] = []
        self._cells: list[np.ndarray] = []
        self._values: list[np.ndarray] = []
        self._total = 0

    @property
    def scans(self) -> int:
        return len(self._counts)

    def add(self, cells: np.ndarray, values: np.ndarray) -> None:
        """Record the next scan: the flat indices it changed (increasing) and their new values."""
        if self.stopped:
            return
        if self._total + len(cells) > self.budget:
            self.stop(f"the scans changed more than {self.budget} cells in all by scan {self.scans}")
            return
        self._counts.append(len(cells))
        self._cells.append(np.asarray(cells, dtype=np.int64).copy())
        self._values.append(np.asarray(values, dtype=np.int8).copy())
        self._total += len(cells)

    def stop(self, reason: str) -> None:
        if not self.stopped:
            self.stopped = f"{reason}; the rest is not recorded"

    def result(self) -> ScanChanges:
        starts = np.zeros(len(self._counts) + 1, dtype=np.int64)
        np.cumsum(self._counts, out=starts[1:])
        cells = np.concatenate(self._cells) if self._cells else np.empty(0, dtype=np.int64)
        values = np.concatenate(self._values) if self._values else np.empty(0, dtype=np.int8)
        return ScanChanges(self.width, self.height, starts, cells, values)


def encode_varints(numbers: np.ndarray) -> bytes:
    """Non-negative integers (below 2**35) as unsigned LEB128: 7 bits a byte, low bits first.

    >>> encode_varints(np.array([0, 127, 128, 300])).hex()
    '007f8001ac02'
    """
    numbers = np.asarray(numbers, dtype=np.int64).reshape(-1)
    if numbers.size and (numbers.min() < 0 or numbers.max() >= 1 << (7 * _MAX_VARINT_BYTES)):
        raise ValueError(f"a varint holds 0 to 2**{7 * _MAX_VARINT_BYTES} - 1, not {numbers.min()}..{numbers.max()}")
    shifts = 7 * np.arange(_MAX_VARINT_BYTES, dtype=np.int64)
    groups = (numbers[:, None] >> shifts) & 0x7F
    length = np.ones(numbers.size, dtype=np.int64)
    for more in range(1, _MAX_VARINT_BYTES):
        length += numbers >= 1 << (7 * more)
    used = np.arange(_MAX_VARINT_BYTES) < length[:, None]
    continued = np.arange(_MAX_VARINT_BYTES) < length[:, None] - 1
    return (groups | (continued * 0x80))[used].astype(np.uint8).tobytes()


def decode_varints(data: bytes, count: int, where: str) -> np.ndarray:
    """The ``count`` numbers of ``encode_varints``; ``ChangesError`` naming ``where`` when they are not that.

    >>> decode_varints(bytes.fromhex("007f8001ac02"), 4, "x").tolist()
    [0, 127, 128, 300]
    """
    raw = np.frombuffer(data, dtype=np.uint8)
    ends = np.flatnonzero(raw < 0x80)
    if ends.size != count or (raw.size and raw[-1] >= 0x80):
        raise ChangesError(f"{where}: holds {ends.size} whole varints, expected {count}")
    starts = np.concatenate(([0], ends[:-1] + 1)).astype(np.int64) if count else np.empty(0, dtype=np.int64)
    if count and int((ends - starts).max()) >= _MAX_VARINT_BYTES:
        raise ChangesError(f"{where}: a varint is longer than {_MAX_VARINT_BYTES} bytes")
    if not count:
        return np.empty(0, dtype=np.int64)
    position = np.arange(raw.size) - np.repeat(starts, ends - starts + 1)
    parts = (raw.astype(np.int64) & 0x7F) << (7 * position)
    return np.add.reduceat(parts, starts)


def _pack(data: bytes) -> str:
    return base64.b64encode(zlib.compress(data, _ZLIB_LEVEL)).decode("ascii")


def _unpack(document: dict[str, Any], key: str, source: str) -> bytes:
    text = document[key]
    if not isinstance(text, str):
        raise ChangesError(f'{source}: "{key}" must be a base64 string')
    try:
        return zlib.decompress(base64.b64decode(text.encode("ascii"), validate=True))
    except (binascii.Error, zlib.error, UnicodeEncodeError) as err:
        raise ChangesError(f'{source}: "{key}" is not base64 of zlib data ({err}); regenerate the file') from None


def changes_json(reference: ReferenceChanges) -> str:
    """The text of ``scan_changes.json`` for ``reference`` (see the module's docstring)."""
    changes = reference.changes
    if len(reference.bounds) != changes.scans:
        raise ValueError(f"{len(reference.bounds)} bounds for {changes.scans} scans")
    counts = np.diff(changes.starts)
    previous = np.concatenate(([0], changes.cells[:-1])).astype(np.int64)
    previous[changes.starts[:-1][counts > 0]] = 0  # a scan's first index counts from 0
    deltas = changes.cells - previous
    document = {
        "format": CHANGES_FORMAT,
        "width": int(changes.width),
        "height": int(changes.height),
        "scans": int(changes.scans),
        "cells": int(changes.cells.size),
        "counts": _pack(encode_varints(counts)),
        "indices": _pack(encode_varints(deltas)),
        "values": _pack(np.asarray(changes.values, dtype=np.int8).tobytes()),
        "bounds": [None if box is None else [int(value) for value in box] for box in reference.bounds],
    }
    return json.dumps(document, separators=(",", ":")) + "\n"


_KEYS = ("format", "width", "height", "scans", "cells", "counts", "indices", "values", "bounds")


def _count(document: dict[str, Any], key: str, source: str) -> int:
    return whole_number(document[key], f'{source}: "{key}"', ChangesError)


def parse_changes_json(text: str, source: str) -> ReferenceChanges:
    """The changes in a ``scan_changes.json``; ``ChangesError`` naming ``source`` and the field when malformed."""
    document = json_object(text, source, ChangesError)
    exact_keys(document, _KEYS, source, ChangesError)
    if not is_whole_number(document["format"]) or document["format"] != CHANGES_FORMAT:
        raise ChangesError(
            f"{source}: format {document['format']!r} is not {CHANGES_FORMAT}; regenerate it with this kit's version"
        )
    width, height, scans, total = (_count(document, key, source) for key in ("width", "height", "scans", "cells"))
    counts = decode_varints(_unpack(document, "counts", source), scans, f'{source}: "counts"')
    if int(counts.sum()) != total:
        raise ChangesError(f'{source}: "counts" add up to {int(counts.sum())} cells, "cells" says {total}')
    deltas = decode_varints(_unpack(document, "indices", source), total, f'{source}: "indices"')
    values = np.frombuffer(_unpack(document, "values", source), dtype=np.int8)
    if values.size != total:
        raise ChangesError(f'{source}: "values" holds {values.size} values, expected {total}')
    starts = np.zeros(scans + 1, dtype=np.int64)
    starts[1:] = np.cumsum(counts)
    scan_of = np.repeat(np.arange(scans), counts)
    # Within a scan each index is the sum of its deltas so far: a running sum less the sum before the scan.
    running = np.cumsum(deltas)
    before = np.concatenate(([0], running))[starts[:-1]]
    cells = running - before[scan_of] if total else np.empty(0, dtype=np.int64)
    first = np.zeros(total, dtype=bool)
    first[starts[:-1][counts > 0]] = True
    if total and ((cells >= width * height).any() or ((deltas == 0) & ~first).any()):
        raise ChangesError(f'{source}: "indices" holds a cell outside the {width}x{height} map or a repeated one')
    entries = document["bounds"]
    if not isinstance(entries, list) or len(entries) != scans:
        raise ChangesError(f'{source}: "bounds" must be a list of one entry per scan ({scans})')
    bounds = [
        cell_box(entry, f"{source}: bounds[{index}]", width, height, ChangesError)
        for index, entry in enumerate(entries)
    ]
    return ReferenceChanges(ScanChanges(width, height, starts, cells, values.copy()), bounds)


def read_changes(path: str | os.PathLike[str]) -> ReferenceChanges:
    """Read a ``scan_changes.json``; ``ChangesError`` naming the file when it is unreadable or malformed."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ChangesError(f"{path}: missing; regenerate the expected outputs of this case") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ChangesError(f"{path}: cannot be read ({err})") from None
    return parse_changes_json(text, str(path))


def write_changes(path: str | os.PathLike[str], reference: ReferenceChanges) -> None:
    """Write ``reference`` to ``path`` atomically."""
    write_text_atomically(path, changes_json(reference))

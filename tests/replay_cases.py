"""Small public cases that ship the reference's changes, planted bugs, and reading a replay page back."""

from __future__ import annotations

import base64
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
from grader_cases import SMALL_PARAMS, small_records, write_case

from conftest import make_record
from mapkit.core.case import MapParams, load_case
from mapkit.core.course_log import ScanRecord
from mapkit.core.expected import read_expected, write_expected
from mapkit.core.scan_changes import decode_varints
from scripts.reference_changes import reference_changes

# Variants of the reference with one of the mistakes students make, as line replacements.
_CELL = "return int(map_x / resolution), int(map_y / resolution)"
ROUND_FOR_INT = {_CELL: "return round(map_x / resolution), round(map_y / resolution)"}
FLOOR_FOR_INT = {
    "from math import atan2, cos, sin": "from math import atan2, cos, floor, sin",
    _CELL: "return floor(map_x / resolution), floor(map_y / resolution)",
}
# Each beam's end cell right after its own free cells: a later beam of the scan may clear it.
OCCUPIED_BEFORE_FREE = {
    "                        written.append((x, y))\n        for x, y in end_cells:": (
        "                        written.append((x, y))\n"
        "                if self.add_to_map(grid_map, *end_cell, self.occupied_space):\n"
        "                    written.append(end_cell)\n"
        "        for x, y in []:"
    )
}


def edge_records() -> list[ScanRecord]:
    """``small_records`` and three scans more.

    A beam ending a fraction of a cell left of the map, a revisit, and two
    beams a thousandth of a radian apart, the longer one crossing the end of
    the shorter.
    """
    return [
        *small_records(4),
        make_record((-1.0, 0.0), math.pi, [0.5 + 0.5 * SMALL_PARAMS.resolution, 0.6, 0.8, 0.7], line=5),
        make_record((0.3, -0.1), 0.2, [1.1, 0.6, 0.9, 1.3], line=6),
        make_record((0.0, 0.2), 0.3, [0.5, 1.0, 0.8], angle_increment=0.001, line=7),
    ]


def write_public_case(directory: Path, records: list[ScanRecord], params: MapParams = SMALL_PARAMS) -> Path:
    """A case directory with its expected outputs and, as a public case has, the reference's changes."""
    write_case(directory, records, params)
    case = load_case(directory)
    expected = read_expected(directory / "expected")
    write_expected(directory / "expected", expected._replace(changes=reference_changes(case.records, case.params)))
    return directory


def data_of_page(page: str) -> dict[str, Any]:
    """The data a replay page carries."""
    found = re.search(r'<script id="replay-data" type="application/json">(.*?)</script>', page, flags=re.S)
    assert found, "the page holds no replay data"
    return json.loads(found.group(1))


def page_data(path: Path) -> dict[str, Any]:
    return data_of_page(path.read_text(encoding="utf-8"))


def _array(text: str, dtype: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(text), dtype=np.dtype(dtype))


def track_maps(encoded: dict[str, Any], width: int, height: int) -> list[np.ndarray]:
    """The map ([y, x]) after each scan of a page's track, decoded independently of the page's script."""
    counts = _array(encoded["counts"], "<u4").astype(np.int64)
    deltas = decode_varints(base64.b64decode(encoded["cells"]), int(counts.sum()), "page")
    values = _array(encoded["values"], "i1")
    flat = np.full(width * height, -1, dtype=np.int8)
    maps, start = [], 0
    for count in counts.tolist():
        cells = np.cumsum(deltas[start : start + count])
        flat[cells] = values[start : start + count]
        maps.append(flat.reshape(height, width).copy())
        start += count
    return maps

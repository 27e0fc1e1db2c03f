"""What a run reports after each scan: the cells it changed and the update it returned, as facts.

The grader's sandboxed child and the Kattis judge's ``main.py`` both run a
submission with the kit's runner and give it a ``ScanReporter`` as
``on_scan``. After every scan it checks that ``update_map`` returned the
map, finds the cells that changed since the previous scan, reads the
update (its data converted to int8, so 254 and -2 are one byte, as ROS
would send them) and compares that data with the map inside its rectangle;
it hands the scan frame (``run_facts.encode_scan``) to ``send``. It never
scores anything and never sees an expected output.

>>> import numpy as np
>>> from mapping_assignment.local.map_msgs import OccupancyGridUpdate
>>> cells = np.array([[-1, 0, -2]], dtype=np.int8)
>>> fields, data = read_update(OccupancyGridUpdate(x=1, y=0, width=2, height=1, data=[0, 254]), cells.size)
>>> update_facts(fields, data, cells)
{'x': 1, 'y': 0, 'width': 2, 'height': 1, 'length': 2, 'differing': 0, 'first': None}
"""

from __future__ import annotations

import array
from collections.abc import Callable
from typing import Any

import numpy as np

from mapkit.core.run_facts import encode_scan
from mapping_assignment.errors import AssignmentError
from mapping_assignment.grid_map import GridMap

__all__ = ["ScanReporter", "WrongMapError", "read_inflated", "read_update", "update_facts"]

# Bound now, before a submission could replace GridMap.cells with its own.
_cells_of = GridMap.cells
_LARGEST_FIELD = 2**62


class WrongMapError(AssignmentError):
    """``update_map`` returned something that is not the map."""


def _describe(value: Any) -> str:
    return "None" if value is None else f"a {type(value).__name__}"


def _whole_number(update: Any, name: str) -> int:
    value = getattr(update, name)
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"update.{name} is {_describe(value)} ({value!r:.40}), it must be a whole number")
    value = int(value)
    if abs(value) > _LARGEST_FIELD:
        raise ValueError(f"update.{name} = {value} is far outside any map")
    return value


def _data_bytes(data: Any, max_cells: int) -> bytes:
    """``update.data`` as int8 bytes (values taken modulo 256, as a ROS int8[] would)."""
    if isinstance(data, np.ndarray):
        if data.size == 0:
            return b""
        if data.ndim != 1 or data.dtype.kind not in "iub":
            raise TypeError(f"update.data is a {data.ndim}-d array of {data.dtype}, it must be a flat list of integers")
        if data.size > max_cells:
            raise ValueError(f"update.data holds {data.size} values, more than the map's {max_cells} cells")
        return (data.astype(np.int64) & 0xFF).astype(np.uint8).tobytes()
    if isinstance(data, bytes | bytearray):
        if len(data) > max_cells:
            raise ValueError(f"update.data holds {len(data)} values, more than the map's {max_cells} cells")
        return bytes(data)
    if not isinstance(data, list | tuple):
        raise TypeError(f"update.data is {_describe(data)}, it must be a list of integers")
    if len(data) > max_cells:
        raise ValueError(f"update.data holds {len(data)} values, more than the map's {max_cells} cells")
    # The fast path: numpy int8/uint8 scalars (what grid_map[x, y] gives) are
    # one-byte buffers, as ROS would serialise them; anything wider or not a
    # buffer makes the length differ or raises, and takes the checked paths.
    try:
        joined = b"".join(data)
        if len(joined) == len(data):
            return joined
    except TypeError:
        pass
    try:
        return array.array("b", data).tobytes()  # Python ints in -128..127
    except (OverflowError, TypeError):
        pass
    for position, value in enumerate(data):
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise TypeError(f"update.data[{position}] is {_describe(value)} ({value!r:.40}), not an integer")
    try:
        values = np.array([int(value) for value in data], dtype=np.int64)
    except OverflowError:
        raise ValueError("update.data holds an integer too large for any cell") from None
    return (values & 0xFF).astype(np.uint8).tobytes()


def read_update(update: Any, max_cells: int) -> tuple[dict[str, Any], bytes]:
    """The rectangle and data of ``update``, or ``{"error": why}``.

    >>> from mapping_assignment.local.map_msgs import OccupancyGridUpdate
    >>> read_update(OccupancyGridUpdate(x=1, y=2, width=1, height=2, data=[254, -1]), 10)
    ({'x': 1, 'y': 2, 'width': 1, 'height': 2}, b'\\xfe\\xff')
    >>> read_update(None, 10)[0]
    {'error': 'update_map returned None as the update; return an OccupancyGridUpdate'}
    """
    if update is None:
        return {"error": "update_map returned None as the update; return an OccupancyGridUpdate"}, b""
    try:
        fields = {name: _whole_number(update, name) for name in ("x", "y", "width", "height")}
        return fields, _data_bytes(update.data, max_cells)
    except MemoryError:
        raise
    except Exception as error:
        text = str(error) if isinstance(error, TypeError | ValueError) else f"{type(error).__name__}: {error}"
        return {"error": f"the update cannot be read: {text}"}, b""


def update_facts(fields: dict[str, Any], data: bytes, cells: np.ndarray) -> dict[str, Any]:
    """The update's frame fields: its rectangle and length, and how its data compares with ``cells``.

    The data is compared only when its rectangle lies inside the map and it
    holds width·height values; otherwise ``differing`` and ``first`` are None.
    """
    if "error" in fields:
        return fields
    x, y, width, height = fields["x"], fields["y"], fields["width"], fields["height"]
    facts: dict[str, Any] = {**fields, "length": len(data), "differing": None, "first": None}
    map_height, map_width = cells.shape
    inside = 0 <= x and 0 <= y and 0 <= width and 0 <= height and x + width <= map_width and y + height <= map_height
    if not inside or len(data) != width * height:
        return facts
    values = np.frombuffer(data, dtype=np.int8)
    wrong = np.flatnonzero(cells[y : y + height, x : x + width].reshape(-1) != values)
    facts["differing"] = int(wrong.size)
    if wrong.size:
        facts["first"] = [int(wrong[0]), int(values[wrong[0]])]
    return facts


class ScanReporter:
    """The runner's ``on_scan``: hands ``send`` the frame of what each scan changed and the update it returned."""

    def __init__(self, send: Callable[[bytes], None], first_cells: np.ndarray) -> None:
        self.send = send
        self.previous = first_cells
        self.case_shape = first_cells.shape
        self.phase = "importing the submission"

    def __call__(self, index: int, grid_map: Any, update: Any) -> None:
        if not isinstance(grid_map, GridMap):
            raise WrongMapError(
                f"update_map must return (grid_map, update) with the GridMap it was given first; "
                f"on scan {index} it returned {_describe(grid_map)}"
            )
        cells = _cells_of(grid_map)
        # A smaller map is reported (and scored WA); one that does not fit in the case's is the submission's error.
        if cells.ndim != 2 or cells.shape[0] > self.case_shape[0] or cells.shape[1] > self.case_shape[1]:
            raise WrongMapError(
                f"update_map returned a map of shape {cells.shape} on scan {index}; "
                f"the case's map is {self.case_shape[1]}x{self.case_shape[0]} cells"
            )
        full = cells.shape != self.previous.shape
        if full:
            changed, values = np.empty(0, dtype=np.intp), np.empty(0, dtype=np.int8)
        else:
            changed = np.flatnonzero(cells != self.previous)
            values = cells.ravel()[changed]
        fields, data = read_update(update, cells.size)
        self.send(encode_scan(index, cells, full, changed, values, update_facts(fields, data, cells)))
        self.previous = cells
        self.phase = f"update_map on scan {index + 1}"


def read_inflated(inflated: Any, case_shape: tuple[int, int]) -> tuple[np.ndarray | None, str]:
    """The cells of the map ``inflate_map`` returned, or None and why they cannot be scored."""
    if not isinstance(inflated, GridMap):
        return None, f"inflate_map returned {_describe(inflated)}; it must return the GridMap"
    cells = _cells_of(inflated)
    if cells.ndim != 2 or cells.shape[0] > case_shape[0] or cells.shape[1] > case_shape[1]:
        height, width = case_shape
        return None, f"inflate_map returned a map of shape {cells.shape}; the case's map is {width}x{height} cells"
    return cells, ""

"""The replay viewer: one self-contained HTML file that plays a run back scan by scan, like rviz.

``write_replay`` fills ``replay_template.html`` (shipped beside this module)
with the run's data: the map after every scan (as the cells each scan
changed), the robot's pose, the beams and the update rectangle of every
scan, and for a public case the reference's map and rectangles beside it,
with the cells that differ marked and a "first difference" button. The
page needs no server, network or library: open it in any browser, and
``replay.html#scan=37`` opens it at scan 37.

Inside the page, arrays are base64 of little-endian bytes; a map's changes
use the layout of ``expected/scan_changes.json`` (see
``mapkit.core.scan_changes``) without the zlib step, so the page
decodes them without any library.

``ReplayRecorder`` is the runner's ``on_scan`` that records a run; the
grader records its runs from the frames it checks (``mapkit.grader.judge.scoring``) and
adds why each invalid update is invalid, which the runner does not check.
"""

from __future__ import annotations

import base64
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from mapkit.core.atomic_write import write_text_atomically
from mapkit.core.case import EXPECTED_DIR, Case, MapParams
from mapkit.core.cells import CELL_COLOURS as COLOURS
from mapkit.core.cells import CELL_NAMES as VALUE_NAMES
from mapkit.core.cells import OTHER_COLOUR
from mapkit.core.scan_changes import (
    CHANGES_NAME,
    ChangeRecorder,
    ReferenceChanges,
    ScanChanges,
    encode_varints,
    read_changes,
)

from .first_difference import compare_runs, difference_text
from .grid_map import GridMap
from .scan_geometry import beam_at_cell, scan_geometry

__all__ = [
    "DIFFERENCE_COLOUR",
    "MAX_RECORDED_CHANGES",
    "REPLAY_NAME",
    "TEMPLATE_NAME",
    "Rectangle",
    "ReplayInput",
    "ReplayRecorder",
    "read_rectangle",
    "reference_of",
    "replay_data",
    "replay_html",
    "write_replay",
]

REPLAY_NAME = "replay.html"
TEMPLATE_NAME = "replay_template.html"
DATA_MARK = "/*REPLAY-DATA*/"
DATA_FORMAT = 1
# A run that maps anything like the reference changes some 100 000 cells in
# a whole case; one that rewrites its whole map every scan is cut here, so a
# page stays under 5 MB and the grader's memory bounded.
MAX_RECORDED_CHANGES = 500_000
MAX_PROBLEMS_SHOWN = 200
DIFFERENCE_COLOUR = (255, 0, 255)
_REACH_UNITS = 16  # a beam's reach is stored in 1/16 cells
_NO_REACH = 0xFFFF  # the reading is not a finite number

Rectangle = tuple[int, int, int, int]  # x, y, width, height, as the update gave them


class ReplayInput(NamedTuple):
    """Everything a replay shows; only ``write_replay`` turns it into a page."""

    case: Case
    title: str
    run: ScanChanges  # what each recorded scan changed (maybe fewer scans than the case's)
    rectangles: Sequence[Rectangle | None]  # per recorded scan; None when the update could not be read
    reference: ReferenceChanges | None = None
    problems: Sequence[tuple[int, str]] = ()  # (scan, why its update is not valid), in scan order
    notes: Sequence[str] = ()  # said at the top of the page, e.g. why it stops early


def _whole_number(value: Any) -> int | None:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        return None
    return int(value) if abs(int(value)) < 2**31 else None


def read_rectangle(update: Any) -> Rectangle | None:
    """The rectangle of an ``OccupancyGridUpdate`` a submission returned, or ``None`` if it has none."""
    try:
        fields = [_whole_number(getattr(update, name, None)) for name in ("x", "y", "width", "height")]
    except Exception:  # a property of the submission's own that raises: no rectangle to draw
        return None
    x, y, width, height = fields
    if x is None or y is None or width is None or height is None:
        return None
    return (x, y, width, height)


class ReplayRecorder:
    """The runner's ``on_scan``: records what each scan changed in the map, and its rectangle."""

    def __init__(self, params: MapParams, budget: int = MAX_RECORDED_CHANGES) -> None:
        self.shape = (params.height, params.width)
        self.previous = np.full(self.shape, -1, dtype=np.int8)
        self.recorder = ChangeRecorder(params.width, params.height, budget)
        self.rectangles: list[Rectangle | None] = []

    def __call__(self, index: int, grid_map: Any, update: Any) -> None:
        if self.recorder.stopped:
            return
        if not isinstance(grid_map, GridMap):
            self.recorder.stop(f"update_map returned no GridMap on scan {index}")
            return
        cells = GridMap.cells(grid_map)
        if cells.shape != self.shape:
            self.recorder.stop(f"update_map returned a {cells.shape[1]}x{cells.shape[0]} map on scan {index}")
            return
        changed = np.flatnonzero(cells != self.previous)
        self.recorder.add(changed, cells.reshape(-1)[changed])
        if self.recorder.scans > len(self.rectangles):
            self.rectangles.append(read_rectangle(update))
            self.previous = cells

    def replay(self, case: Case, title: str, notes: Sequence[str] = ()) -> ReplayInput:
        """The replay of what was recorded, with the case's reference if it ships one (``reference_of``)."""
        reference, problem = reference_of(case)
        stopped = [self.recorder.stopped] if self.recorder.stopped else []
        noted = [*notes, *stopped, *([problem] if problem else [])]
        return ReplayInput(case, title, self.recorder.result(), list(self.rectangles), reference, (), noted)


def reference_of(case: Case) -> tuple[ReferenceChanges | None, str]:
    """The reference's changes a case directory ships, and why there are none when its file is unusable."""
    path = case.path / EXPECTED_DIR / CHANGES_NAME
    if not (case.path.is_dir() and path.is_file()):
        return None, ""
    try:
        reference = read_changes(path)
    except ValueError as error:
        return None, f"the reference is not shown: {error}"
    changes = reference.changes
    if (changes.width, changes.height, changes.scans) != (case.params.width, case.params.height, len(case.records)):
        return None, f"the reference is not shown: {path} is not for this case's map and scans; regenerate it"
    return reference, ""


def _base64(array: np.ndarray, dtype: str) -> str:
    return base64.b64encode(np.ascontiguousarray(array, dtype=np.dtype(dtype)).tobytes()).decode("ascii")


def _changes_data(changes: ScanChanges) -> dict[str, Any]:
    counts = np.diff(changes.starts)
    previous = np.concatenate(([0], changes.cells[:-1])).astype(np.int64)
    previous[changes.starts[:-1][counts > 0]] = 0
    return {
        "scans": int(changes.scans),
        "total": int(changes.cells.size),
        "counts": _base64(counts, "<u4"),
        "cells": base64.b64encode(encode_varints(changes.cells - previous)).decode("ascii"),
        "values": _base64(changes.values, "i1"),
    }


def _boxes(boxes: Sequence[Sequence[int] | None]) -> str:
    table = np.full((len(boxes), 4), -1, dtype=np.int64)
    for index, box in enumerate(boxes):
        if box is not None:
            table[index] = box
    return _base64(table.reshape(-1), "<i4")


def _geometry_data(replay: ReplayInput) -> dict[str, Any]:
    geometry = scan_geometry(replay.case.records, replay.case.params)
    counts = np.diff(geometry.beam_starts)
    # Beam i of a scan points along first_bearing + i * step: the page needs only these two per scan.
    first_bearing = np.zeros(len(counts))
    first_bearing[counts > 0] = geometry.bearing[geometry.beam_starts[:-1][counts > 0]]
    step = np.array([record.angle_increment for record in replay.case.records], dtype=np.float64)
    reach = np.where(np.isfinite(geometry.reach), np.clip(geometry.reach * _REACH_UNITS, 0, _NO_REACH - 1), _NO_REACH)
    return {
        "robot": _base64(np.stack([geometry.robot_x, geometry.robot_y, geometry.heading], axis=1).reshape(-1), "<f4"),
        "beamStarts": _base64(geometry.beam_starts, "<u4"),
        "firstBearing": _base64(first_bearing, "<f4"),
        "step": _base64(step, "<f4"),
        "maxReach": _base64(geometry.max_reach, "<f4"),
        "reach": _base64(np.round(reach), "<u2"),
        "reachUnits": _REACH_UNITS,
        "noReach": _NO_REACH,
        "used": _base64(geometry.used, "u1"),
    }


def _first_difference(replay: ReplayInput) -> dict[str, Any]:
    """The data behind the "first difference" button: the map's, the updates', and the scan it jumps to."""
    found: dict[str, Any] = {"differing": None, "first": None, "target": None}
    problem_scan = replay.problems[0][0] if replay.problems else None
    if replay.reference is not None:
        comparison = compare_runs(replay.reference.changes, replay.run)
        found["differing"] = _base64(comparison.differing, "<u4")
        first = comparison.first
        if first is not None:
            record = replay.case.records[first.scan]
            beam = beam_at_cell(scan_geometry([record], replay.case.params), 0, first.x, first.y)
            text = difference_text(first, beam, record.line, record.range_min, record.range_max)
            found["first"] = {"scan": first.scan, "x": first.x, "y": first.y, "text": text}
    scans = [scan for scan in (problem_scan, found["first"] and found["first"]["scan"]) if scan is not None]
    found["target"] = min(scans) if scans else None
    return found


def replay_data(replay: ReplayInput) -> dict[str, Any]:
    """What the page draws, as JSON-ready values (see the module's docstring for the arrays)."""
    case, params = replay.case, replay.case.params
    if (replay.run.width, replay.run.height) != (params.width, params.height):
        run_size = f"{replay.run.width}x{replay.run.height}"
        raise ValueError(f"a replay of a {run_size} run on a {params.width}x{params.height} map")
    if len(replay.rectangles) != replay.run.scans:
        raise ValueError(f"{len(replay.rectangles)} rectangles for {replay.run.scans} recorded scans")
    reference = None
    if replay.reference is not None:
        reference = {**_changes_data(replay.reference.changes), "bounds": _boxes(replay.reference.bounds)}
    return {
        "format": DATA_FORMAT,
        "title": replay.title,
        "case": case.name,
        "description": case.description,
        "width": params.width,
        "height": params.height,
        "resolution": params.resolution,
        "scans": len(case.records),
        "lines": [record.line for record in case.records],
        "palette": [[value, *colour] for value, colour in COLOURS.items()],
        "other": list(OTHER_COLOUR),
        "difference": list(DIFFERENCE_COLOUR),
        "names": [[value, name] for value, name in VALUE_NAMES.items()],
        "geometry": _geometry_data(replay),
        "run": {**_changes_data(replay.run), "rectangles": _boxes(replay.rectangles)},
        "reference": reference,
        "problems": [[scan, text] for scan, text in replay.problems[:MAX_PROBLEMS_SHOWN]],
        "problemCount": len(replay.problems),
        "notes": list(replay.notes),
        **_first_difference(replay),
    }


def replay_html(replay: ReplayInput) -> str:
    """The whole page for ``replay``."""
    return _page(replay_data(replay))


def _page(data: dict[str, Any]) -> str:
    template = Path(__file__).with_name(TEMPLATE_NAME).read_text(encoding="utf-8")
    if template.count(DATA_MARK) != 1:
        raise ValueError(f"{TEMPLATE_NAME}: expected the mark {DATA_MARK} exactly once")
    # Inside <script>, "</script>" in a title or a reason would end the data early: "<" is escaped in JSON.
    text = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")
    return template.replace(DATA_MARK, text)


def write_replay(path: str | os.PathLike[str], replay: ReplayInput) -> str:
    """Write the page for ``replay`` to ``path`` atomically; returns the first difference's sentence, or ""."""
    data = replay_data(replay)
    write_text_atomically(path, _page(data))
    return data["first"]["text"] if data["first"] else ""

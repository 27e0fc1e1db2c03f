"""Points from the raw facts a run reported, against the reference's expected outputs.

``ScanChecker`` takes the scan frames one by one as they arrive, rebuilds
the map after every scan from the cells that changed, and checks that
scan's update against it; ``score_maps`` then compares the final and the
inflated map. Everything here is computed in the grader's process from
checked raw data; nothing the child says about itself is believed.

An update (x, y, width, height, data) of a scan is valid when the
rectangle lies in the map, ``len(data) == width·height``, ``data`` equals
the map inside the rectangle after that scan (row-major from (x, y),
compared as int8), the rectangle holds every cell the scan changed, and it
lies within the bounding box of the cells the reference wrote in that scan.
An empty update (width or height 0) is valid exactly when the scan changed
nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np

from mapkit.core.cells import OCCUPIED, Bounds, cell_name
from mapkit.core.run_facts import ChannelError, ScanFrame, UpdateFacts
from mapkit.core.scan_changes import ChangeRecorder, ScanChanges
from mapkit.grader import config

if TYPE_CHECKING:
    pass

__all__ = [
    "Checks",
    "MapDifference",
    "MapScore",
    "ScanChecker",
    "UpdateProblem",
    "UpdateSummary",
    "compare_maps",
    "score_maps",
]


class Checks(NamedTuple):
    """The three C-level checks: True passed, False failed, None not evaluated."""

    map: bool | None
    updates: bool | None
    inflated: bool | None


@dataclass(frozen=True)
class MapDifference:
    """How a map differs from the expected one: the count, the first few cells and the count of each pair."""

    count: int
    first: tuple[tuple[int, int, int, int], ...]  # (x, y, expected value, got value)
    shape: tuple[int, int] | None = None  # the map's (height, width) when it is not the expected size
    pairs: tuple[tuple[int, int, int], ...] = ()  # (expected value, got value, cells), most cells first


class UpdateProblem(NamedTuple):
    """Why the update of one scan is invalid, and which rectangles would have been valid."""

    scan: int
    rectangle: tuple[int, int, int, int] | None  # x, y, width, height as returned; None if unreadable
    reason: str
    needed: Bounds | None  # the cells the scan changed: a valid rectangle holds them
    allowed: Bounds | None  # the cells the reference wrote in the scan: a valid rectangle lies within them


class UpdateSummary(NamedTuple):
    scans: int
    invalid: int
    first: UpdateProblem | None


class MapScore(NamedTuple):
    e: int
    c: int
    checks: Checks
    occupancy: MapDifference | None  # occupied cells vs the closer of the E and C maps, when E fails
    cells: MapDifference | None  # the final map vs the C map, when they differ
    updates: UpdateSummary
    inflated: MapDifference | None  # vs the reference's inflated map, when they differ
    inflated_error: str  # why there is no inflated map to compare


def compare_maps(expected: np.ndarray, got: np.ndarray | None, shown: int = config.FIRST_CELLS_SHOWN) -> MapDifference:
    """The cells where ``got`` differs from ``expected`` (both ``[y, x]``).

    >>> a = np.zeros((2, 3), np.int8); b = a.copy(); b[1, 2] = -2
    >>> compare_maps(a, b)
    MapDifference(count=1, first=((2, 1, 0, -2),), shape=None, pairs=((0, -2, 1),))
    """
    if got is None or got.shape != expected.shape:
        shape = None if got is None else (int(got.shape[0]), int(got.shape[1]))
        return MapDifference(int(expected.size), (), shape)
    ys, xs = np.nonzero(got != expected)
    first = tuple(
        (int(x), int(y), int(expected[y, x]), int(got[y, x])) for y, x in zip(ys[:shown], xs[:shown], strict=True)
    )
    # Each (expected, got) pair of int8 values as one number, counted at once.
    codes = (expected[ys, xs].astype(np.int64) + 128) * 256 + (got[ys, xs].astype(np.int64) + 128)
    found, counts = np.unique(codes, return_counts=True)
    pairs = sorted(
        (
            (int(code) // 256 - 128, int(code) % 256 - 128, int(count))
            for code, count in zip(found, counts, strict=True)
        ),
        key=lambda pair: (-pair[2], pair[0], pair[1]),
    )
    return MapDifference(int(ys.size), first, None, tuple(pairs))


def _value_text(value: int) -> str:
    """A cell value as its name, and the number as it was sent when it is none of the four.

    >>> _value_text(-2), _value_text(5)
    ('occupied', '5, which is no cell value')
    """
    name = cell_name(value)
    return name if name != str(int(value)) else f"{name}, which is no cell value"


def _within(inner: Bounds, outer: Bounds) -> bool:
    return outer[0] <= inner[0] and outer[1] <= inner[1] and inner[2] <= outer[2] and inner[3] <= outer[3]


class _Found(NamedTuple):
    """An invalid update as found while the run goes on, before the reference's bounds are known."""

    scan: int
    rectangle: tuple[int, int, int, int] | None
    reason: str
    needed: Bounds | None


class _Pending(NamedTuple):
    """A non-empty update that passed every check but the one against the reference's bounds."""

    scan: int
    rectangle: tuple[int, int, int, int]
    needed: Bounds | None


class ScanChecker:
    """Rebuilds the submission's map scan by scan and checks each scan's update.

    ``add`` takes the frames while the run goes on and checks all it can
    from the run alone; ``summary`` then checks each remaining rectangle
    against ``touched``, the expected outputs' per-scan bounding box of the
    cells the reference wrote, so a run never waits for the expected
    outputs to be computed. ``add`` raises ``ChannelError`` for a frame
    that cannot be a true account of a map (indices out of order,
    "changes" that change nothing, a whole map larger than the case's),
    which ends the run as a corrupted report.

    Nothing here is allocated from a shape the child reported: the map is
    the case's, or a copy of a whole map the reader already holds, and that
    is never larger than the case's map.

    With a ``history`` budget it also keeps what each checked scan changed
    and the rectangle it returned (``history``, ``rectangles``), for the
    replay and the first difference, up to that many changed cells in all.
    """

    def __init__(self, shape: tuple[int, int], history: int = 0) -> None:
        self.shape = shape
        self.cells = np.full(shape, -1, dtype=np.int8)
        self.scans = 0
        self.found: list[_Found] = []
        self.pending: list[_Pending] = []
        self.history = ChangeRecorder(shape[1], shape[0], history) if history else None
        self.rectangles: list[tuple[int, int, int, int] | None] = []

    def add(self, frame: ScanFrame) -> None:
        outcome = self._check(frame.index, frame.update, self._apply(frame))
        if isinstance(outcome, _Found):
            self.found.append(outcome)
        elif outcome is not None:
            self.pending.append(outcome)
        self.scans += 1
        if self.history is not None:
            self._remember(self.history, frame)

    def _remember(self, history: ChangeRecorder, frame: ScanFrame) -> None:
        if frame.full is not None:
            height, width = frame.shape
            history.stop(f"update_map returned a {width}x{height} map on scan {frame.index}, not the case's")
        else:
            history.add(frame.changed, frame.values)
        if history.scans > len(self.rectangles):
            update = frame.update
            readable = not update.error
            self.rectangles.append((update.x, update.y, update.width, update.height) if readable else None)

    def recorded(self) -> ScanChanges | None:
        """What the scans recorded so far changed (see ``history``), or ``None`` without a budget."""
        return self.history.result() if self.history is not None else None

    def summary(self, touched: Sequence[Bounds | None]) -> UpdateSummary:
        """Every scan's verdict, now that the reference's bounds are known."""
        problems = self.problems(touched)
        return UpdateSummary(self.scans, len(problems), problems[0] if problems else None)

    def problems(self, touched: Sequence[Bounds | None]) -> list[UpdateProblem]:
        """Every invalid update, in scan order, now that the reference's bounds are known."""

        def allowed(scan: int) -> Bounds | None:
            return touched[scan] if scan < len(touched) else None

        found = list(self.found)
        for scan, rectangle, needed in self.pending:
            x, y, width, height = rectangle
            limit = allowed(scan)
            if limit is None:
                reason = "the reference wrote no cell in this scan, so the update must be empty"
            elif not _within((x, y, x + width - 1, y + height - 1), limit):
                reason = "the rectangle reaches beyond the cells the reference wrote in this scan"
            else:
                continue
            found.append(_Found(scan, rectangle, reason, needed))
        found.sort(key=lambda problem: problem.scan)
        return [UpdateProblem(*problem, allowed(problem.scan)) for problem in found]

    def _apply(self, frame: ScanFrame) -> Bounds | str | None:
        """Apply the frame to the map; the bounds of the changed cells, or why they are unknown."""
        if frame.full is not None:
            height, width = frame.shape
            if frame.full.size > self.shape[0] * self.shape[1]:
                raise ChannelError(f"scan frame {frame.index}: a {width}x{height} map is larger than the case's")
            self.cells = frame.full.copy()
            return f"the map returned after this scan is {width}x{height} cells"
        if frame.shape != self.cells.shape:
            raise ChannelError(f"scan frame {frame.index}: a change list for a map of another size")
        indices, values = frame.changed, frame.values
        if indices.size == 0:
            return None
        flat = self.cells.reshape(-1)
        if indices[0] < 0 or indices[-1] >= flat.size or (indices.size > 1 and not (np.diff(indices) > 0).all()):
            raise ChannelError(f"scan frame {frame.index}: changed cells out of order or outside the map")
        if (flat[indices] == values).any():
            raise ChannelError(f"scan frame {frame.index}: a 'changed' cell did not change")
        flat[indices] = values
        width = self.cells.shape[1]
        ys, xs = np.divmod(indices, width)
        return int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())

    def _check(self, scan: int, update: UpdateFacts, changed: Bounds | str | None) -> _Found | _Pending | None:
        """What is wrong with the update, or what is left to check once the reference's bounds are known."""
        needed = changed if not isinstance(changed, str) else None

        def problem(reason: str, rectangle: tuple[int, int, int, int] | None = None) -> _Found:
            return _Found(scan, rectangle, reason, needed)

        if update.error:
            return problem(update.error)
        rectangle = (update.x, update.y, update.width, update.height)
        if isinstance(changed, str):
            return problem(f"{changed}, not the case's {self.shape[1]}x{self.shape[0]}", rectangle)
        x, y, width, height = rectangle
        map_height, map_width = self.cells.shape
        if width < 0 or height < 0:
            return problem("width and height must not be negative", rectangle)
        if x < 0 or y < 0 or x + width > map_width or y + height > map_height:
            return problem(f"the rectangle reaches outside the {map_width}x{map_height} map", rectangle)
        if update.length != width * height:
            return problem(f"data holds {update.length} values, but width·height is {width * height}", rectangle)
        if width == 0 or height == 0:
            if needed is not None:
                return problem("the update is empty, but the scan changed cells", rectangle)
            return None
        if update.differing is None:  # the reader refuses this for a rectangle inside the map
            raise ChannelError(f"scan frame {scan}: the update's data was not compared with the map")
        if update.differing:
            offset, value = update.first if update.first is not None else (0, 0)
            row, column = divmod(offset, width)
            cell_x, cell_y = x + column, y + row
            if value == self.cells[cell_y, cell_x]:
                raise ChannelError(f"scan frame {scan}: the first differing value of the update is the map's")
            return problem(
                f"update.data differs from the map after this scan in {update.differing} of {width * height} "
                f"cells (the first at cell ({cell_x}, {cell_y}), update.data[{offset}]: {_value_text(value)} in "
                f"update.data, {cell_name(self.cells[cell_y, cell_x])} in the map; the data lists the rectangle's "
                "cells row by row from (x, y), x first)",
                rectangle,
            )
        box = (x, y, x + width - 1, y + height - 1)
        if needed is not None and not _within(needed, box):
            return problem("the rectangle misses cells this scan changed", rectangle)
        return _Pending(scan, rectangle, needed)


class ExpectedMaps(Protocol):
    """What ``score_maps`` reads of the reference's outputs: ``Expected``, or the Kattis answer's maps."""

    @property
    def e_map(self) -> np.ndarray: ...
    @property
    def c_map(self) -> np.ndarray: ...
    @property
    def inflated(self) -> np.ndarray: ...
    @property
    def touched_bounds(self) -> Sequence[Bounds | None]: ...


def score_maps(
    expected: ExpectedMaps,
    final: np.ndarray,
    inflated: np.ndarray | None,
    updates: UpdateSummary,
    inflated_error: str = "",
) -> MapScore:
    """E and C points of a run that reached the end, with what failed."""
    occupied = final == OCCUPIED if final.shape == expected.c_map.shape else None
    occupancy = None
    e_ok = False
    if occupied is None:
        occupancy = compare_maps(expected.c_map, final)
    else:
        options = [
            compare_maps((m == OCCUPIED).astype(np.int8), occupied.astype(np.int8))
            for m in (expected.e_map, expected.c_map)
        ]
        e_ok = any(option.count == 0 for option in options)
        if not e_ok:
            occupancy = min(options, key=lambda option: option.count)
    cells = compare_maps(expected.c_map, final)
    map_ok = cells.count == 0
    updates_ok = updates.invalid == 0 and updates.scans == len(expected.touched_bounds)
    inflated_difference = compare_maps(expected.inflated, inflated) if inflated is not None else None
    inflated_ok = inflated_difference is not None and inflated_difference.count == 0
    e = config.E_POINTS if e_ok else 0
    c = config.C_POINTS if map_ok and updates_ok and inflated_ok else 0
    return MapScore(
        e,
        c,
        Checks(map_ok, updates_ok, inflated_ok),
        occupancy,
        None if map_ok else cells,
        updates,
        None if inflated_ok else inflated_difference,
        inflated_error if inflated is None else "",
    )

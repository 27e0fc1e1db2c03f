"""Comparing a run with the reference's scan by scan, and naming the beam behind a cell."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import make_record
from mapkit.core.case import MapParams
from mapkit.core.scan_changes import ChangeRecorder, ScanChanges
from mapping_assignment.first_difference import beam_text, compare_runs, difference_text
from mapping_assignment.scan_geometry import beam_at_cell, scan_geometry

PARAMS = MapParams("odom", 0.5, 12, 8, 0.0, 0.0, 0.0, 1)


def changes(width: int, scans: list[dict[int, int]]) -> ScanChanges:
    recorder = ChangeRecorder(width, 1, budget=100)
    for scan in scans:
        cells = np.array(sorted(scan), dtype=np.int64)
        recorder.add(cells, np.array([scan[cell] for cell in cells.tolist()], dtype=np.int8))
    return recorder.result()


def test_the_count_follows_the_maps_and_the_first_difference_stays_the_first() -> None:
    reference = changes(5, [{0: 0, 1: -2}, {2: 0}, {}, {4: -2}])
    run = changes(5, [{0: 0, 1: -2}, {2: -2, 3: 0}, {2: 0, 3: -1}, {}])
    comparison = compare_runs(reference, run)
    assert comparison.differing.tolist() == [0, 2, 0, 1]
    assert comparison.first is not None and comparison.first._asdict() == {
        "scan": 1, "x": 2, "y": 0, "expected": 0, "got": -2, "cells": 2,
    }  # fmt: skip


def test_runs_of_other_sizes_are_not_compared_and_a_short_run_is_compared_as_far_as_it_goes() -> None:
    with pytest.raises(ValueError, match="a 4x1 run cannot be compared with a 5x1 reference"):
        compare_runs(changes(5, [{}]), changes(4, [{}]))
    comparison = compare_runs(changes(5, [{0: 0}, {1: 0}]), changes(5, [{0: 0}]))
    assert comparison.differing.tolist() == [0] and comparison.first is None


def test_a_beam_the_reference_skips_is_named_as_skipped_and_a_used_one_comes_first() -> None:
    # From cell (4, 2) facing +x: beam 0 reads exactly range_max (skipped), beam 1 is 0.001 rad off with a hit.
    record = make_record((2.0, 1.0), 0.0, [3.5, 3.4], angle_increment=0.001)
    geometry = scan_geometry([record], PARAMS)
    assert geometry.used.tolist() == [False, True]
    ends_beyond = beam_at_cell(geometry, 0, 11, 2)
    assert ends_beyond is not None and (ends_beyond.beam, ends_beyond.ends, ends_beyond.used) == (0, True, False)
    assert "the reference skips that beam: its range 3.5 is not between range_min 0.12 and range_max 3.5" in (
        beam_text(ends_beyond, record.range_min, record.range_max)
    )
    passing = beam_at_cell(geometry, 0, 8, 2)
    assert passing is not None and (passing.beam, passing.ends, passing.used) == (1, False, True)


def test_a_scan_of_no_finite_reading_explains_no_cell() -> None:
    geometry = scan_geometry([make_record((2.0, 1.0), 0.0, [math.inf, math.nan])], PARAMS)
    assert beam_at_cell(geometry, 0, 5, 2) is None
    assert beam_text(None, 0.12, 3.5) == "no beam of that scan passes through it"


def test_the_sentence_counts_the_cells_that_differ() -> None:
    comparison = compare_runs(changes(3, [{0: 0, 1: 0}]), changes(3, [{}]))
    assert comparison.first is not None
    text = difference_text(comparison.first, None, None)
    assert text.startswith("your map first differs from the reference after scan 0: cell (0, 0) expected free")
    assert text.endswith("; 2 cells differ after that scan")

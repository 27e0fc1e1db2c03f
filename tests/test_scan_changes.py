"""Per-scan changes: the file format, and the reference's changes equal to the readable reference's, scan by scan."""

from __future__ import annotations

import base64
import json
import math
import zlib
from pathlib import Path

import numpy as np
import pytest
from grader_cases import SMALL_PARAMS, small_records

from conftest import REFERENCE, make_record
from mapkit.core.case import MapParams, load_case
from mapkit.core.course_log import write_log
from mapkit.core.expected import ExpectedError, read_expected, write_expected
from mapkit.core.scan_changes import (
    CHANGES_NAME,
    ChangeRecorder,
    ChangesError,
    ReferenceChanges,
    ScanChanges,
    changes_json,
    decode_varints,
    encode_varints,
    parse_changes_json,
    read_changes,
)
from mapkit.reference.outputs import compute_expected
from mapping_assignment.runner import run_case
from mapping_assignment.submission import load_submission, make_mapping
from scripts.reference_changes import reference_changes


def random_changes(seed: int, width: int = 13, height: int = 7, scans: int = 9) -> ReferenceChanges:
    rng = np.random.default_rng(seed)
    recorder = ChangeRecorder(width, height, budget=10**6)
    bounds = []
    for scan in range(scans):
        count = 0 if scan == 2 else int(rng.integers(0, width * height))
        cells = np.sort(rng.choice(width * height, size=count, replace=False))
        recorder.add(cells, rng.choice(np.array([-1, 0, -2, -128, 5], np.int8), size=count))
        bounds.append(None if count == 0 else (0, 0, width - 1, height - 1))
    return ReferenceChanges(recorder.result(), bounds)


def assert_same(one: ReferenceChanges, other: ReferenceChanges) -> None:
    assert one.bounds == other.bounds
    for field in ScanChanges._fields:
        np.testing.assert_array_equal(getattr(one.changes, field), getattr(other.changes, field))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_changes_round_trip_and_give_the_same_bytes_twice(seed: int) -> None:
    changes = random_changes(seed)
    text = changes_json(changes)
    assert text == changes_json(random_changes(seed))
    assert text.endswith("\n") and text.count("\n") == 1
    assert_same(parse_changes_json(text, "c.json"), changes)


def test_varints_round_trip_up_to_35_bits() -> None:
    numbers = np.array([0, 1, 127, 128, 16383, 16384, 2**28, 2**35 - 1], dtype=np.int64)
    data = encode_varints(numbers)
    assert len(data) == 1 + 1 + 1 + 2 + 2 + 3 + 5 + 5
    np.testing.assert_array_equal(decode_varints(data, numbers.size, "x"), numbers)
    with pytest.raises(ValueError, match="a varint holds 0 to"):
        encode_varints(np.array([2**35]))


@pytest.mark.parametrize(
    ("data", "count", "message"),
    [
        (bytes([0x80]), 1, "holds 0 whole varints, expected 1"),
        (bytes([1, 2]), 1, "holds 2 whole varints, expected 1"),
        (bytes([0xFF] * 5 + [1]), 1, "a varint is longer than 5 bytes"),
    ],
)
def test_broken_varints_are_refused_naming_the_field(data: bytes, count: int, message: str) -> None:
    with pytest.raises(ChangesError, match=message):
        decode_varints(data, count, "c.json: counts")


def _document(**changed: object) -> str:
    document = json.loads(changes_json(random_changes(0)))
    document.update(changed)
    return json.dumps(document)


def _packed(data: bytes) -> str:
    return base64.b64encode(zlib.compress(data)).decode()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{", r"c.json:1: not valid JSON"),
        ('{"format": 1}', 'expected an object with exactly the keys "format", "width"'),
        (_document(format=2), "format 2 is not 1; regenerate it"),
        (_document(format=True), "format True is not 1"),
        (_document(width=-1), '"width" must be a whole number >= 0'),
        (_document(counts="not base64!"), '"counts" is not base64 of zlib data'),
        (_document(cells=3), '"counts" add up to \\d+ cells, "cells" says 3'),
        (_document(values=_packed(b"\x00")), '"values" holds 1 values, expected'),
        (_document(bounds=[]), '"bounds" must be a list of one entry per scan'),
        (_document(bounds=[[0, 0, 13, 0]] * 9), r"bounds\[0\] is \[0, 0, 13, 0\], outside the 13x7 map"),
    ],
)
def test_malformed_changes_name_the_file_and_the_field(text: str, message: str) -> None:
    with pytest.raises(ChangesError, match=message):
        parse_changes_json(text, "c.json")


def test_an_index_outside_the_map_or_repeated_is_refused() -> None:
    outside = ScanChanges(2, 2, np.array([0, 1]), np.array([4]), np.array([0], np.int8))
    with pytest.raises(ChangesError, match="a cell outside the 2x2 map or a repeated one"):
        parse_changes_json(changes_json(ReferenceChanges(outside, [None])), "c.json")
    repeated = ScanChanges(2, 2, np.array([0, 2]), np.array([1, 1]), np.array([0, 0], np.int8))
    with pytest.raises(ChangesError, match="a repeated one"):
        parse_changes_json(changes_json(ReferenceChanges(repeated, [None])), "c.json")


def test_a_missing_file_says_to_regenerate(tmp_path: Path) -> None:
    with pytest.raises(ChangesError, match=f"{CHANGES_NAME}: missing; regenerate"):
        read_changes(tmp_path / CHANGES_NAME)


def test_the_recorder_stops_at_its_budget_and_keeps_the_scans_before() -> None:
    recorder = ChangeRecorder(4, 1, budget=3)
    recorder.add(np.array([0, 1]), np.array([0, 0], np.int8))
    recorder.add(np.array([], np.int64), np.array([], np.int8))
    recorder.add(np.array([2, 3]), np.array([-2, -2], np.int8))
    recorder.add(np.array([2]), np.array([-2], np.int8))
    changes = recorder.result()
    assert changes.scans == 2 and "more than 3 cells in all by scan 2" in recorder.stopped
    np.testing.assert_array_equal(changes.map_after(1), [[0, 0, -1, -1]])


def readable_reference_changes(case_path: Path) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per scan, the cells the readable reference changed and their values, run through the runner."""
    case = load_case(case_path)
    mapping = make_mapping(load_submission(REFERENCE), case.params.radius)
    previous = [np.full((case.params.height, case.params.width), -1, dtype=np.int8)]
    scans = []

    def on_scan(index: int, grid_map, update) -> None:
        cells = grid_map.cells()
        changed = np.flatnonzero(cells != previous[0])
        scans.append((changed, cells.reshape(-1)[changed]))
        previous[0] = cells

    run_case(mapping, case, REFERENCE, on_scan=on_scan)
    return scans


def test_reference_changes_equal_the_readable_reference_scan_by_scan(tmp_path: Path) -> None:
    # Beams leave the map, and a later scan's free beam crosses an earlier scan's wall.
    records = small_records(6)
    records += [
        make_record((1.2, 0.0), 0.0, [0.5, 2.0, math.inf, 0.3], line=7),
        make_record((-0.4, 0.0), 0.0, [1.9, 0.4, 1.1, 0.5], line=8),
    ]
    directory = tmp_path / "case"
    directory.mkdir()
    write_log(directory / "case.txt", records)
    (directory / "case.json").write_text(json.dumps(SMALL_PARAMS._asdict()), encoding="utf-8")
    wanted = readable_reference_changes(directory)
    got = reference_changes(load_case(directory).records, SMALL_PARAMS)
    assert got.changes.scans == len(wanted) == len(records)
    for scan, (cells, values) in enumerate(wanted):
        np.testing.assert_array_equal(got.changes.of_scan(scan)[0], cells, err_msg=f"scan {scan}")
        np.testing.assert_array_equal(got.changes.of_scan(scan)[1], values, err_msg=f"scan {scan}")
    assert sum(len(cells) for cells, _ in wanted) > 0
    expected = compute_expected(load_case(directory))
    assert got.bounds == expected.touched_bounds


def test_expected_outputs_carry_the_changes_when_the_case_has_them(tmp_path: Path) -> None:
    directory = tmp_path / "case"
    directory.mkdir()
    records = small_records(3)
    write_log(directory / "case.txt", records)
    (directory / "case.json").write_text(json.dumps(SMALL_PARAMS._asdict()), encoding="utf-8")
    case = load_case(directory)
    expected = compute_expected(case)
    write_expected(directory / "expected", expected)
    assert read_expected(directory / "expected").changes is None
    changes = reference_changes(case.records, SMALL_PARAMS)
    write_expected(directory / "expected", expected._replace(changes=changes))
    assert_same(read_expected(directory / "expected").changes, changes)
    other = reference_changes(records, MapParams("odom", 0.05, 50, 60, -1.5, -1.5, 0.0, 2))
    with pytest.raises(ExpectedError, match=f"{CHANGES_NAME} is for a 50x60 map, the maps are 60x60"):
        write_expected(directory / "expected", expected._replace(changes=other))

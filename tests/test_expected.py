"""The expected-outputs files: round trip, stable bytes, and clear errors on damage."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from PIL import Image

from mapkit.core.atomic_write import write_text_atomically
from mapkit.core.case import MapParams, load_case, params_to_json
from mapkit.core.course_log import ScanRecord, write_log
from mapkit.core.expected import (
    BOUNDS_NAME,
    C_MAP_NAME,
    E_MAP_NAME,
    INFLATED_NAME,
    Expected,
    ExpectedError,
    read_expected,
    write_expected,
)
from mapkit.grader.judge.suite import load_cases
from mapkit.reference.fast import build_reference_maps
from mapkit.reference.outputs import compute_expected

ALL_NAMES = (E_MAP_NAME, C_MAP_NAME, INFLATED_NAME, BOUNDS_NAME)
PARAMS = MapParams("odom", 0.1, 24, 18, -1.2, -0.9, 0.0, 2)


def scan_record(line: int, x: float, y: float, yaw: float, ranges: list[float]) -> ScanRecord:
    return ScanRecord(
        line,
        line,
        line * 1000,
        "odom",
        (x, y, 0.0),
        (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)),
        line,
        line * 1000,
        "base_scan",
        0.0,
        2 * math.pi,
        2 * math.pi / len(ranges),
        0.0,
        0.0,
        0.12,
        3.5,
        np.array(ranges, dtype=np.float64),
        np.empty(0),
    )


@pytest.fixture
def case_dir(tmp_path: Path) -> Path:
    """A case directory on a small non-course map; its third scan writes nothing."""
    directory = tmp_path / "small_case"
    directory.mkdir()
    records = [
        scan_record(1, 0.0, 0.0, 0.3, [0.5, 0.8, math.inf, 1.1, 0.7, 0.4]),
        scan_record(2, 0.3, -0.2, 1.9, [0.9, math.nan, 0.6, 2.0, 0.3, 0.25]),
        scan_record(3, 0.1, 0.1, 0.0, [math.inf, 0.05, 3.5]),
    ]
    write_log(directory / "case.txt", records)
    write_text_atomically(directory / "case.json", params_to_json(PARAMS))
    return directory


@pytest.fixture
def written(case_dir: Path, tmp_path: Path) -> tuple[Expected, Path]:
    expected = compute_expected(load_case(case_dir))
    out = tmp_path / "expected"
    write_expected(out, expected)
    return expected, out


def test_compute_expected_uses_the_case_params(case_dir: Path) -> None:
    case = load_case(case_dir)
    assert case.params == PARAMS
    expected = compute_expected(case)
    maps = build_reference_maps(case.records, PARAMS)
    assert expected.c_map.shape == (18, 24)
    assert expected.changes is None  # only make_testcases adds them, to the public cases
    for got, want in zip(expected[: len(maps)], maps, strict=True):
        if isinstance(want, np.ndarray):
            assert_array_equal(got, want)
        else:
            assert got == want
    assert expected.touched_bounds[2] is None and expected.touched_bounds[0] is not None


def test_round_trip(written: tuple[Expected, Path]) -> None:
    expected, out = written
    assert sorted(path.name for path in out.iterdir()) == sorted(ALL_NAMES)  # no temporary files left
    back = read_expected(out)
    assert_array_equal(back.e_map, expected.e_map)
    assert_array_equal(back.c_map, expected.c_map)
    assert_array_equal(back.inflated, expected.inflated)
    assert back.touched_bounds == expected.touched_bounds
    assert back.c_map.dtype == np.int8


def test_rewrite_is_byte_identical(written: tuple[Expected, Path], tmp_path: Path) -> None:
    expected, out = written
    first = {name: (out / name).read_bytes() for name in ALL_NAMES}
    write_expected(out, read_expected(out))
    again = tmp_path / "again"
    write_expected(again, expected)
    for name in ALL_NAMES:
        assert (out / name).read_bytes() == first[name], name
        assert (again / name).read_bytes() == first[name], name


def test_bounds_file_is_one_compact_line(written: tuple[Expected, Path]) -> None:
    expected, out = written
    text = (out / BOUNDS_NAME).read_text(encoding="utf-8")
    boxes = ",".join("null" if box is None else "[" + ",".join(map(str, box)) + "]" for box in expected.touched_bounds)
    assert text == f'{{"format":1,"scans":3,"bounds":[{boxes}]}}\n'


@pytest.mark.parametrize("name", ALL_NAMES)
def test_missing_file_is_named(written: tuple[Expected, Path], name: str) -> None:
    _, out = written
    (out / name).unlink()
    with pytest.raises(ExpectedError, match=f"{name}: missing"):
        read_expected(out)


@pytest.mark.parametrize("name", [E_MAP_NAME, C_MAP_NAME, INFLATED_NAME])
@pytest.mark.parametrize("damage", ["garbage", "truncated", "empty"])
def test_garbled_map_is_named(written: tuple[Expected, Path], name: str, damage: str) -> None:
    _, out = written
    path = out / name
    data = path.read_bytes()
    path.write_bytes({"garbage": b"not a png at all", "truncated": data[: len(data) // 2], "empty": b""}[damage])
    with pytest.raises(ExpectedError, match=f"{name}: not a map PNG"):
        read_expected(out)


def test_map_in_other_colours_is_named(written: tuple[Expected, Path]) -> None:
    _, out = written
    Image.new("RGB", (24, 18), (0, 0, 255)).save(out / C_MAP_NAME)
    with pytest.raises(ExpectedError, match=f"{C_MAP_NAME}: not a map PNG.*colour"):
        read_expected(out)


def test_maps_of_different_sizes_are_named(written: tuple[Expected, Path]) -> None:
    _, out = written
    Image.new("RGB", (10, 18), (128, 128, 128)).save(out / INFLATED_NAME)
    with pytest.raises(ExpectedError, match=f"{INFLATED_NAME}: 10x18 cells, but {C_MAP_NAME} has 24x18"):
        read_expected(out)


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ('{"format":1,"scans":', "not valid JSON"),
        ("[]", "expected an object, not list"),
        ('{"format":2,"scans":0,"bounds":[]}', "format 2 is not 1"),
        ('{"format":true,"scans":0,"bounds":[]}', "format True is not 1"),
        ('{"format":1,"scans":2,"bounds":[null]}', '"scans" is 2 but "bounds" has 1 entries'),
        ('{"format":1,"scans":1,"bounds":{}}', '"bounds" must be a list'),
        ('{"format":1,"scans":1,"bounds":[[0,0,1]]}', r"bounds\[0\] is \[0, 0, 1\], expected null or"),
        ('{"format":1,"scans":1,"bounds":[[0,0,1.5,2]]}', r"bounds\[0\] is .* of whole numbers"),
        ('{"format":1,"scans":1,"bounds":[[0,0,24,2]]}', r"bounds\[0\] is .* outside the 24x18 map"),
        ('{"format":1,"scans":1,"bounds":[[3,0,2,2]]}', r"min > max"),
    ],
)
def test_garbled_bounds_are_named(written: tuple[Expected, Path], text: str, problem: str) -> None:
    _, out = written
    (out / BOUNDS_NAME).write_text(text, encoding="utf-8")
    with pytest.raises(ExpectedError, match=f"{BOUNDS_NAME}.*{problem}"):
        read_expected(out)


def test_bounds_not_text_is_named(written: tuple[Expected, Path]) -> None:
    _, out = written
    (out / BOUNDS_NAME).write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ExpectedError, match=f"{BOUNDS_NAME}: not UTF-8"):
        read_expected(out)


def test_write_refuses_inconsistent_outputs_and_writes_nothing(tmp_path: Path) -> None:
    cells = np.full((3, 4), -1, dtype=np.int8)
    bad = [
        Expected(cells, cells, np.full((4, 4), -1, dtype=np.int8), []),
        Expected(cells, cells, cells, [(0, 0, 4, 0)]),
        Expected(cells, np.full((3, 4), 5, dtype=np.int8), cells, []),
    ]
    for index, expected in enumerate(bad):
        out = tmp_path / f"out_{index}"
        with pytest.raises(ExpectedError, match=str(out)):
            write_expected(out, expected)
        assert not out.exists()


def test_load_cases_computes_missing_outputs_in_the_background_and_reads_written_ones(case_dir: Path) -> None:
    expected = compute_expected(load_case(case_dir))
    [computed] = load_cases([case_dir], compute_expected)
    assert computed.outputs.result(timeout=60) is not None
    for name in ("e_map", "c_map", "inflated"):
        assert_array_equal(getattr(computed.expected, name), getattr(expected, name))
    assert computed.expected.touched_bounds == expected.touched_bounds
    write_expected(case_dir / "expected", expected)
    [read] = load_cases([case_dir])
    assert read.outputs.done()
    assert_array_equal(read.expected.inflated, expected.inflated)

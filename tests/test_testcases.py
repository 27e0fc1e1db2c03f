"""The graded cases: what is checked in is what the generator makes, and together they catch what graders see."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import REPO
from mapkit.core.case import COURSE_PARAMS, load_case
from mapkit.core.expected import read_expected
from mapkit.core.scan_changes import CHANGES_NAME
from scripts.case_specs import CASES
from scripts.make_testcases import compare_trees, course_specs, generate_case, generate_course
from scripts.term_record import installed_record

TESTCASES = REPO / "testcases"
SUITES = ("public", "hidden")
# A term made by scripts.new_term, once installed, brings its own hidden set in place of the course's.
TERM = installed_record(TESTCASES / "hidden")
SPECS = course_specs(TESTCASES)


@pytest.fixture(scope="module")
def cases():
    return [load_case(TESTCASES / spec.suite / spec.name) for spec in SPECS]


def _suite_cases(suite):
    return [load_case(path) for path in sorted((TESTCASES / suite).iterdir()) if (path / "case.txt").is_file()]


@pytest.mark.slow
def test_checked_in_cases_equal_a_regeneration(tmp_path):
    generate_course(tmp_path, TESTCASES)
    for suite in SUITES:
        assert compare_trees(tmp_path / suite, TESTCASES / suite) == []


def test_regenerating_a_public_case_gives_the_same_bytes(tmp_path):
    # Five seconds of the first public case: every file of a public case, quickly.
    spec = next(spec for spec in CASES if spec.suite == "public")._replace(duration=5.0)
    generate_case(spec, tmp_path / "one")
    generate_case(spec, tmp_path / "two")
    names = sorted(p.relative_to(tmp_path / "one") for p in (tmp_path / "one").rglob("*") if p.is_file())
    assert f"expected/{CHANGES_NAME}" in [str(name) for name in names]
    for name in names:
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "two" / name).read_bytes(), name


def test_public_cases_ship_the_reference_changes_and_hidden_cases_do_not(cases):
    for case, spec in zip(cases, SPECS, strict=True):
        expected = read_expected(case.path / "expected")
        if spec.suite == "hidden":
            assert not (case.path / "expected" / CHANGES_NAME).exists()
            assert expected.changes is None
            continue
        changes = expected.changes
        assert changes is not None and changes.changes.scans == len(case.records)
        assert changes.bounds == expected.touched_bounds
        np.testing.assert_array_equal(changes.changes.map_after(len(case.records) - 1), expected.c_map)


def test_each_suite_holds_the_cases_its_generator_makes():
    term = [name for name, _ in TERM.cases] if TERM is not None else []
    for suite in SUITES:
        names = sorted(p.name for p in (TESTCASES / suite).iterdir() if p.is_dir())
        made = [spec.name for spec in SPECS if spec.suite == suite] + (term if suite == "hidden" else [])
        assert names == sorted(made)
        assert names


@pytest.mark.parametrize("suite", SUITES)
def test_each_suite_stays_under_15_mb(suite):
    # The kit ships the public suite and the autograders every one: a new term's set must stay this small too.
    size = sum(p.stat().st_size for p in (TESTCASES / suite).rglob("*") if p.is_file())
    assert size < 15 * 1024 * 1024


def test_every_case_has_a_description_and_expected_outputs(cases):
    for case in cases:
        assert case.description and "\n" not in case.description
        expected = read_expected(case.path / "expected")
        assert expected.c_map.shape == (case.params.height, case.params.width)
        assert len(expected.touched_bounds) == len(case.records)


def _beam_ends(case):
    """Per scan: the robot's cell and the end cells of its usable beams (the course's rule)."""
    params = case.params
    for record in case.records:
        x, y = record.position[:2]
        qx, qy, qz, qw = record.orientation
        yaw = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
        ranges = record.ranges
        usable = (ranges > record.range_min) & (ranges < record.range_max)
        bearing = yaw + record.angle_min + np.flatnonzero(usable) * record.angle_increment
        end_x = np.trunc((x + ranges[usable] * np.cos(bearing) - params.origin_x) / params.resolution)
        end_y = np.trunc((y + ranges[usable] * np.sin(bearing) - params.origin_y) / params.resolution)
        robot = (int((x - params.origin_x) / params.resolution), int((y - params.origin_y) / params.resolution))
        yield robot, end_x, end_y


def _inside(params, x, y):
    return (0 <= x) & (x < params.width) & (0 <= y) & (y < params.height)


def test_cases_cover_what_graders_see(cases):
    if TERM is not None:
        pytest.skip(
            "a term made by scripts.new_term is installed: python -m mapkit.grader audit vouches for its hidden set"
        )
    covered = set()
    for case in cases:
        params = case.params
        if len(case.records) >= 1500:
            covered.add("long run")
        differs = {key for key in params._fields if getattr(params, key) != getattr(COURSE_PARAMS, key)}
        if {"width", "height", "resolution", "origin_x", "origin_y", "radius"} <= differs:
            covered.add("other size, resolution, origin and radius")
        for record in case.records[:200]:
            ranges = record.ranges
            if record.angle_min < 0:
                covered.add("negative angle_min")
            if record.angle_increment * len(ranges) < 2 * math.pi - 0.1:
                covered.add("not a full turn")
            covered |= {
                name
                for name, hit in [
                    ("inf", np.isinf(ranges).any()),
                    ("nan", np.isnan(ranges).any()),
                    ("zero", (ranges == 0).any()),
                    ("below range_min", ((ranges > 0) & (ranges < record.range_min)).any()),
                    ("exactly range_min", (ranges == record.range_min).any()),
                    ("exactly range_max", (ranges == record.range_max).any()),
                ]
                if hit
            }
        for robot, end_x, end_y in _beam_ends(case):
            if not _inside(params, *robot):
                covered.add("robot outside the map")
            if not _inside(params, end_x, end_y).all():
                covered.add("beams leave the map")
        expected = read_expected(case.path / "expected")
        if ((expected.e_map == -2) & (expected.c_map == 0)).any():
            covered.add("free beam over an earlier occupied cell")
    assert covered == {
        "long run",
        "other size, resolution, origin and radius",
        "negative angle_min",
        "not a full turn",
        "inf",
        "nan",
        "zero",
        "below range_min",
        "exactly range_min",
        "exactly range_max",
        "robot outside the map",
        "beams leave the map",
        "free beam over an earlier occupied cell",
    }


@pytest.mark.parametrize("suite", SUITES)
def test_each_suite_catches_bounds_and_odd_ranges(suite):
    mine = _suite_cases(suite)
    leaving = any(not _inside(c.params, ex, ey).all() for c in mine for _, ex, ey in _beam_ends(c))
    odd = any((r.ranges == r.range_max).any() for c in mine for r in c.records)
    assert leaving and odd

"""Simulated runs: the course's scan numbers, timing and pairing, noise rates, determinism, mapping sanity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import OFFICIAL, REFERENCE
from mapkit.core.case import COURSE_PARAMS, Case
from mapkit.core.course_log import format_float, parse_log
from mapping_assignment.runner import run_case
from mapping_assignment.submission import load_submission, make_mapping
from scripts.recording import pair_scans
from scripts.simulate import (
    OdomConfig,
    ScanConfig,
    SimulationError,
    WaypointPath,
    find_world,
    load_world,
    log_text,
    simulate,
    world_from_json,
)
from scripts.simulate.raycast import _segment_distance

SQUARE_4 = world_from_json({"walls": [{"points": [[-2, -2], [2, -2], [2, 2], [-2, 2]], "closed": True}]})
STILL = WaypointPath(((0.0, 0.0),), start_yaw=0.0)


def test_run_default_scan_numbers_are_the_courses():
    scan = simulate(SQUARE_4, STILL, duration=0.0).scans[0]
    numbers = (scan.angle_min, scan.angle_max, scan.angle_increment, scan.time_increment, scan.scan_time)
    assert [format_float(value) for value in numbers] == ["0.0", "6.28318977356", "0.07059764117", "0.0", "0.0"]
    assert [format_float(scan.range_min), format_float(scan.range_max)] == ["0.119999997318", "3.5"]
    assert scan.frame == "base_scan" and len(scan.ranges) == 90 and scan.ranges.dtype == np.float32
    assert scan.intensities.size == 0


def test_run_default_scan_numbers_match_the_official_log():
    if not (OFFICIAL / "txt" / "stage_1.txt").is_file():
        pytest.skip(f"the course's data is not at {OFFICIAL} (it is test data kept outside the repo)")
    official = parse_log(OFFICIAL / "txt" / "stage_1.txt")[0]
    simulated = pair_scans(simulate(SQUARE_4, STILL, duration=0.0))[0]
    fields = ("angle_min", "angle_max", "angle_increment", "time_increment", "scan_time", "range_min", "range_max")
    assert [format_float(getattr(simulated, name)) for name in fields] == [
        format_float(getattr(official, name)) for name in fields
    ]
    assert (simulated.scan_frame, simulated.odom_frame) == (official.scan_frame, official.odom_frame)
    assert len(simulated.ranges) == len(official.ranges)


def test_run_odometry_at_30_hz_with_exact_pose():
    run = simulate(SQUARE_4, WaypointPath(((0.0, 0.0), (1.0, 0.5))), duration=3.0)
    stamps = np.array([sample.stamp_ns for sample in run.odometry])
    assert len(run.odometry) == 91 and stamps[0] == 1_000_000_000
    assert set(np.diff(stamps).tolist()) <= {33_333_333, 33_333_334}
    assert [sample.seq for sample in run.odometry] == list(range(91))
    assert {(sample.frame, sample.child_frame) for sample in run.odometry} == {("odom", "base_footprint")}
    for sample in run.odometry:
        qx, qy, qz, qw = sample.orientation
        assert qx == qy == 0.0 and qz**2 + qw**2 == pytest.approx(1.0) and sample.position[2] == 0.0
        assert 0.0 <= sample.linear[0] <= 0.22 and abs(sample.angular[2]) <= 2.84
    assert run.odometry[0].position[:2] == (0.0, 0.0) and run.odometry[-1].position[0] > 0.3


def test_run_scans_at_10_hz_a_few_ms_after_odometry_and_all_pair():
    run = simulate(SQUARE_4, WaypointPath(((0.0, 0.0), (1.0, 0.5))), duration=5.0)
    stamps = np.array([scan.stamp_ns for scan in run.scans])
    assert len(run.scans) == 51 and set(np.diff(stamps).tolist()) == {100_000_000}
    assert [scan.seq for scan in run.scans] == list(range(51))
    records = pair_scans(run)
    assert len(records) == len(run.scans)
    assert {record.scan_stamp_ns - record.odom_stamp_ns for record in records} == {2_000_000}


@pytest.mark.parametrize(("odom_rate", "scan_rate"), [(50.0, 7.0), (25.0, 10.0), (30.0, 30.0)])
def test_run_other_rates_still_pair_every_scan(odom_rate, scan_rate):
    run = simulate(
        SQUARE_4,
        STILL,
        ScanConfig(rate=scan_rate, beams=4, angle_max=3.0),
        duration=2.0,
        odom_config=OdomConfig(rate=odom_rate),
    )
    assert len(run.odometry) == math.floor(2.0 * odom_rate) + 1
    assert len(pair_scans(run)) == len(run.scans) == math.floor(2.0 * scan_rate) + 1
    assert len({scan.stamp_ns for scan in run.scans}) == len(run.scans)


def test_run_scan_rate_above_odometry_rate_is_refused():
    with pytest.raises(SimulationError, match="must not exceed the odometry rate"):
        simulate(SQUARE_4, STILL, ScanConfig(rate=40.0), duration=1.0)


def test_run_world_without_trajectory_is_refused():
    with pytest.raises(SimulationError, match="no trajectory"):
        simulate(SQUARE_4, None, duration=1.0)


def test_run_noise_has_the_asked_spread():
    clean = simulate(SQUARE_4, STILL, duration=9.9)
    noisy = simulate(SQUARE_4, STILL, ScanConfig(noise=0.02), seed=5, duration=9.9)
    errors = np.concatenate([n.ranges - c.ranges for n, c in zip(noisy.scans, clean.scans, strict=True)])
    assert errors.size == 9000
    assert abs(errors.mean()) < 0.001
    assert errors.std() == pytest.approx(0.02, rel=0.05)


def test_run_dropout_and_nan_rates_within_tolerance():
    run = simulate(SQUARE_4, STILL, ScanConfig(dropout=0.1, nan_rate=0.05), seed=11, duration=9.9)
    ranges = np.concatenate([scan.ranges for scan in run.scans])
    assert np.isinf(ranges).mean() == pytest.approx(0.1, abs=0.01)
    assert np.isnan(ranges).mean() == pytest.approx(0.05, abs=0.01)
    assert np.all(ranges[np.isfinite(ranges)] >= 2.0)


def test_run_same_seed_gives_identical_text_and_another_seed_does_not():
    world = load_world(find_world("cluttered_lab"))
    config = ScanConfig(noise=0.01, dropout=0.02, nan_rate=0.01)
    first = log_text(simulate(world, None, config, seed=3, duration=4.0))
    again = log_text(simulate(world, None, config, seed=3, duration=4.0))
    other = log_text(simulate(world, None, config, seed=4, duration=4.0))
    assert first == again and first != other
    assert first.count("\n") == 41


@pytest.mark.slow
def test_run_reference_maps_the_square_room_walls():
    world = load_world(find_world("square_room"))
    records = pair_scans(simulate(world, None, duration=2.9))
    assert len(records) == 30
    mapping = make_mapping(load_submission(REFERENCE), COURSE_PARAMS.radius)
    result = run_case(mapping, Case("sim", REFERENCE.parent / "sim.txt", COURSE_PARAMS, records, ""), REFERENCE)
    cells = result.grid_map.cells()
    rows, columns = np.nonzero(cells == -2)
    assert len(rows) > 300
    resolution = COURSE_PARAMS.resolution
    centres_x = COURSE_PARAMS.origin_x + (columns + 0.5) * resolution
    centres_y = COURSE_PARAMS.origin_y + (rows + 0.5) * resolution
    for x, y in zip(centres_x, centres_y, strict=True):
        assert _segment_distance(world.segments, (x, y)).min() <= resolution * math.sqrt(0.5) + 1e-9
    free_rows, free_columns = np.nonzero(cells == 0)
    assert len(free_rows) > 10 * len(rows)
    # The course's raytrace may free one cell beside a beam's end cell, so a free cell can touch the wall's far side.
    assert np.all(np.abs(COURSE_PARAMS.origin_x + free_columns * resolution) < 1.85 + 2 * resolution)
    assert np.all(np.abs(COURSE_PARAMS.origin_y + free_rows * resolution) < 1.85 + 2 * resolution)

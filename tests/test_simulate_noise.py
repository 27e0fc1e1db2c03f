"""The simulator's noise models: glass and mirrors, angular jitter, movers, range noise, and the noise-free twin."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from mapkit.core.case import COURSE_PARAMS, MapParams
from scripts.recording import pair_scans
from scripts.simulate import (
    ScanConfig,
    ScriptedPath,
    WaypointPath,
    footprint_cells,
    log_text,
    plan_motion,
    simulate,
    simulate_twin,
    static_world,
    world_from_json,
)
from scripts.simulate.movers import Mover
from scripts.simulate.scan_model import beam_angles
from scripts.simulate.trajectory import PathSample

STILL = WaypointPath(((0.0, 0.0),), start_yaw=0.0)
# One beam along +x, or a narrow fan of them; a far range limit so that no reading is cut.
ONE_BEAM = ScanConfig(beams=1, angle_min=0.0, angle_max=0.0, range_max=10.0)
FAN = ScanConfig(beams=41, angle_min=-0.2, angle_max=0.2, range_max=10.0)
BACK_WALL = {"points": [[3, -5], [3, 5]]}


def pane(surface):
    return {"points": [[1, -5], [1, 5]], "surface": surface}


def ranges_of(run) -> np.ndarray:
    return np.stack([scan.ranges for scan in run.scans]).astype(np.float64)


def test_noise_range_noise_of_a_cell_moves_readings_across_cell_boundaries():
    wall = world_from_json({"walls": [{"points": [[2.0125, -5], [2.0125, 5]]}]})  # the middle of a 0.025 m cell
    ranges = ranges_of(simulate(wall, STILL, replace(ONE_BEAM, noise=0.025), seed=3, duration=99.9))
    cells = np.floor(ranges / 0.025)
    assert ranges.size == 1000
    assert np.mean(cells != 80) > 0.5  # most readings leave the wall's cell
    assert np.mean(np.abs(cells - 80) >= 2) > 0.1  # and many land two cells or more away


def test_noise_glass_reads_short_long_or_right_at_its_rates():
    world = world_from_json({"walls": [pane({"type": "glass", "short": 0.2, "long": 0.3}), BACK_WALL]})
    ranges = ranges_of(simulate(world, STILL, FAN, seed=5, duration=9.9))
    through = ranges * np.cos(beam_angles(FAN))  # along x: 1 at the pane, 3 at the wall behind
    right = np.isclose(through, 1.0, atol=1e-5)
    long = np.isclose(through, 3.0, atol=1e-5)
    # A short return lies anywhere between the laser and the pane; below range_min it reads inf (too close).
    short = (through < 1.0 - 1e-5) | np.isinf(ranges)
    assert ranges.size == 4100 and (right | long | short).all()
    assert short.mean() == pytest.approx(0.2, abs=0.02)
    assert long.mean() == pytest.approx(0.3, abs=0.02)
    seen_short = through[short & np.isfinite(ranges)]
    assert seen_short.min() < 0.2 and seen_short.max() > 0.9
    assert seen_short.mean() == pytest.approx((0.12 + 1.0) / 2, abs=0.04)


def test_noise_glass_passes_once_and_the_next_pane_is_solid():
    second = {"points": [[2, -5], [2, 5]], "surface": {"type": "glass", "short": 0.0, "long": 1.0}}
    world = world_from_json({"walls": [pane({"type": "glass", "short": 0.0, "long": 1.0}), second, BACK_WALL]})
    assert ranges_of(simulate(world, STILL, ONE_BEAM, duration=0.5)).tolist() == [[2.0]] * 6


def test_noise_mirror_reads_the_reflected_path():
    mirror = pane({"type": "mirror", "short": 0.0, "long": 1.0})
    behind = {"points": [[-2, -5], [-2, 5]]}
    world = world_from_json({"walls": [mirror, behind]})
    config = ScanConfig(beams=2, angle_min=0.0, angle_max=0.3, range_max=10.0)
    ranges = ranges_of(simulate(world, STILL, config, duration=0.0))[0]
    # Out to x = 1 and back to x = -2: 4 m along x whatever the angle.
    assert ranges[0] == 4.0
    assert ranges[1] == pytest.approx(4.0 / math.cos(float(np.float32(0.3))), rel=1e-6)


def test_noise_beams_that_miss_the_glass_read_as_in_a_world_without_it():
    behind_the_robot = {"points": [[-1, -5], [-1, 5]], "surface": {"type": "glass", "short": 0.5, "long": 0.5}}
    plain = world_from_json({"walls": [BACK_WALL]})
    glassy = world_from_json({"walls": [behind_the_robot, BACK_WALL]})
    config = replace(FAN, noise=0.01, dropout=0.1)
    assert log_text(simulate(glassy, STILL, config, seed=2, duration=1.0)) == log_text(
        simulate(plain, STILL, config, seed=2, duration=1.0)
    )


def test_noise_angular_jitter_has_the_asked_spread_and_keeps_the_nominal_angles():
    wall = world_from_json({"walls": [{"points": [[2, -50], [2, 50]]}]})
    run = simulate(wall, STILL, replace(ONE_BEAM, angle_noise=0.05), seed=7, duration=99.9)
    ranges = ranges_of(run).ravel()
    # A beam turned by d reads 2 / cos(d) from a wall 2 m ahead.
    turned = np.arccos(np.clip(2.0 / ranges, -1, 1))
    assert ranges.size == 1000 and (ranges >= 2.0).all()
    assert np.sqrt(np.mean(turned**2)) == pytest.approx(0.05, rel=0.08)
    assert {(scan.angle_min, scan.angle_max, scan.angle_increment) for scan in run.scans} == {(0.0, 0.0, 0.0)}


def test_noise_without_jitter_or_near_movers_the_noisy_cast_equals_the_plain_one():
    room = {"walls": [{"points": [[-2, -2], [2, -2], [2, 2], [-2, 2]], "closed": True}]}
    far_away = {"radius": 0.2, "trajectory": {"waypoints": [[50, 50]]}}
    plain = world_from_json(room)
    with_mover = world_from_json({**room, "movers": [far_away]})
    route = WaypointPath(((0.0, 0.0), (1.0, 0.5)))
    config = ScanConfig(noise=0.01, dropout=0.05, nan_rate=0.02)
    assert log_text(simulate(plain, route, config, seed=4, duration=3.0)) == log_text(
        simulate(with_mover, route, config, seed=4, duration=3.0)
    )


def test_noise_a_mover_crossing_the_beam_is_seen_where_it_is():
    walk = {"radius": 0.2, "trajectory": {"path": [[0, 1.5, -2, 0], [4, 1.5, 2, 0]]}}
    world = world_from_json({"walls": [BACK_WALL], "movers": [walk]})
    ranges = ranges_of(simulate(world, STILL, ONE_BEAM, duration=4.0)).ravel()
    # Scans at 0.002 s past each tenth of a second; the walker (at y = t - 2) is in the beam while |y| < 0.2.
    seen = np.flatnonzero(ranges < 3.0)
    assert seen.tolist() == [18, 19, 20, 21]
    y = -2 + (2.0 + 0.002)  # at scan 20
    assert ranges[20] == pytest.approx(1.5 - math.sqrt(0.04 - y * y), abs=1e-6)
    assert (ranges[ranges >= 3.0] == 3.0).all()


def test_noise_a_repeating_mover_starts_over():
    walk = plan_motion(ScriptedPath((PathSample(0, 0, 0, 0), PathSample(2, 2, 0, 0))))
    once, again = Mover("m", 0.1, walk), Mover("m", 0.1, walk, repeat=True)
    assert once.centres(np.array([3.0]))[0].tolist() == [2.0]
    assert again.centres(np.array([3.0]))[0].tolist() == [1.0]


def test_noise_footprint_covers_the_path_of_a_moving_disc():
    walk = plan_motion(ScriptedPath((PathSample(0, 0.25, 0.5, 0), PathSample(1, 1.75, 0.5, 0))))
    params = MapParams("odom", 0.25, 8, 4, 0.0, 0.0, 0.0, 1)
    cells = footprint_cells([Mover("m", 0.2, walk)], np.linspace(0, 1, 11), params)
    expected = np.zeros((4, 8), dtype=bool)
    expected[1:3, 0:8] = True  # the band y 0.3 to 0.7 from x 0.05 to 1.95
    assert np.array_equal(cells, expected)


def test_noise_footprint_of_a_mover_outside_the_map_is_empty():
    far = plan_motion(ScriptedPath((PathSample(0, 40, 40, 0),)))
    assert not footprint_cells([Mover("m", 0.5, far)], np.zeros(3), COURSE_PARAMS).any()


def noisy_world():
    return world_from_json(
        {
            "walls": [
                {"points": [[-2, -2], [2, -2], [2, 2], [-2, 2]], "closed": True, "surface": "glass"},
                {"points": [[0.5, 1.0], [1.5, 1.0]], "surface": "mirror"},
            ],
            "movers": [{"radius": 0.2, "repeat": True, "trajectory": {"path": [[0, -1, 1, 0], [3, 1, 1, 0]]}}],
            "trajectory": {"waypoints": [[-1.0, -1.0], [1.0, -1.0], [1.0, 0.0]]},
        }
    )


NOISY = ScanConfig(noise=0.02, dropout=0.02, nan_rate=0.01, angle_noise=0.02)


def test_noise_same_seed_gives_identical_logs_and_another_seed_does_not():
    world = noisy_world()
    first = log_text(simulate(world, None, NOISY, seed=8, duration=4.0))
    assert first == log_text(simulate(noisy_world(), None, NOISY, seed=8, duration=4.0))
    assert first != log_text(simulate(world, None, NOISY, seed=9, duration=4.0))


def test_noise_jitter_draws_from_its_own_stream():
    world = noisy_world()
    # The scan model's draws (range noise, dropouts, nan) are the same with and without jitter.
    with_jitter = ranges_of(simulate(world, None, NOISY, seed=8, duration=4.0))
    without = ranges_of(simulate(world, None, replace(NOISY, angle_noise=0.0), seed=8, duration=4.0))
    same_nan = np.isnan(with_jitter) == np.isnan(without)
    assert same_nan.all()  # nan and dropouts are drawn by the scan model, beam for beam
    assert not np.array_equal(np.nan_to_num(with_jitter), np.nan_to_num(without))


def test_twin_has_the_same_poses_and_stamps_and_no_noise():
    runs = simulate_twin(noisy_world(), None, NOISY, seed=8, duration=4.0)
    assert runs.noisy.odometry == runs.twin.odometry
    noisy, twin = pair_scans(runs.noisy), pair_scans(runs.twin)
    assert len(noisy) == len(twin) == 41
    for left, right in zip(noisy, twin, strict=True):
        assert left[:16] == right[:16]  # everything but the ranges and the (empty) intensities
        assert left.intensities.size == right.intensities.size == 0
    twin_ranges, noisy_ranges = ranges_of(runs.twin), ranges_of(runs.noisy)
    assert np.isnan(noisy_ranges).any() and not np.isnan(twin_ranges).any()
    assert not np.array_equal(np.nan_to_num(twin_ranges), np.nan_to_num(noisy_ranges))
    again = simulate(static_world(noisy_world()), None, NOISY.noise_free(), seed=0, duration=4.0)
    assert log_text(again) == log_text(runs.twin)

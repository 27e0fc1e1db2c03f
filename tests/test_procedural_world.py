"""The procedural worlds of a new term: deterministic, valid, a window on a larger world, no public repeats."""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest

from conftest import REPO, make_record
from mapkit.core.case import Case, MapParams
from scripts.make_testcases import simulate_case
from scripts.procedural import Candidate, Refusal, draw_candidate, edge_coverage
from scripts.procedural.candidates import LASERS, increment_slip
from scripts.procedural.layout import Layout
from scripts.procedural.repeats import case_poses, load_public_runs
from scripts.recording import pair_scans
from scripts.simulate import find_world, load_world, world_from_json

SEEDS = (0, 1, 2027)


@functools.cache
def _drawn(seed: int, index: int) -> Candidate | Refusal:
    # Drawing plans the whole run, a second or so: each test module draws a candidate once.
    return draw_candidate(seed, index)


def _candidate(seed: int, index: int) -> Candidate:
    drawn = _drawn(seed, index)
    assert isinstance(drawn, Candidate), drawn
    return drawn


def _window(params: MapParams) -> tuple[float, float, float, float]:
    x0, y0 = params.origin_x, params.origin_y
    return x0, y0, x0 + params.width * params.resolution, y0 + params.height * params.resolution


@pytest.mark.slow
def test_a_candidate_is_a_function_of_seed_and_index_alone() -> None:
    first, again = draw_candidate(1, 2), _candidate(1, 2)
    assert first == again
    assert json.dumps(first.world) == json.dumps(again.world)
    assert first.world != _candidate(2027, 2).world
    assert first.world != _candidate(1, 1).world


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_every_kind_and_laser_comes_in_the_first_four_and_each_is_valid(seed: int) -> None:
    drawn = [_drawn(seed, index) for index in range(4)]
    candidates = [c for c in drawn if isinstance(c, Candidate)]
    assert all(isinstance(c, Refusal) and c.reason for c in drawn if not isinstance(c, Candidate))
    assert len({c.kind for c in candidates}) == len(candidates)
    assert len({c.laser for c in candidates}) == len(candidates)
    for candidate in candidates:
        world = world_from_json(candidate.world, source=candidate.name)
        params = candidate.spec.params
        assert params.resolution in (0.02, 0.025, 0.04, 0.05)
        assert 100 <= params.width <= 400 and 100 <= params.height <= 400
        assert 2 <= params.radius <= 8
        # The origin is not on a whole cell, so int() before the origin gives other cells.
        fraction = (params.origin_x / params.resolution) % 1
        assert 0.1 < fraction < 0.9
        # The map is a window on the world: walls lie beyond every edge of it.
        x0, y0, x1, y1 = _window(params)
        corners = world.segments.reshape(-1, 2)
        assert corners[:, 0].min() < x0 and corners[:, 0].max() > x1
        assert corners[:, 1].min() < y0 and corners[:, 1].max() > y1
        # Its waypoints lead out of the map and back in (the run itself: test_a_run_crosses_every_edge...).
        points = np.array(world.trajectory.points)
        inside = (x0 <= points[:, 0]) & (points[:, 0] < x1) & (y0 <= points[:, 1]) & (points[:, 1] < y1)
        assert not inside.all()
        assert 30.0 <= candidate.spec.duration <= 90.0
        assert candidate.spec.odd_ranges > 0 and candidate.spec.suite == "hidden"


def test_the_laser_models() -> None:
    scans = {}
    for index in range(4):
        candidate = _candidate(2027, index)
        scans.setdefault(candidate.laser, candidate.spec.scan)
    assert set(scans) == set(LASERS)
    assert scans["full_turn"].angle_min == 0.0 and scans["full_turn"].angle_max > 6.28
    assert scans["half_turn"].angle_min == pytest.approx(-math.pi / 2)
    assert scans["odd_beams"].beams % 2 == 1
    rear = scans["rear_laser"]
    assert rear.angle_min != 0.0 and rear.angle_max - rear.angle_min < 2 * math.pi
    assert all(increment_slip(scan) > 1e-7 for scan in scans.values())


@pytest.mark.slow
@pytest.mark.parametrize("index", range(4))
def test_a_run_crosses_every_edge_of_its_map_and_leaves_it(tmp_path, index: int) -> None:
    candidate = _candidate(1, index)
    path = tmp_path / "world.json"
    path.write_text(json.dumps(candidate.world), encoding="utf-8")
    spec = candidate.with_world_file(path)._replace(duration=min(candidate.spec.duration or 90.0, 60.0))
    records = pair_scans(simulate_case(spec))
    coverage = edge_coverage(Case(spec.name, tmp_path, spec.params, records, ""))
    assert all(count > 0 for count in coverage.crossing), coverage
    assert coverage.robot_outside > 0


def test_edge_coverage_counts_as_the_reference_sees_cells(tmp_path) -> None:
    params = MapParams("odom", 0.1, 10, 10, 0.0, 0.0, 0.0, 1)
    # From the middle, beams along +x, +y, -x, -y: 0.4 m ends in the last column, 0.9 m crosses the top edge.
    inside = make_record((0.55, 0.55), ranges=[0.4, 0.9, 0.52, 0.3], angle_increment=math.pi / 2)
    outside = make_record((-0.5, 0.55), ranges=[0.7, math.inf, math.nan, 0.05], line=2)
    coverage = edge_coverage(Case("c", tmp_path, params, [inside, outside], ""))
    assert coverage.crossing == (1, 0, 0, 1)  # the outside robot's beam comes in; the +y beam goes out
    assert coverage.ending == (1, 0, 1, 0)
    assert coverage.robot_outside == 1
    assert "no beam ends on the bottom edge" in coverage.problems(least=1)


def test_a_quarter_turn_keeps_the_window() -> None:
    layout = Layout(4.0, 2.0)
    layout.wall([(0.5, 0.5), (3.5, 0.5)])
    layout.waypoints = [(0.0, 0.0), (4.0, 2.0)]
    turned = layout.turned(1)
    assert (turned.width, turned.height) == (2.0, 4.0)
    assert turned.waypoints == [(2.0, 0.0), (0.0, 4.0)]
    assert layout.turned(4).walls == layout.walls


@pytest.fixture(scope="module")
def public():
    return load_public_runs(REPO / "testcases")


def test_a_planted_public_world_is_refused(public) -> None:
    room = json.loads(find_world("square_room").read_text(encoding="utf-8"))
    for wall in room["walls"]:
        wall["points"] = [[x + 1.25, y - 2.5] for x, y in reversed(wall["points"])]  # moved, written backwards
    planted = world_from_json(room)
    assert "public world square_room" in public.world_repeat(planted, [(0.0, 0.0), (1.0, 0.0)])
    candidate = world_from_json(_candidate(1, 0).world)
    assert public.world_repeat(candidate, candidate.trajectory.points) is None


def test_planted_public_waypoints_are_refused(public) -> None:
    corridor = load_world(find_world("corridor"))
    moved = [(x + 3.0, y + 1.0) for x, y in corridor.trajectory.points]
    reason = public.world_repeat(world_from_json(_candidate(1, 1).world), moved)
    assert reason == "its waypoints are those of the public case corridor_past_the_map_edge"


def test_a_planted_public_run_is_refused_by_its_poses(public) -> None:
    from mapkit.core.case import load_case

    poses = case_poses(load_case(REPO / "testcases" / "public" / "square_room"))
    jitter = np.random.default_rng(0).normal(0.0, 0.01, poses.shape)
    assert "square_room" in public.pose_repeat(poses + jitter)
    assert "square_room" in public.pose_repeat(poses[::2] + np.array([5.0, -3.0]))  # the same run elsewhere
    assert public.pose_repeat(poses * 1.7 + 0.4) is None

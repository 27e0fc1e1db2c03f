"""World files: the ready worlds, and errors that name the file and the JSON path of the bad field."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from scripts.simulate import WORLDS_DIR, ScriptedPath, WaypointPath, WorldError, find_world, load_world, plan_motion
from scripts.simulate.raycast import _segment_distance, inside_solid

READY = ("square_room", "office", "corridor", "cluttered_lab")
ROBOT_RADIUS = 0.105  # a TurtleBot3 Burger's footprint


def write_world(tmp_path, data, name="world.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data) if not isinstance(data, str) else data)
    return path


def error_of(path) -> str:
    with pytest.raises(WorldError) as caught:
        load_world(path)
    return str(caught.value)


@pytest.mark.parametrize("name", READY)
def test_world_ready_world_loads_with_a_trajectory(name):
    world = load_world(find_world(name))
    assert world.name == name and world.description
    assert len(world.segments) >= 4
    assert isinstance(world.trajectory, WaypointPath)


@pytest.mark.slow
@pytest.mark.parametrize("name", READY)
def test_world_ready_world_trajectory_keeps_clear_of_obstacles(name):
    world = load_world(WORLDS_DIR / f"{name}.json")
    motion = plan_motion(world.trajectory)
    poses = motion.poses(np.arange(0.0, motion.end, 0.1))
    for x, y in zip(poses.x, poses.y, strict=True):
        clearance = _segment_distance(world.segments, (x, y)).min()
        if len(world.circles):
            gaps = np.hypot(world.circles[:, 0] - x, world.circles[:, 1] - y) - world.circles[:, 2]
            clearance = min(clearance, gaps.min())
        assert clearance > ROBOT_RADIUS, f"{name}: the robot at ({x:.2f}, {y:.2f}) touches an obstacle"
        assert not inside_solid(world, (x, y))


@pytest.mark.parametrize("name", READY)
def test_world_ready_world_fits_the_course_map(name):
    world = load_world(WORLDS_DIR / f"{name}.json")
    assert np.abs(world.segments).max() <= 3.75


def test_world_error_names_file_and_field(tmp_path):
    walls = [{"points": [[0, 0], [1, 0]]}] * 3 + [{"points": [[0, 0]]}]
    path = write_world(tmp_path, {"walls": walls}, "office.json")
    assert error_of(path) == f"{path}: walls[3].points: expected at least 2 points, got 1"


@pytest.mark.parametrize(
    ("data", "where", "says"),
    [
        ({"walls": [{"points": [[0, 0], [1, "a"]]}]}, "walls[0].points[1][1]", "expected a finite number"),
        ({"walls": [{"points": [[0, 0], [1, 0]], "closed": True}]}, "walls[0].points", "at least 3 points"),
        ({"walls": [{"points": [[0, 0], [0, 0]]}]}, "walls[0].points[1]", "repeats the point before it"),
        ({"walls": [{"pionts": [[0, 0], [1, 0]]}]}, "walls[0].pionts", "unknown key; the keys are points, closed"),
        ({"boxes": [{"center": [0, 0]}]}, "boxes[0].size", "missing"),
        ({"boxes": [{"center": [0, 0], "size": [1, -1]}]}, "boxes[0].size", "must be positive"),
        ({"circles": [{"center": [0, 0], "radius": 0}]}, "circles[0].radius", "must be positive"),
        ({"circles": {"center": [0, 0]}}, "circles", "expected a list"),
        ({"polygons": [{"points": [[0, 0], [1, 0]]}]}, "polygons[0].points", "at least 3 points"),
        ({"walls": [], "rooms": []}, "rooms", "unknown key"),
        ({"walls": []}, "", "nothing a beam can hit"),
        (
            {"circles": [{"center": [0, 0], "radius": 1}], "trajectory": {"path": [[0, 0, 0, 0], [0, 1, 0, 0]]}},
            "trajectory.path[1][0]",
            "times must increase",
        ),
        (
            {"circles": [{"center": [0, 0], "radius": 1}], "trajectory": {"waypoints": []}},
            "trajectory.waypoints",
            "at least 1",
        ),
        (
            {"circles": [{"center": [0, 0], "radius": 1}], "occupancy": {"image": "no.png"}},
            "occupancy.resolution",
            "missing",
        ),
    ],
)
def test_world_bad_field_is_named(tmp_path, data, where, says):
    path = write_world(tmp_path, data)
    message = error_of(path)
    prefix = f"{path}: {where}: " if where else f"{path}: "
    assert message.startswith(prefix), message
    assert says in message


def test_world_bad_json_names_line(tmp_path):
    path = write_world(tmp_path, '{\n  "walls": [\n    {"points": [[0, 0] [1, 0]]}\n  ]\n}')
    assert error_of(path).startswith(f"{path}:3:")


def test_world_top_level_must_be_an_object(tmp_path):
    assert (
        error_of(write_world(tmp_path, [1, 2]))
        == f"{tmp_path / 'world.json'}: top level: expected an object, got a list of 2"
    )


def test_world_missing_file_is_named(tmp_path):
    assert error_of(tmp_path / "nowhere.json") == f"{tmp_path / 'nowhere.json'}: no such world file"


def test_world_missing_image_is_named(tmp_path):
    path = write_world(tmp_path, {"occupancy": {"image": "gone.png", "resolution": 0.1, "origin": [0, 0]}})
    assert error_of(path).startswith(f"{path}: occupancy.image: no such image")


def test_world_image_that_is_no_picture_is_named(tmp_path):
    (tmp_path / "text.png").write_text("not a picture")
    path = write_world(tmp_path, {"occupancy": {"image": "text.png", "resolution": 0.1, "origin": [0, 0]}})
    assert error_of(path).startswith(f"{path}: occupancy.image: cannot read")


def test_world_occupancy_boundary_merges_runs(tmp_path):
    pixels = np.full((3, 4), 255, dtype=np.uint8)
    pixels[1, 1:3] = 10  # a 2x1 block: one rectangle of 4 merged edges
    Image.fromarray(pixels).save(tmp_path / "block.png")
    path = write_world(tmp_path, {"occupancy": {"image": "block.png", "resolution": 1.0, "origin": [-1, -1]}})
    segments = load_world(path).segments
    assert sorted(map(tuple, segments.tolist())) == [
        (0.0, 0.0, 0.0, 1.0),
        (0.0, 0.0, 2.0, 0.0),
        (0.0, 1.0, 2.0, 1.0),
        (2.0, 0.0, 2.0, 1.0),
    ]


def test_world_scripted_path_trajectory(tmp_path):
    data = {"walls": [{"points": [[0, 0], [1, 0]]}], "trajectory": {"path": [[0, 0, 0.5, 0], [2, 1, 0.5, 1.0]]}}
    world = load_world(write_world(tmp_path, data))
    assert isinstance(world.trajectory, ScriptedPath)
    assert world.trajectory.samples[1].x == 1.0


def test_world_find_world_prefers_an_existing_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write_world(tmp_path, {"walls": [{"points": [[0, 0], [1, 0]]}]}, "office.json")
    assert find_world("office.json").resolve() == (tmp_path / "office.json").resolve()
    assert find_world("office") == WORLDS_DIR / "office.json"
    assert find_world("nothing_like_it").name == "nothing_like_it"

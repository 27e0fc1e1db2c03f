"""World files with glass, mirrors and movers: their errors, the ready noisy worlds, and the CLI's twin."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mapkit.core.course_log import parse_log
from scripts.simulate import NOISY_WORLDS_DIR, SurfaceKind, WorldError, load_world, plan_motion
from scripts.simulate.cli import main
from scripts.simulate.raycast import _segment_distance, inside_solid

NOISY_WORLDS = (
    "busy_hall",
    "glass_atrium",
    "glass_office",
    "glass_office_visitor",
    "lab_with_robot",
    "mirror_corridor",
)
ROBOT_RADIUS = 0.105
WALL = {"points": [[0, 0], [1, 0]]}
WALK = {"waypoints": [[0.5, 0.5], [1.5, 0.5]]}


def error_of(tmp_path, data) -> tuple[str, str]:
    path = tmp_path / "noisy.json"
    path.write_text(json.dumps(data))
    with pytest.raises(WorldError) as caught:
        load_world(path)
    return str(path), str(caught.value)


@pytest.mark.parametrize(
    ("data", "where", "says"),
    [
        ({"walls": [{**WALL, "surface": "ice"}]}, "walls[0].surface", "expected one of 'solid', 'glass', 'mirror'"),
        ({"walls": [{**WALL, "surface": 3}]}, "walls[0].surface", "expected an object, got 3"),
        ({"walls": [{**WALL, "surface": {"short": 0.1}}]}, "walls[0].surface.type", "missing"),
        ({"walls": [{**WALL, "surface": {"type": None}}]}, "walls[0].surface.type", "expected one of"),
        (
            {"walls": [{**WALL, "surface": {"type": "glass", "through": 0.1}}]},
            "walls[0].surface.through",
            "unknown key; the keys are type, short, long",
        ),
        (
            {"walls": [{**WALL, "surface": {"type": "glass", "short": 1.5}}]},
            "walls[0].surface.short",
            "must be a probability from 0 to 1, got 1.5",
        ),
        (
            {"walls": [{**WALL, "surface": {"type": "mirror", "long": "often"}}]},
            "walls[0].surface.long",
            "expected a finite number",
        ),
        (
            {"walls": [{**WALL, "surface": {"type": "glass", "short": 0.6, "long": 0.6}}]},
            "walls[0].surface",
            "short + long must be at most 1",
        ),
        (
            {"walls": [{**WALL, "surface": {"type": "solid", "long": 0.2}}]},
            "walls[0].surface",
            "a solid surface always reads right",
        ),
        (
            {"boxes": [{"center": [0, 0], "size": [1, 1], "surface": "glass"}]},
            "boxes[0].surface",
            "unknown key",
        ),
        ({"walls": [WALL], "movers": {"radius": 1}}, "movers", "expected a list"),
        ({"walls": [WALL], "movers": [{"trajectory": WALK}]}, "movers[0].radius", "missing"),
        ({"walls": [WALL], "movers": [{"radius": 0.2}]}, "movers[0].trajectory", "missing"),
        ({"walls": [WALL], "movers": [{"radius": -1, "trajectory": WALK}]}, "movers[0].radius", "must be positive"),
        (
            {"walls": [WALL], "movers": [{"radius": 0.2, "trajectory": WALK, "legs": 2}]},
            "movers[0].legs",
            "unknown key; the keys are radius, trajectory, name, speed, repeat",
        ),
        (
            {"walls": [WALL], "movers": [{"radius": 0.2, "trajectory": WALK, "repeat": "yes"}]},
            "movers[0].repeat",
            "expected true or false",
        ),
        (
            {"walls": [WALL], "movers": [{"radius": 0.2, "trajectory": WALK, "speed": 0}]},
            "movers[0].speed",
            "must be positive",
        ),
        (
            {"walls": [WALL], "movers": [{"radius": 0.2, "trajectory": {"path": [[0, 0, 0, 0]]}, "speed": 1}]},
            "movers[0].speed",
            "applies to waypoints only",
        ),
        (
            {"walls": [WALL], "movers": [{"radius": 0.2, "trajectory": {"path": [[1, 0, 0, 0], [0, 1, 0, 0]]}}]},
            "movers[0].trajectory.path[1][0]",
            "times must increase",
        ),
        ({"walls": [WALL], "movers": [{"radius": 0.2, "trajectory": WALK, "name": ""}]}, "movers[0].name", "non-empty"),
    ],
)
def test_noisy_world_bad_field_is_named_with_the_file(tmp_path, data, where, says):
    path, message = error_of(tmp_path, data)
    assert message.startswith(f"{path}: {where}: "), message
    assert says in message, message


def test_noisy_world_surfaces_follow_the_segments():
    world = load_world(NOISY_WORLDS_DIR / "glass_office.json")
    kinds = [SurfaceKind(list(SurfaceKind)[code].value) for code in world.surfaces.kind]
    assert len(kinds) == len(world.segments)
    # Wall 0 is a polyline of 4 segments, then the mirror, then eleven straight walls, then the solids' outlines.
    assert kinds[4] is SurfaceKind.MIRROR
    assert [kind.value for kind in kinds[:16]].count("glass") == 3
    assert world.surfaces.short[kinds.index(SurfaceKind.MIRROR)] == 0.05
    assert all(kind is SurfaceKind.SOLID for kind in kinds[16:])


@pytest.mark.parametrize("name", NOISY_WORLDS)
def test_noisy_ready_world_loads_and_fits_the_course_map(name):
    world = load_world(NOISY_WORLDS_DIR / f"{name}.json")
    assert world.name == name and world.description and world.trajectory is not None
    assert world.surfaces is not None or world.movers
    assert np.abs(world.segments).max() <= 3.75


@pytest.mark.slow
@pytest.mark.parametrize("name", NOISY_WORLDS)
def test_noisy_ready_world_robot_and_movers_keep_clear(name):
    world = load_world(NOISY_WORLDS_DIR / f"{name}.json")
    robot = plan_motion(world.trajectory)
    times = np.arange(0.0, max(robot.end, 90.0), 0.1)
    poses = robot.poses(times)
    for x, y in zip(poses.x, poses.y, strict=True):
        assert _segment_distance(world.segments, (x, y)).min() > ROBOT_RADIUS, f"{name}: robot at ({x:.2f}, {y:.2f})"
    for mover in world.movers:
        xs, ys = mover.centres(times)
        # The laser never sits inside a mover (it would be blind), and the mover walks through no wall.
        gaps = np.hypot(poses.x - xs, poses.y - ys) - mover.radius - ROBOT_RADIUS
        assert gaps.min() > 0.1, f"{name}: {mover.name} meets the robot"
        for x, y in zip(xs, ys, strict=True):
            assert _segment_distance(world.segments, (x, y)).min() > mover.radius, f"{name}: {mover.name}"
            assert not inside_solid(world, (x, y))


def test_cli_help_lists_the_noisy_worlds_apart(capsys):
    assert main(["--help"]) == 0
    assert f"With glass, mirrors or movers: {', '.join(NOISY_WORLDS)}." in " ".join(capsys.readouterr().out.split())


def test_cli_writes_the_twin_beside_the_run(tmp_path, capsys):
    run, twin = tmp_path / "run.txt", tmp_path / "twin.txt"
    argv = ["glass_atrium", "-o", run, "--twin", twin, "--noise", "0.02", "--angle-noise", "0.02", "--nan-rate", "0.05"]
    assert main([str(item) for item in [*argv, "--duration", "2"]]) == 0
    assert capsys.readouterr() == ("", "")
    noisy, clean = parse_log(run), parse_log(twin)
    assert len(noisy) == len(clean) == 21
    assert [r.position for r in noisy] == [r.position for r in clean]
    assert any(np.isnan(r.ranges).any() for r in noisy) and not any(np.isnan(r.ranges).any() for r in clean)


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["--angle-noise", "-0.1"], "error: --angle-noise: must be >= 0, not -0.1"),
        (["--twin", "-"], "error: --twin: give a file name"),
        (["--twin", "no/such/folder/twin.txt"], "error: --twin: folder no/such/folder does not exist"),
    ],
)
def test_cli_bad_noise_flags_are_one_error_line(capsys, argv, says):
    assert main(["busy_hall", "--duration", "1", *argv]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith(says) and err.count("\n") == 1

"""``python -m scripts.make_case``: one case folder from a world file, and clear refusals of bad arguments."""

from __future__ import annotations

import json

import pytest

from mapkit.core.case import load_case
from mapkit.core.scan_changes import CHANGES_NAME
from scripts.make_case import main
from scripts.simulate import find_world


def _room(tmp_path):
    """A copy of the ready square room, as a staff member's own world file."""
    path = tmp_path / "my_room.json"
    path.write_text(find_world("square_room").read_text(encoding="utf-8"), encoding="utf-8")
    return path


def test_a_hidden_case_matches_its_arguments(tmp_path, capsys) -> None:
    out = tmp_path / "cases"
    code = main(
        [
            str(_room(tmp_path)),
            "--suite",
            "hidden",
            "--name",
            "corner_of_the_room",
            "--resolution",
            "0.04",
            "--size",
            "120x90",
            "--origin",
            "-0.61,-0.42",
            "--radius",
            "3",
            "--laser",
            "rear",
            "--seed",
            "5",
            "--duration",
            "3",
            "--odd-ranges",
            "0.05",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    folder = out / "hidden" / "corner_of_the_room"
    assert f"wrote {folder}: 31 scans" in capsys.readouterr().out
    case = load_case(folder)
    assert case.params._replace(frame_id="odom") == case.params
    assert (case.params.resolution, case.params.width, case.params.height) == (0.04, 120, 90)
    assert (case.params.origin_x, case.params.origin_y, case.params.radius) == (-0.61, -0.42, 3)
    first = case.records[0]
    assert first.angle_min == pytest.approx(-2.0) and first.angle_max == pytest.approx(1.0) and len(first.ranges) == 120
    assert "120x90-cell map of 0.04 m" in case.description
    assert sorted(p.name for p in folder.iterdir()) == ["case.json", "case.txt", "description.txt", "expected"]
    assert not (folder / "expected" / CHANGES_NAME).exists()  # hidden cases ship no per-scan changes
    assert json.loads((folder / "expected" / "touched_bounds.json").read_text(encoding="utf-8"))


def test_a_public_case_has_its_changes_and_the_same_arguments_give_the_same_bytes(tmp_path) -> None:
    def make(out: str) -> list[bytes]:
        arguments = ["square_room", "--suite", "public", "--name", "room", "--laser", "31,-1.5,1.5"]
        assert main([*arguments, "--duration", "2", "--out", str(tmp_path / out)]) == 0
        folder = tmp_path / out / "public" / "room"
        assert (folder / "expected" / CHANGES_NAME).is_file()
        return [path.read_bytes() for path in sorted(folder.rglob("*")) if path.is_file()]

    assert make("one") == make("two")


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["missing.json", "--suite", "hidden", "--name", "x"], "error: WORLD: missing.json: no such world file"),
        (["square_room", "--suite", "hidden", "--name", "x", "--size", "300"], "argument --size: expected WIDTHx"),
        (["square_room", "--suite", "hidden", "--name", "x", "--size", "0x10"], "argument --size: expected whole"),
        (["square_room", "--suite", "hidden", "--name", "../up"], "argument --name: '../up' is not a safe folder"),
        (["square_room", "--suite", "hidden", "--name", "a/b"], "argument --name: 'a/b' is not a safe folder name"),
        (["square_room", "--suite", "noise", "--name", "x"], "argument --suite: invalid choice"),
        (["square_room", "--suite", "hidden", "--name", "x", "--laser", "wide"], "argument --laser: expected one of"),
        (["square_room", "--suite", "hidden", "--name", "x", "--laser", "9,1,0"], "argument --laser: angle_max"),
        (["square_room", "--suite", "hidden", "--name", "x", "--origin", "1"], "argument --origin: expected X,Y"),
        (["square_room", "--suite", "hidden", "--name", "x", "--resolution", "0"], "argument --resolution: expected"),
        (["square_room", "--suite", "hidden", "--name", "x", "--noise", "-1"], "error: --noise: must be >= 0"),
        (["square_room", "--suite", "hidden"], "the following arguments are required: --name"),
    ],
)
def test_bad_arguments_exit_2_naming_the_argument(tmp_path, capsys, arguments, message) -> None:
    assert main([*arguments, "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_a_world_without_a_trajectory_asks_for_waypoints(tmp_path, capsys) -> None:
    world = tmp_path / "bare.json"
    world.write_text(json.dumps({"walls": [{"points": [[-2, -2], [2, -2], [2, 2]], "closed": True}]}), "utf-8")
    assert main([str(world), "--suite", "hidden", "--name", "bare", "--out", str(tmp_path / "out")]) == 2
    assert f"error: WORLD: {world} has no trajectory; give --waypoints" in capsys.readouterr().err
    code = main(
        [str(world), "--suite", "hidden", "--name", "bare", "--waypoints", "-1,-0.5 0.5,-0.5", "--out", str(tmp_path)]
    )
    assert code == 0
    assert load_case(tmp_path / "hidden" / "bare").records[0].position[:2] == (-1.0, -0.5)


def test_an_existing_case_is_replaced_only_with_force(tmp_path, capsys) -> None:
    arguments = ["square_room", "--suite", "hidden", "--name", "room", "--duration", "1", "--out", str(tmp_path)]
    assert main(arguments) == 0
    log = tmp_path / "hidden" / "room" / "case.txt"
    before = log.read_bytes()
    assert main([*arguments, "--seed", "9"]) == 2
    assert "error: --name: " in capsys.readouterr().err and log.read_bytes() == before
    assert main([*arguments, "--seed", "9", "--noise", "0.05", "--force"]) == 0
    assert log.read_bytes() != before
    assert sorted(p.name for p in (tmp_path / "hidden").iterdir()) == ["room"]  # no staging folder left


def test_help_returns_0_without_exiting(capsys) -> None:
    assert main(["--help"]) == 0
    assert "--laser" in capsys.readouterr().out

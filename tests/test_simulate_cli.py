"""``python -m scripts.simulate``: outputs, exit codes and one-line errors, byte-identical reruns, bags."""

from __future__ import annotations

import json
import sys

import pytest

from mapkit.core.course_log import format_record, parse_log
from scripts.simulate.cli import main

SHORT = ["--duration", "2"]


def run(argv, capsys):
    code = main([str(item) for item in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_writes_the_course_log(tmp_path, capsys):
    out = tmp_path / "run.txt"
    code, stdout, stderr = run(["square_room", "-o", out, *SHORT], capsys)
    assert (code, stdout, stderr) == (0, "", "")
    records = parse_log(out)
    assert len(records) == 21
    assert records[0].scan_frame == "base_scan" and len(records[0].ranges) == 90


def test_cli_without_outputs_prints_the_log(capsys):
    code, stdout, _ = run(["corridor", *SHORT], capsys)
    assert code == 0 and stdout.count("\n") == 21 and stdout.startswith("0, 1000000000, odom, ")


def test_cli_same_seed_is_byte_identical(tmp_path, capsys):
    argv = ["office", "--noise", "0.01", "--dropout", "0.05", "--nan-rate", "0.01", "--seed", "9", *SHORT]
    for name in ("a.txt", "b.txt", "c.txt"):
        seed = ["--seed", "10"] if name == "c.txt" else []
        assert run([*argv, *seed, "-o", tmp_path / name], capsys)[0] == 0
    first = (tmp_path / "a.txt").read_bytes()
    assert first == (tmp_path / "b.txt").read_bytes()
    assert first != (tmp_path / "c.txt").read_bytes()


def test_cli_scan_settings_reach_the_log(tmp_path, capsys):
    out = tmp_path / "run.txt"
    argv = ["square_room", "-o", out, "--beams", "360", "--angle-min", "-3.14159", "--angle-max", "3.14159"]
    argv += ["--range-min", "0.2", "--range-max", "8", "--odom-rate", "50", "--scan-rate", "5", *SHORT]
    assert run(argv, capsys)[0] == 0
    records = parse_log(out)
    assert len(records) == 11
    first = records[0]
    assert len(first.ranges) == 360 and first.angle_min == pytest.approx(-3.14159, abs=1e-6)
    assert (first.range_min, first.range_max) == (pytest.approx(0.2), 8.0)
    assert records[1].scan_stamp_ns - first.scan_stamp_ns == 200_000_000


def test_cli_waypoints_replace_the_worlds(tmp_path, capsys):
    out = tmp_path / "run.txt"
    assert run(["square_room", "-o", out, "--waypoints", "0.5,0.5 0.5,1.0", *SHORT], capsys)[0] == 0
    first = parse_log(out)[0]
    assert first.position[:2] == (0.5, 0.5)


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["square_room", "--beams", "0"], "error: --beams: must be a whole number >= 1, not 0"),
        (["square_room", "--dropout", "1.5"], "error: --dropout: must be a probability from 0 to 1, not 1.5"),
        (["square_room", "--range-max", "0.1"], "error: --range-max: must be above range_min"),
        (["square_room", "--odom-rate", "0"], "error: --odom-rate: must be a positive number, not 0.0"),
        (["square_room", "--scan-rate", "60"], "must not exceed the odometry rate"),
        (["square_room", "--waypoints", "1,2 3"], "error: --waypoints: point 1 is '3', expected x,y"),
        (["square_room", "--mount", "1,2"], "error: --mount: '1,2' is not x,y,yaw"),
        (["square_room", "--storage", "mcap"], "error: --storage: applies to --ros2-bag, which is not given"),
        (["square_room", "--bag", "out.txt"], "error: --bag: out.txt: a ROS 1 bag's name must end in .bag"),
        (["square_room", "--duration", "-1"], "error: duration must be a finite number of seconds >= 0"),
        (["square_room", "--beams", "many"], "error: argument --beams: invalid int value: 'many'"),
        (["no_such_world"], "error: no_such_world: no such world file"),
    ],
)
def test_cli_bad_input_exits_2_with_one_error_line(argv, says, capsys):
    code, stdout, stderr = run(argv, capsys)
    assert code == 2 and stdout == ""
    assert stderr.count("\n") == 1 and stderr.startswith("error: ")
    assert says in stderr


def test_cli_bad_world_field_is_named(tmp_path, capsys):
    world = tmp_path / "office.json"
    world.write_text(json.dumps({"walls": [{"points": [[0, 0], [1, 0]]}, {"points": [[0, 0]]}]}))
    code, _, stderr = run([world, "-o", tmp_path / "run.txt"], capsys)
    assert code == 2
    assert stderr == f"error: {world}: walls[1].points: expected at least 2 points, got 1\n"
    assert not (tmp_path / "run.txt").exists()


def test_cli_bad_input_leaves_no_output(tmp_path, capsys):
    out = tmp_path / "run.txt"
    assert run(["square_room", "-o", out, "--noise", "-1", "--bag", tmp_path / "run.bag"], capsys)[0] == 2
    assert list(tmp_path.iterdir()) == []


def test_cli_existing_bag_is_refused_before_the_run(tmp_path, capsys):
    (tmp_path / "run.bag").write_bytes(b"old")
    code, _, stderr = run(["square_room", "-o", tmp_path / "run.txt", "--bag", tmp_path / "run.bag"], capsys)
    assert code == 2 and "exists already" in stderr
    assert not (tmp_path / "run.txt").exists()


def test_cli_missing_output_folder_is_refused(tmp_path, capsys):
    code, _, stderr = run(["square_room", "-o", tmp_path / "nowhere" / "run.txt"], capsys)
    assert code == 2 and stderr == f"error: -o: folder {tmp_path / 'nowhere'} does not exist\n"


def test_cli_without_bag_writer_exits_1(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "scripts.bag_writer", None)
    code, _, stderr = run(["square_room", "--bag", tmp_path / "run.bag", *SHORT], capsys)
    assert code == 1
    assert stderr == "error: --bag: writing bags needs the module scripts.bag_writer, which is not installed\n"


def test_cli_help_exits_0(capsys):
    code, stdout, _ = run(["--help"], capsys)
    assert code == 0 and "Ready worlds: cluttered_lab, corridor, office, square_room." in " ".join(stdout.split())


@pytest.mark.parametrize(
    ("flag", "name", "storage"),
    [("--bag", "run.bag", []), ("--ros2-bag", "run_sqlite", []), ("--ros2-bag", "run_mcap", ["--storage", "mcap"])],
)
def test_cli_bag_reads_back_as_the_text_log(tmp_path, capsys, flag, name, storage):
    pytest.importorskip("scripts.bag_writer")
    bag2txt = pytest.importorskip("scripts.bag2txt")
    text = tmp_path / "run.txt"
    bag = tmp_path / name
    argv = [
        "cluttered_lab",
        "-o",
        text,
        flag,
        bag,
        *storage,
        "--noise",
        "0.01",
        "--nan-rate",
        "0.02",
        "--mount",
        "0.1,0,0.5",
        *SHORT,
    ]
    assert run(argv, capsys)[0] == 0
    from_text = [format_record(record) for record in parse_log(text)]
    from_bag = [format_record(record) for record in bag2txt.bag_to_records(bag)]
    assert len(from_text) == 21 and from_bag == from_text

"""The runner: loading any mapping.py, feeding it a case, drawing the maps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import REFERENCE, REPO, STUB, make_record
from mapkit.core.case import load_case
from mapkit.core.cells import CELL_COLOURS as COLOURS
from mapkit.core.course_log import write_log
from mapkit.core.render import read_map_png
from mapping_assignment.run_command import main
from mapping_assignment.runner import run_case
from mapping_assignment.submission import load_submission, make_mapping

COURSE_STYLE = REPO / "tests" / "solutions" / "course_style_mapping.py"


@pytest.fixture
def small_case(tmp_path):
    """Three scans in the middle of the course's map, four beams each, one with no return."""
    path = tmp_path / "small.txt"
    write_log(
        path,
        [
            make_record((0.0, 0.0), 0.0, [1.0, 1.0, float("inf"), 0.5], line=1),
            make_record((0.3, 0.2), 0.4, [2.0, float("nan"), 1.5, 0.05], line=2),
            make_record((-0.5, 0.1), -1.0, [3.49, 3.5, 1.0, 2.0], line=3),
        ],
    )
    return path


def write_submission(tmp_path, body, name="solution.py"):
    path = tmp_path / name
    path.write_text(body)
    return path


def test_stub_runs_and_leaves_the_map_unknown(small_case, tmp_path):
    out = tmp_path / "out"
    assert main([str(small_case), "--mapping", str(STUB), "--out", str(out)]) == 0
    for name in ("map.png", "inflated_map.png"):
        cells = read_map_png(out / name)
        assert cells.shape == (300, 300)
        assert (cells == -1).all()


def test_reference_draws_occupied_free_and_c_space(small_case, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([str(small_case), "--mapping", str(REFERENCE), "--out", str(out)]) == 0
    cells = read_map_png(out / "map.png")
    inflated = read_map_png(out / "inflated_map.png")
    assert set(np.unique(cells).tolist()) == {-2, -1, 0}
    assert set(np.unique(inflated).tolist()) == {-128, -2, -1, 0}
    # The first scan's beam 0 hits (1.0, 0.0): cell int(4.75 / 0.025) = 190, row 150.
    assert cells[150, 190] == -2
    summary = capsys.readouterr().out
    assert "small: 3 scans in" in summary and str(out) in summary


def test_e_level_through_optional_writes_only_occupied(small_case, tmp_path):
    out = tmp_path / "out"
    assert main([str(small_case), "--mapping", str(REFERENCE), "--out", str(out), "--optional", "E"]) == 0
    assert set(np.unique(read_map_png(out / "map.png")).tolist()) == {-2, -1}


def test_course_style_solution_runs_unmodified_and_matches_reference(small_case, tmp_path):
    assert main([str(small_case), "--mapping", str(COURSE_STYLE), "--out", str(tmp_path / "student")]) == 0
    assert main([str(small_case), "--mapping", str(REFERENCE), "--out", str(tmp_path / "reference")]) == 0
    for name in ("map.png", "inflated_map.png"):
        np.testing.assert_array_equal(
            read_map_png(tmp_path / "student" / name), read_map_png(tmp_path / "reference" / name)
        )


def test_submission_with_any_file_name_is_not_shadowed_by_the_stub(small_case, tmp_path):
    renamed = write_submission(tmp_path, REFERENCE.read_text(), name="mapping.py")
    module = load_submission(renamed)
    assert module.__file__ == str(renamed)
    mapping = make_mapping(module, radius=5)
    result = run_case(mapping, load_case(small_case), renamed)
    assert (result.grid_map.cells() == -2).any()


def test_map_given_to_update_map_is_the_course_gridmap(small_case, tmp_path):
    seen = []
    body = REFERENCE.read_text() + (
        "\nimport grid_map as course_grid_map\n"
        "_update = Mapping.update_map\n"
        "def _checked(self, grid_map, pose, scan):\n"
        "    assert isinstance(grid_map, course_grid_map.GridMap)\n"
        "    return _update(self, grid_map, pose, scan)\n"
        "Mapping.update_map = _checked\n"
    )
    path = write_submission(tmp_path, body)
    mapping = make_mapping(load_submission(path), radius=5)
    run_case(mapping, load_case(small_case), path, on_scan=lambda i, grid, update: seen.append((i, update.width)))
    assert [i for i, _ in seen] == [0, 1, 2]
    assert all(width > 0 for _, width in seen)


def test_messages_carry_the_log_fields(small_case, tmp_path):
    body = """
import json
from local.geometry_msgs import PoseStamped
from local.sensor_msgs import LaserScan
from local.map_msgs import OccupancyGridUpdate
SEEN = []
class Mapping:
    def __init__(self, unknown_space, free_space, c_space, occupied_space, radius, optional=None):
        pass
    def update_map(self, grid_map, pose, scan):
        assert isinstance(pose, PoseStamped) and isinstance(scan, LaserScan)
        SEEN.append((pose.header.frame_id, pose.pose.position.x, pose.pose.orientation.w, scan.header.frame_id,
                     scan.header.stamp.to_nsec(), scan.angle_increment, scan.range_min, list(scan.ranges)))
        return grid_map, OccupancyGridUpdate()
    def inflate_map(self, grid_map):
        return grid_map
"""
    path = write_submission(tmp_path, body)
    module = load_submission(path)
    run_case(make_mapping(module, radius=5), load_case(small_case), path)
    frame, x, w, scan_frame, stamp, increment, range_min, ranges = module.SEEN[1]
    assert (frame, x, scan_frame, stamp) == ("odom", 0.3, "base_scan", 202_000_000)
    assert w == pytest.approx(math.cos(0.2))
    assert (increment, range_min) == (float(f"{math.pi / 2:.12g}"), 0.12)
    assert ranges[0] == 2.0 and math.isnan(ranges[1])


BROKEN = {
    "raises_in_update_map": (
        "class Mapping:\n"
        "    def __init__(self, *args, **kwargs):\n"
        "        pass\n"
        "    def update_map(self, grid_map, pose, scan):\n"
        "        return self.helper(scan)\n"
        "    def helper(self, scan):\n"
        "        return scan.ranges[1000]\n",
        "update_map on scan 0 (line 1 of small.txt)",
        "IndexError: list index out of range",
    ),
    "returns_none": (
        "class Mapping:\n"
        "    def __init__(self, *args, **kwargs):\n"
        "        pass\n"
        "    def update_map(self, grid_map, pose, scan):\n"
        "        grid_map[0, 0] = 0\n",
        "update_map on scan 0",
        "update_map must return (grid_map, update), it returned None",
    ),
    "raises_in_init": (
        "class Mapping:\n    def __init__(self, *args, **kwargs):\n        raise ValueError('no radius for me')\n",
        "creating Mapping(...)",
        "ValueError: no radius for me",
    ),
    "raises_at_import": ("import nonexistent_module_for_test\n", "importing the submission", "ModuleNotFoundError"),
    "syntax_error": ("def broken(:\n", "importing the submission", "SyntaxError"),
    "no_mapping_class": ("x = 1\n", "importing the submission", "defines no class Mapping"),
    "writes_outside_the_map": (
        "from local.map_msgs import OccupancyGridUpdate\n"
        "class Mapping:\n"
        "    def __init__(self, *args, **kwargs):\n"
        "        pass\n"
        "    def update_map(self, grid_map, pose, scan):\n"
        "        grid_map[-1, 0] = 0\n"
        "        return grid_map, OccupancyGridUpdate()\n",
        "update_map on scan 0",
        "IndexError: cell (-1, 0) is outside the 300x300 map",
    ),
}


@pytest.mark.parametrize("name", sorted(BROKEN))
def test_broken_submission_shows_its_own_traceback(small_case, tmp_path, capsys, name):
    body, phase, message = BROKEN[name]
    path = write_submission(tmp_path, body, name=f"{name}.py")
    assert main([str(small_case), "--mapping", str(path), "--out", str(tmp_path / "out")]) == 1
    error = capsys.readouterr().err
    assert f"failed in {phase}" in error
    assert message in error
    assert "runner.py" not in error and "submission.py" not in error
    assert not (tmp_path / "out").exists()


def test_traceback_lists_the_students_lines(small_case, tmp_path, capsys):
    body, _, _ = BROKEN["raises_in_update_map"]
    path = write_submission(tmp_path, body)
    main([str(small_case), "--mapping", str(path), "--out", str(tmp_path / "out")])
    error = capsys.readouterr().err
    assert error.count(f'File "{path}"') == 2
    assert "return scan.ranges[1000]" in error


def test_bad_case_line_exits_2_naming_file_and_line(tmp_path, capsys):
    path = tmp_path / "bad.txt"
    path.write_text("1, 2, odom, 0, 0, 0, 0, 0, 0, 1\n")
    assert main([str(path), "--mapping", str(STUB)]) == 2
    assert f"{path}:1: missing ';'" in capsys.readouterr().err


def test_missing_mapping_file_exits_2(small_case, tmp_path, capsys):
    assert main([str(small_case), "--mapping", str(tmp_path / "nope.py")]) == 2
    assert "nope.py: no such file" in capsys.readouterr().err


def test_default_output_is_maps_slash_case_name(small_case, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([str(small_case), "--mapping", str(STUB)]) == 0
    assert sorted(p.name for p in (tmp_path / "maps" / "small").iterdir()) == [
        "inflated_map.png",
        "map.png",
        "replay.html",
    ]


def test_case_directory_params_reach_the_map(tmp_path):
    case = tmp_path / "tiny_map"
    case.mkdir()
    write_log(case / "case.txt", [make_record((0.0, 0.0), 0.0, [0.5, 0.5, 0.5, 0.5])])
    (case / "case.json").write_text(
        '{"width": 40, "height": 30, "resolution": 0.05, "origin_x": -1.0, "origin_y": -0.75}'
    )
    out = tmp_path / "out"
    assert main([str(case), "--mapping", str(REFERENCE), "--out", str(out)]) == 0
    cells = read_map_png(out / "map.png")
    assert cells.shape == (30, 40)
    robot = (int((0.0 + 1.0) / 0.05), int((0.0 + 0.75) / 0.05))
    hit = (int((0.5 + 1.0) / 0.05), robot[1])
    assert cells[robot[1], robot[0]] == 0
    assert cells[hit[1], hit[0]] == -2
    assert COLOURS[-2] == (255, 255, 0)

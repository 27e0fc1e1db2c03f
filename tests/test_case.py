"""Case directories and their map parameters."""

from __future__ import annotations

import json

import pytest

from conftest import make_record
from mapkit.core.case import COURSE_PARAMS, CaseError, MapParams, load_case, params_to_json
from mapkit.core.course_log import LogFormatError, write_log


def make_case_dir(tmp_path, params=None, description=None):
    case = tmp_path / "edge_case"
    case.mkdir()
    write_log(case / "case.txt", [make_record(line=1), make_record(line=2)])
    if params is not None:
        (case / "case.json").write_text(params if isinstance(params, str) else json.dumps(params))
    if description is not None:
        (case / "description.txt").write_text(description + "\n")
    return case


def test_case_dir_without_json_uses_course_params(tmp_path):
    case = load_case(make_case_dir(tmp_path))
    assert case.name == "edge_case"
    assert case.params == COURSE_PARAMS
    assert len(case.records) == 2


def test_case_dir_json_overrides_some_keys(tmp_path):
    case = load_case(make_case_dir(tmp_path, {"width": 120, "resolution": 0.05, "radius": 0}, "robot at the edge"))
    assert case.params == COURSE_PARAMS._replace(width=120, resolution=0.05, radius=0)
    assert case.description == "robot at the edge"


def test_params_to_json_round_trips(tmp_path):
    params = MapParams("map", 0.1, 50, 40, -2.5, -2.0, 0.5, 3)
    case = load_case(make_case_dir(tmp_path, params_to_json(params)))
    assert case.params == params


def test_bare_log_uses_course_params(tmp_path):
    path = tmp_path / "stage_9.txt"
    write_log(path, [make_record()])
    case = load_case(path)
    assert (case.name, case.params, len(case.records)) == ("stage_9", COURSE_PARAMS, 1)


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ('{"width": 10,', "case.json:1: not valid JSON"),
        ("[1, 2]", "expected a JSON object"),
        ({"size": 3}, "unknown key 'size'"),
        ({"width": 0}, "'width' must be a whole number >= 1"),
        ({"height": 2.5}, "'height' must be a whole number"),
        ({"radius": -1}, "'radius' must be a whole number >= 0"),
        ({"resolution": 0}, "'resolution' must be positive"),
        ({"origin_x": "left"}, "'origin_x' must be a finite number"),
        ({"origin_yaw": True}, "'origin_yaw' must be a finite number"),
        ({"frame_id": ""}, "'frame_id' must be a non-empty string"),
    ],
)
def test_bad_case_json_names_file_and_key(tmp_path, params, message):
    directory = make_case_dir(tmp_path, params)
    with pytest.raises(CaseError, match=r"case\.json") as caught:
        load_case(directory)
    assert message in str(caught.value)


def test_directory_without_log_is_not_a_case(tmp_path):
    with pytest.raises(CaseError, match=r"has no case\.txt"):
        load_case(tmp_path)


def test_missing_path_is_not_a_case(tmp_path):
    with pytest.raises(CaseError, match="no such case"):
        load_case(tmp_path / "nothing")


def test_bad_log_line_in_case_dir_names_the_log(tmp_path):
    directory = make_case_dir(tmp_path)
    with (directory / "case.txt").open("a") as log:
        log.write("garbage\n")
    with pytest.raises(LogFormatError, match=r"case.txt:3: missing ';'"):
        load_case(directory)

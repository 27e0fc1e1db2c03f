"""A case: a course log plus the parameters of the map it is drawn on.

A case is either a bare course log (``something.txt``, drawn on the
course's map) or a directory holding ``case.txt`` and, optionally,
``case.json`` with any of the keys of ``MapParams``; a missing key takes
the course's value. ``description.txt`` (one line) says what the case tests,
and ``expected/`` holds the reference's outputs (``mapkit.core.expected``).
A folder is a case folder when it holds ``case.txt`` (``is_case_folder``);
a suite is a folder of case folders (``case_folders``).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import NamedTuple

from mapkit.core.course_log import ScanRecord, parse_log
from mapkit.core.errors import CoreError
from mapkit.core.json_fields import finite_number, json_object, whole_number

__all__ = [
    "COURSE_PARAMS",
    "DESCRIPTION_NAME",
    "EXPECTED_DIR",
    "LOG_NAME",
    "PARAMS_NAME",
    "PUBLIC_SUITES",
    "Case",
    "CaseError",
    "MapParams",
    "case_folders",
    "find_case",
    "is_case_folder",
    "load_case",
    "params_to_json",
]

LOG_NAME = "case.txt"
PARAMS_NAME = "case.json"
DESCRIPTION_NAME = "description.txt"
EXPECTED_DIR = "expected"
PUBLIC_SUITES = ("public", "noise_public")  # where a case given by its name alone is looked for


class MapParams(NamedTuple):
    """The map a case is drawn on; ``radius`` is the inflation radius in cells."""

    frame_id: str
    resolution: float
    width: int
    height: int
    origin_x: float
    origin_y: float
    origin_yaw: float
    radius: int


COURSE_PARAMS = MapParams("odom", 0.025, 300, 300, -3.75, -3.75, 0.0, 5)


class CaseError(CoreError):
    """A case cannot be loaded; the message names the file and what to fix."""


class Case(NamedTuple):
    name: str
    path: Path
    params: MapParams
    records: list[ScanRecord]
    description: str


def is_case_folder(path: Path) -> bool:
    """True when ``path`` is a case folder: a directory holding ``case.txt``."""
    return path.is_dir() and (path / LOG_NAME).is_file()


def case_folders(suite: Path) -> list[Path]:
    """The case folders of the folder ``suite``, by name; none when it is no folder."""
    return sorted(path for path in suite.iterdir() if is_case_folder(path)) if suite.is_dir() else []


def load_case(path: str | os.PathLike[str]) -> Case:
    """Load a case directory or a bare course log.

    Raises ``CaseError`` (or ``LogFormatError`` for a bad log line) with the
    file, and where it applies the line or key, that is wrong.
    """
    path = Path(path)
    if path.is_dir():
        log = path / LOG_NAME
        if not log.is_file():
            raise CaseError(f"{path}: not a case directory: it has no {LOG_NAME}")
        params = read_params(path / PARAMS_NAME)
        description_file = path / DESCRIPTION_NAME
        description = description_file.read_text(encoding="utf-8").strip() if description_file.is_file() else ""
        return Case(path.name, path, params, parse_log(log), description)
    if path.is_file():
        return Case(path.stem, path, COURSE_PARAMS, parse_log(path), "")
    raise CaseError(f"{path}: no such case (give a course log .txt or a case directory)")


def find_case(given: str | os.PathLike[str], testcases: str | os.PathLike[str] = "testcases") -> Path:
    """The case ``given`` names: a path, or the name of a public case (``square_room``).

    Raises ``CaseError`` for neither, listing the public cases there are.
    """
    path = Path(given)
    if path.exists() or len(path.parts) != 1:
        return path
    suites = [Path(testcases) / suite for suite in PUBLIC_SUITES]
    for suite in suites:
        if is_case_folder(suite / path):
            return suite / path
    names = sorted(folder.name for suite in suites for folder in case_folders(suite))
    listed = ", ".join(names) if names else f"none in {', '.join(map(str, suites))}"
    raise CaseError(f"{given}: no such case; the public cases are: {listed} (or give a case directory or a .txt log)")


def read_params(path: Path) -> MapParams:
    """Read a ``case.json``; a missing file or key means the course's value."""
    if not path.is_file():
        return COURSE_PARAMS
    raw = json_object(path.read_text(encoding="utf-8"), str(path), CaseError, "a JSON object of map parameters")
    unknown = sorted(set(raw) - set(MapParams._fields))
    if unknown:
        raise CaseError(f"{path}: unknown key {unknown[0]!r}; the keys are {', '.join(MapParams._fields)}")
    values = COURSE_PARAMS._asdict()
    for key, value in raw.items():
        values[key] = _check_param(path, key, value)
    return MapParams(**values)


def _check_param(path: Path, key: str, value: object) -> object:
    if key == "frame_id":
        if not isinstance(value, str) or not value:
            raise CaseError(f"{path}: 'frame_id' must be a non-empty string, not {value!r}")
        return value
    if key in ("width", "height", "radius"):
        return whole_number(value, f"{path}: {key!r}", CaseError, minimum=0 if key == "radius" else 1)
    value = finite_number(value, f"{path}: {key!r}", CaseError)
    if key == "resolution" and value <= 0:
        raise CaseError(f"{path}: 'resolution' must be positive, not {value!r}")
    return float(value)


def params_to_json(params: MapParams) -> str:
    """The ``case.json`` text for ``params``, keys in their documented order."""
    return json.dumps(params._asdict(), indent=2) + "\n"

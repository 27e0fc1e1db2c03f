"""A map_server map (a YAML file and its image) read as nav2's map_server reads it.

The YAML's keys, as nav2 requires them: ``image`` (a path relative to the
YAML's folder, or absolute), ``resolution`` (metres per pixel),
``origin: [x, y, yaw]`` (the pose of the image's lower-left corner),
``occupied_thresh``, ``free_thresh``, ``negate`` (0/1 or true/false) and,
optionally, ``mode`` (``trinary``, the default, ``scale`` or ``raw``).
Other keys are ignored, as nav2 ignores them. The image becomes cells by
``mapping_assignment.nav2_map.occupancy_from_image``.

Errors name the file and the key::

    lab.yaml: origin: expected [x, y, yaw], got a list of 2
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import yaml

from mapping_assignment.nav2_map import MAP_MODES, MapFileError, MapMode, occupancy_from_image

__all__ = ["MapServerMap", "MapYaml", "load_map_server_map", "read_map_yaml"]


class MapYaml(NamedTuple):
    image: Path
    resolution: float
    origin: tuple[float, float, float]  # x, y, yaw
    mode: MapMode
    negate: bool
    occupied_thresh: float
    free_thresh: float


class MapServerMap(NamedTuple):
    """The OccupancyGrid map_server would publish: ``cells[y, x]``, row 0 at the bottom, ROS's values."""

    cells: np.ndarray  # int8
    resolution: float
    origin: tuple[float, float, float]
    source: Path  # the YAML file


def read_map_yaml(path: str | os.PathLike[str]) -> MapYaml:
    """Read and check a map_server YAML; raises ``MapFileError`` naming the file and the key."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MapFileError(f"{path}: no such map file") from None
    except UnicodeDecodeError as err:
        raise MapFileError(f"{path}: not a text file ({err.reason} at byte {err.start})") from None
    except OSError as err:
        raise MapFileError(f"{path}: cannot be read: {err.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"{path}:{mark.line + 1}" if mark is not None else str(path)
        raise MapFileError(f"{where}: not valid YAML: {getattr(err, 'problem', None) or err}") from None
    if not isinstance(data, dict):
        raise MapFileError(f"{path}: expected a map of keys (image, resolution, origin, ...), got {_kind(data)}")
    for key in ("image", "resolution", "origin", "occupied_thresh", "free_thresh", "negate"):
        if key not in data:
            raise MapFileError(f"{path}: {key}: missing; map_server needs it")
    image = data["image"]
    if not isinstance(image, str) or not image:
        raise MapFileError(f"{path}: image: expected the image's file name, got {_kind(image)}")
    resolution = _number(path, "resolution", data["resolution"])
    if resolution <= 0:
        raise MapFileError(f"{path}: resolution: must be positive, got {resolution}")
    origin = data["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise MapFileError(f"{path}: origin: expected [x, y, yaw], got {_kind(origin)}")
    x, y, yaw = (_number(path, f"origin[{index}]", value) for index, value in enumerate(origin))
    mode = data.get("mode", "trinary")
    if mode not in MAP_MODES:
        raise MapFileError(f"{path}: mode: expected one of {', '.join(MAP_MODES)}, got {_kind(mode)}")
    negate = data["negate"]
    if negate not in (0, 1):  # True and False are 1 and 0
        raise MapFileError(f"{path}: negate: expected 0 or 1, got {_kind(negate)}")
    occupied = _number(path, "occupied_thresh", data["occupied_thresh"])
    free = _number(path, "free_thresh", data["free_thresh"])
    if not 0 <= free < occupied <= 1:
        raise MapFileError(
            f"{path}: free_thresh {free} and occupied_thresh {occupied} must have 0 <= free < occupied <= 1"
        )
    image_path = Path(image) if Path(image).is_absolute() else path.parent / image
    return MapYaml(image_path, resolution, (x, y, yaw), mode, bool(negate), occupied, free)


def load_map_server_map(path: str | os.PathLike[str]) -> MapServerMap:
    """The map a map_server YAML describes; raises ``MapFileError`` naming the file and what is wrong."""
    described = read_map_yaml(path)
    cells = occupancy_from_image(
        described.image, described.mode, described.negate, described.occupied_thresh, described.free_thresh
    )
    return MapServerMap(cells, described.resolution, described.origin, Path(path))


def _number(path: Path, key: str, value: Any) -> float:
    if isinstance(value, str):
        # YAML 1.1 (PyYAML) reads 1e-05 as text, where map_server's YAML 1.2 reader reads a number.
        try:
            value = float(value)
        except ValueError:
            pass
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise MapFileError(f"{path}: {key}: expected a finite number, got {_kind(value)}")
    return float(value)


def _kind(value: Any) -> str:
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a map of keys"
    return repr(value)

"""Maps as nav2's map_saver_cli writes them and nav2's map_server reads them: a YAML file and an image.

``save_map`` writes ``PREFIX.pgm`` and ``PREFIX.yaml`` as
``ros2 run nav2_map_server map_saver_cli -f PREFIX`` does in its default,
trinary mode. Each cell is first put in ROS's values (``ros_cells``), then
becomes a pixel by nav2's rule: unknown (any value outside 0..100) 205,
a value up to 25 (nav2's default free threshold, in percent) free 254, a
value of 65 or more (its occupied threshold) occupied 0, anything between
unknown. So C-space, 99 in ROS's values, is occupied, as a planner must
treat it. Image row 0 is the top of the map (its last row of cells); the
image is an 8-bit binary PGM.

The YAML holds ``image`` (the image's file name), ``mode: trinary``,
``resolution``, ``origin: [x, y, yaw]`` (the pose of the lower-left corner
of cell (0, 0)), ``negate: 0``, ``occupied_thresh: 0.65`` and
``free_thresh: 0.196``. That last one is what nav2's map_saver writes for a
trinary map since 2025 (and ROS 1's map_saver always did), where older nav2
releases wrote 0.25: map_server reads a pixel p as the occupancy
``1 - p / 255``, so unknown's 205 is 0.196..., which a threshold of 0.25
would load as free space. Numbers are written in the fewest digits that
read back the same (nav2 writes three significant digits, the same text
for the course's maps).

``occupancy_from_image`` is the other way, map_server's rule for each of
its three modes; ``scripts.simulate.map_server`` reads the YAML around it.

>>> import numpy as np
>>> cells = np.array([[0, -2], [-1, -128]], dtype=np.int8)  # [y, x]: row 0 is the bottom
>>> trinary_pixels(cells).tolist()  # top row first: unknown, C-space; then free, occupied
[[205, 0], [254, 0]]
>>> print(map_yaml_text("map.pgm", 0.025, (-3.75, -3.75, 0.0)), end="")
image: map.pgm
mode: trinary
resolution: 0.025
origin: [-3.75, -3.75, 0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Literal, NamedTuple, get_args

import numpy as np
from PIL import Image, UnidentifiedImageError

from mapkit.core.atomic_write import write_bytes_atomically, write_text_atomically

from .errors import AssignmentError
from .ros_cells import ROS_FREE, ROS_OCCUPIED, ROS_UNKNOWN, to_ros_values

__all__ = [
    "INFLATED_SUFFIX",
    "MAP_MODES",
    "OCCUPIED_THRESH",
    "PIXEL_FREE",
    "PIXEL_OCCUPIED",
    "PIXEL_UNKNOWN",
    "YAML_FREE_THRESH",
    "MapFileError",
    "MapFiles",
    "MapMode",
    "map_yaml_text",
    "occupancy_from_image",
    "pgm_bytes",
    "save_map",
    "save_run_maps",
    "trinary_pixels",
    "yaml_number",
]

PIXEL_OCCUPIED, PIXEL_FREE, PIXEL_UNKNOWN = 0, 254, 205
OCCUPIED_THRESH = 0.65
# map_saver_cli's default thresholds for sorting cells into the three pixels (its parameters, in percent)...
_SAVE_OCCUPIED_PERCENT, _SAVE_FREE_PERCENT = 65, 25
# ... and the free threshold it writes for map_server, which must lie between free's and unknown's pixels.
YAML_FREE_THRESH = 0.196
INFLATED_SUFFIX = "_inflated"  # --save-map PREFIX writes the inflated map as PREFIX_inflated.*

MapMode = Literal["trinary", "scale", "raw"]
MAP_MODES: tuple[MapMode, ...] = get_args(MapMode)


class MapFileError(AssignmentError, ValueError):
    """A map's image cannot be read; the message names the file."""


class MapFiles(NamedTuple):
    image: Path
    yaml: Path


def trinary_pixels(cells: np.ndarray) -> np.ndarray:
    """The trinary image (uint8, row 0 at the top) of course-valued ``cells`` indexed ``[y, x]``."""
    ros = to_ros_values(cells).astype(np.int16)
    pixels = np.full(ros.shape, PIXEL_UNKNOWN, dtype=np.uint8)
    known = (ros >= 0) & (ros <= 100)
    pixels[known & (ros <= _SAVE_FREE_PERCENT)] = PIXEL_FREE
    pixels[known & (ros >= _SAVE_OCCUPIED_PERCENT)] = PIXEL_OCCUPIED
    top_first: np.ndarray = pixels[::-1].copy()
    return top_first


def pgm_bytes(pixels: np.ndarray) -> bytes:
    """An 8-bit binary (P5) PGM of ``pixels`` (uint8, row 0 at the top).

    >>> pgm_bytes(np.array([[0, 254, 205]], dtype=np.uint8))
    b'P5\\n3 1\\n255\\n\\x00\\xfe\\xcd'
    """
    height, width = pixels.shape
    return f"P5\n{width} {height}\n255\n".encode("ascii") + np.ascontiguousarray(pixels, dtype=np.uint8).tobytes()


def yaml_number(value: float) -> str:
    """``value`` in the fewest digits that read back as the same float, never in exponent form.

    >>> [yaml_number(v) for v in (0.025, -3.75, 0.0, 300.0, 0.1 + 0.2)]
    ['0.025', '-3.75', '0', '300', '0.30000000000000004']
    """
    if not math.isfinite(value):
        raise ValueError(f"a map's numbers must be finite, not {value!r}")
    return np.format_float_positional(float(value), trim="-")


def map_yaml_text(image_name: str, resolution: float, origin: tuple[float, float, float]) -> str:
    """The map_server YAML of a trinary map whose image file is ``image_name``; ``origin`` is x, y, yaw."""
    x, y, yaw = origin
    return (
        f"image: {image_name}\n"
        "mode: trinary\n"
        f"resolution: {yaml_number(resolution)}\n"
        f"origin: [{yaml_number(x)}, {yaml_number(y)}, {yaml_number(yaw)}]\n"
        "negate: 0\n"
        f"occupied_thresh: {yaml_number(OCCUPIED_THRESH)}\n"
        f"free_thresh: {yaml_number(YAML_FREE_THRESH)}\n"
    )


def save_map(
    prefix: str | os.PathLike[str], cells: np.ndarray, resolution: float, origin: tuple[float, float, float]
) -> MapFiles:
    """Write ``PREFIX.pgm`` and ``PREFIX.yaml`` for course-valued ``cells`` (``[y, x]``), each atomically."""
    prefix = Path(prefix)
    files = MapFiles(prefix.with_name(prefix.name + ".pgm"), prefix.with_name(prefix.name + ".yaml"))
    # Both are built before either is written, so a bad number leaves no half pair behind.
    text = map_yaml_text(files.image.name, resolution, origin)
    image = pgm_bytes(trinary_pixels(cells))
    write_bytes_atomically(files.image, image)
    write_text_atomically(files.yaml, text)
    return files


def save_run_maps(
    prefix: str | os.PathLike[str],
    cells: np.ndarray,
    inflated: np.ndarray,
    resolution: float,
    origin: tuple[float, float, float],
) -> tuple[MapFiles, MapFiles]:
    """The map as ``PREFIX.*`` and the inflated map as ``PREFIX_inflated.*``."""
    prefix = Path(prefix)
    return (
        save_map(prefix, cells, resolution, origin),
        save_map(prefix.with_name(prefix.name + INFLATED_SUFFIX), inflated, resolution, origin),
    )


def occupancy_from_image(
    path: str | os.PathLike[str], mode: MapMode, negate: bool, occupied_thresh: float, free_thresh: float
) -> np.ndarray:
    """The OccupancyGrid cells (int8, ``[y, x]``, row 0 at the bottom) map_server makes of the image at ``path``.

    A pixel's shade is the mean of its red, green and blue (and, in trinary
    mode, its alpha) over 255; its occupancy is ``1 - shade`` (``shade``
    with ``negate``). Trinary: occupied 100 above ``occupied_thresh``, free
    0 below ``free_thresh``, else unknown -1. Scale: the same, but a
    transparent pixel is unknown and one between the thresholds is scaled
    to 0..100. Raw: the value ``shade * 255`` itself where it is 0..100,
    else unknown.
    """
    path = Path(path)
    try:
        with Image.open(path) as picture:
            has_alpha = picture.mode in ("RGBA", "LA", "PA") or "transparency" in picture.info
            rgba = np.asarray(picture.convert("RGBA"), dtype=np.float64)
    except FileNotFoundError:
        raise MapFileError(f"{path}: no such image") from None
    except (UnidentifiedImageError, OSError) as err:
        raise MapFileError(f"{path}: cannot be read as an image: {err}") from None
    colour = rgba[..., :3].sum(axis=2)
    alpha = rgba[..., 3]
    if mode == "trinary" and has_alpha:
        shade = (colour + alpha) / 4 / 255
    else:
        shade = colour / 3 / 255
    occupancy = shade if negate else 1.0 - shade
    if mode == "raw":
        value = np.round(shade * 255)
        cells = np.where((value >= ROS_FREE) & (value <= ROS_OCCUPIED), value, ROS_UNKNOWN)
    else:
        cells = np.full(shade.shape, ROS_UNKNOWN, dtype=np.float64)
        if mode == "scale":
            between = (occupancy - free_thresh) / (occupied_thresh - free_thresh) * 100.0
            cells = np.rint(between)
        cells = np.where(occupancy < free_thresh, ROS_FREE, cells)
        cells = np.where(occupancy > occupied_thresh, ROS_OCCUPIED, cells)
        if mode == "scale":
            cells = np.where(alpha < 255, ROS_UNKNOWN, cells)
    bottom_first: np.ndarray = cells.astype(np.int8)[::-1].copy()
    return bottom_first

"""nav2 map files: --save-map writes map_saver_cli's trinary PGM + YAML, and a simulator world reads them back."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from mapkit.core.cells import C_SPACE, FREE, OCCUPIED, UNKNOWN
from mapping_assignment.nav2_map import (
    PIXEL_FREE,
    PIXEL_OCCUPIED,
    PIXEL_UNKNOWN,
    occupancy_from_image,
    save_map,
    save_run_maps,
)
from mapping_assignment.ros_cells import to_ros_values
from scripts.simulate import ScanConfig, ScriptedPath, WorldError, load_world, simulate
from scripts.simulate.cli import main as simulate_main
from scripts.simulate.map_server import load_map_server_map
from scripts.simulate.raycast import beam_directions

# Three columns, two rows, [y, x]: row 0 is the bottom of the map.
HAND_BUILT = np.array([[FREE, OCCUPIED, UNKNOWN], [C_SPACE, FREE, OCCUPIED]], dtype=np.int8)


def test_hand_built_grid_gives_known_pixels_and_yaml(tmp_path: Path) -> None:
    files = save_map(tmp_path / "lab", HAND_BUILT, 0.05, (-1.5, 2.25, 0.0))
    assert files == (tmp_path / "lab.pgm", tmp_path / "lab.yaml")
    # The top row of the image is the map's last row: C-space (occupied), free, occupied; then free, occupied, unknown.
    assert files.image.read_bytes() == b"P5\n3 2\n255\n" + bytes([0, 254, 0, 254, 0, 205])
    assert files.yaml.read_text(encoding="utf-8") == (
        "image: lab.pgm\n"
        "mode: trinary\n"
        "resolution: 0.05\n"
        "origin: [-1.5, 2.25, 0]\n"
        "negate: 0\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.196\n"
    )
    with Image.open(files.image) as picture:  # an ordinary 8-bit grey PGM to any image reader
        assert picture.mode == "L" and np.asarray(picture).tolist() == [[0, 254, 0], [254, 0, 205]]


def test_yaml_keeps_every_digit_of_an_origin_and_its_yaw(tmp_path: Path) -> None:
    files = save_map(tmp_path / "map", HAND_BUILT, 0.025, (-3.7625, 0.1 + 0.2, 0.5))
    assert "origin: [-3.7625, 0.30000000000000004, 0.5]\n" in files.yaml.read_text(encoding="utf-8")
    assert load_map_server_map(files.yaml).origin == (-3.7625, 0.1 + 0.2, 0.5)


def test_save_then_load_gives_the_same_grid(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    cells = rng.choice(np.array([UNKNOWN, FREE, OCCUPIED], dtype=np.int8), size=(13, 17))
    files = save_map(tmp_path / "round", cells, 0.05, (-0.4, 1.2, 0.0))
    loaded = load_map_server_map(files.yaml)
    assert loaded.cells.dtype == np.int8 and loaded.cells.shape == (13, 17)
    assert np.array_equal(loaded.cells, to_ros_values(cells))
    assert (loaded.resolution, loaded.origin) == (0.05, (-0.4, 1.2, 0.0))


def test_inflated_pair_has_c_space_as_occupied(tmp_path: Path) -> None:
    plain, grown = save_run_maps(tmp_path / "map", HAND_BUILT, HAND_BUILT, 0.05, (0.0, 0.0, 0.0))
    assert (grown.image.name, grown.yaml.name) == ("map_inflated.pgm", "map_inflated.yaml")
    assert "image: map_inflated.pgm\n" in grown.yaml.read_text(encoding="utf-8")
    loaded = load_map_server_map(grown.yaml).cells
    assert loaded[1, 0] == 100  # C-space, 99 in ROS's values, is above the occupied threshold
    assert plain.image.read_bytes() == grown.image.read_bytes()


def test_free_threshold_keeps_unknown_unknown_where_025_would_free_it(tmp_path: Path) -> None:
    files = save_map(tmp_path / "map", np.array([[UNKNOWN, FREE]], dtype=np.int8), 0.05, (0.0, 0.0, 0.0))
    assert occupancy_from_image(files.image, "trinary", False, 0.65, 0.196).tolist() == [[-1, 0]]
    # The threshold older map_savers wrote: map_server would read unknown's 205 as free space.
    assert occupancy_from_image(files.image, "trinary", False, 0.65, 0.25).tolist() == [[0, 0]]


def test_scale_raw_and_negate_modes_read_as_map_server_reads_them(tmp_path: Path) -> None:
    image = tmp_path / "grey.png"
    Image.fromarray(np.array([[0, 100, 128, 254]], dtype=np.uint8)).save(image)
    assert occupancy_from_image(image, "trinary", False, 0.65, 0.196).tolist() == [[100, -1, -1, 0]]
    assert occupancy_from_image(image, "trinary", True, 0.65, 0.196).tolist() == [[0, -1, -1, 100]]
    # scale: (occupancy - free) / (occupied - free) in percent between the thresholds.
    assert occupancy_from_image(image, "scale", False, 0.65, 0.25).tolist() == [[100, 89, 62, 0]]
    assert occupancy_from_image(image, "raw", False, 0.65, 0.25).tolist() == [[0, 100, -1, -1]]


def write_map_yaml(folder: Path, text: str, name: str = "map.yaml") -> Path:
    Image.fromarray(np.full((4, 4), PIXEL_FREE, dtype=np.uint8)).save(folder / "map.png")
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


GOOD_YAML = "image: map.png\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("origin: [0, 0, 0]", "origin: [0, 0]"), "origin: expected [x, y, yaw], got a list of 2"),
        (("resolution: 0.1", "resolution: -1"), "resolution: must be positive, got -1.0"),
        (("negate: 0\n", ""), "negate: missing; map_server needs it"),
        (("image: map.png", "image: gone.png"), "gone.png: no such image"),
        (("free_thresh: 0.196", "free_thresh: 0.9"), "must have 0 <= free < occupied <= 1"),
        (("image: map.png", "image: [map.png"), "map.yaml:2: not valid YAML"),
        (("image: map.png\n", "image: map.png\nmode: bayesian\n"), "mode: expected one of trinary, scale, raw"),
    ],
)
def test_map_yaml_errors_name_the_file_and_key(tmp_path: Path, change: tuple[str, str], message: str) -> None:
    path = write_map_yaml(tmp_path, GOOD_YAML.replace(*change))
    with pytest.raises(WorldError) as caught:
        load_world(path)
    assert str(caught.value).startswith(str(path) if "no such image" not in message else str(tmp_path))
    assert message in str(caught.value)


def test_map_yaml_with_an_empty_map_is_no_world(tmp_path: Path) -> None:
    with pytest.raises(WorldError, match="the map has no occupied cell"):
        load_world(write_map_yaml(tmp_path, GOOD_YAML))


def room(size: int = 40) -> np.ndarray:
    """Course-valued cells: a square room with a one-cell wall, a pillar, and unknown outside."""
    cells = np.full((size + 8, size + 8), UNKNOWN, dtype=np.int8)
    cells[4 : size + 4, 4 : size + 4] = OCCUPIED
    cells[5 : size + 3, 5 : size + 3] = FREE
    cells[14:18, 26:31] = OCCUPIED
    return cells


def _cell(cells: np.ndarray, resolution: float, origin: tuple[float, float, float], x: float, y: float) -> int:
    dx, dy = x - origin[0], y - origin[1]
    cos, sin = math.cos(origin[2]), math.sin(origin[2])
    column = math.floor((cos * dx + sin * dy) / resolution)
    row = math.floor((-sin * dx + cos * dy) / resolution)
    return int(cells[row, column])


@pytest.mark.parametrize("yaw", [0.0, 0.4], ids=["axis-aligned", "turned-origin"])
def test_saved_map_as_world_simulates_scans_ending_on_its_occupied_cells(tmp_path: Path, yaw: float) -> None:
    cells, resolution, origin = room(), 0.05, (-1.2, -0.9, yaw)
    files = save_map(tmp_path / "room", cells, resolution, origin)
    world = load_world(files.yaml)
    assert world.name == "room" and world.trajectory is None
    hits = 0
    for dx, dy, heading in [(1.0, 1.0, 0.0), (0.5, 1.4, 1.0), (1.4, 0.4, -2.5)]:
        x = origin[0] + math.cos(yaw) * dx - math.sin(yaw) * dy
        y = origin[1] + math.sin(yaw) * dx + math.cos(yaw) * dy
        still = ScriptedPath(((0.0, x, y, heading), (0.3, x, y, heading)))
        recording = simulate(world, still, ScanConfig(beams=180), seed=1, duration=0.3)
        assert recording.scans
        for scan in recording.scans:
            angles = heading + scan.angle_min + scan.angle_increment * np.arange(len(scan.ranges))
            for (ux, uy), distance in zip(beam_directions(angles), scan.ranges.astype(float), strict=True):
                assert math.isfinite(distance), "the room is closed: every beam hits a wall"
                hits += 1
                beyond = _cell(cells, resolution, origin, x + ux * (distance + 1e-4), y + uy * (distance + 1e-4))
                short = _cell(cells, resolution, origin, x + ux * (distance - 1e-4), y + uy * (distance - 1e-4))
                assert (beyond, short) == (OCCUPIED, FREE)
    assert hits >= 3 * 180


def test_simulator_cli_runs_in_a_saved_map(tmp_path: Path) -> None:
    files = save_map(tmp_path / "room", room(), 0.05, (-1.2, -0.9, 0.0))
    log = tmp_path / "run.txt"
    assert simulate_main([str(files.yaml), "-o", str(log), "--waypoints=-0.5,-0.3 0.3,0.4", "--duration", "2"]) == 0
    lines = log.read_text(encoding="utf-8").splitlines()
    assert len(lines) >= 15 and "inf" not in lines[0].split("[")[1]


def test_png_map_with_pixels_of_each_kind_loads(tmp_path: Path) -> None:
    pixels = np.array([[PIXEL_OCCUPIED, PIXEL_UNKNOWN], [PIXEL_FREE, PIXEL_OCCUPIED]], dtype=np.uint8)
    Image.fromarray(pixels).save(tmp_path / "map.png")
    path = tmp_path / "map.yaml"
    path.write_text(GOOD_YAML.replace("negate: 0", "negate: false\nmode: trinary"), encoding="utf-8")
    assert load_map_server_map(path).cells.tolist() == [[0, 100], [100, -1]]
    assert len(load_world(path).segments) > 0

"""The course's graded cases, as specifications: world, seed, map and laser of each (``CASES``).

``scripts.make_testcases`` makes a case folder of each; the procedural
worlds of a new term (``scripts.procedural``) are drawn as ``CaseSpec`` too.
"""

from __future__ import annotations

import math
from typing import Literal, NamedTuple

from mapkit.core.case import COURSE_PARAMS, MapParams
from scripts.recording import ScanSample
from scripts.simulate import ScanConfig

__all__ = ["CASES", "CaseSpec", "Suite", "odd_range_values"]

Suite = Literal["public", "hidden"]


class CaseSpec(NamedTuple):
    """How one graded case is made."""

    name: str
    suite: Suite
    description: str
    world: str  # a ready world of scripts/worlds
    seed: int
    params: MapParams = COURSE_PARAMS
    scan: ScanConfig = ScanConfig()
    waypoints: tuple[tuple[float, float], ...] | None = None  # None: the world's own trajectory
    laps: int = 1  # the waypoints driven this many times
    duration: float | None = None  # seconds; None: until the trajectory ends
    odd_ranges: float = 0.0  # share of beams replaced by the edge values of ``odd_range_values``


def odd_range_values(scan: ScanSample) -> tuple[float, ...]:
    """Readings every solution must skip: no return, too short, on the limits, zero."""
    range_min, range_max = float(scan.range_min), float(scan.range_max)
    return (0.0, range_min / 2, range_min, range_max, math.inf, math.nan)


CASES: tuple[CaseSpec, ...] = (
    CaseSpec(
        "square_room",
        "public",
        "The course's setting: a square room, one loop along the walls, the course's map and laser.",
        "square_room",
        seed=1,
    ),
    CaseSpec(
        "corridor_past_the_map_edge",
        "public",
        "The map is a window on a corridor: the robot drives in past the left edge and out past the right, "
        "and beams end on and cross all four edges (bounds checks).",
        "corridor",
        seed=2,
        params=COURSE_PARAMS._replace(origin_x=-2.5, origin_y=-1.0, width=200, height=120),
    ),
    CaseSpec(
        "odd_ranges_half_turn",
        "public",
        "A 180-degree laser from -90 degrees with inf, nan, 0, too-short and exactly range_min/range_max readings.",
        "office",
        seed=3,
        scan=ScanConfig(beams=181, angle_min=-math.pi / 2, angle_max=math.pi / 2, dropout=0.02, nan_rate=0.02),
        odd_ranges=0.05,
        duration=60.0,
    ),
    CaseSpec(
        "coarse_map_thin_walls",
        "public",
        "Thin partitions and revisits on a 0.05 m, 140x130-cell map with its origin off-centre and radius 3.",
        "cluttered_lab",
        seed=4,
        params=MapParams("odom", 0.05, 140, 130, -3.6, -3.3, 0.0, 3),
        scan=ScanConfig(noise=0.01),
    ),
    CaseSpec(
        "long_office_tour",
        "hidden",
        "A long run: the office tour twice, over 1500 scans, with a little range noise.",
        "office",
        seed=11,
        scan=ScanConfig(noise=0.005),
        laps=2,
    ),
    CaseSpec(
        "robot_leaves_the_map",
        "hidden",
        "The map covers a corner of the room only: the robot itself drives out of the map; odd readings too.",
        "square_room",
        seed=12,
        params=COURSE_PARAMS._replace(origin_x=-0.6, origin_y=-0.4, width=160, height=150),
        odd_ranges=0.03,
    ),
    CaseSpec(
        "fine_map_wide_radius",
        "hidden",
        "A 0.02 m, 380x360-cell map with radius 8 and a 180-beam laser in the cluttered lab.",
        "cluttered_lab",
        seed=13,
        params=MapParams("odom", 0.02, 380, 360, -3.5, -3.4, 0.0, 8),
        scan=ScanConfig(beams=180, noise=0.01, dropout=0.01),
        duration=60.0,
    ),
    CaseSpec(
        "rear_laser_revisits",
        "hidden",
        "A laser from -2.0 to 1.0 rad, corridor there and back: free beams cross cells that were walls.",
        "corridor",
        seed=14,
        scan=ScanConfig(beams=120, angle_min=-2.0, angle_max=1.0, noise=0.02, nan_rate=0.01),
        odd_ranges=0.02,
    ),
)

"""Candidate hidden cases: a procedural world, a map window on it, a laser and a run, all from (seed, index).

``draw_candidate(seed, index)`` is a pure function of its arguments: the
kind of world and the laser model cycle with the index (in an order the
seed shuffles), everything else is drawn from ``numpy.random.default_rng
([seed, index])``. It checks what it can before anything is simulated (the
world file is valid, the robot keeps clear of every obstacle) and returns
a ``Refusal`` saying why when the draw is unfit; ``edge_coverage`` then
checks the recorded run itself.

Half the candidates are exact runs: a laser without range noise in a
world whose walls lie on cell boundaries (as the course's own square room
does), where beam ends fall within float32 rounding of a boundary. Only
such runs show a bearing that is off by a rounding error
(``increment_from_angle_max``); the noisy half shows how a solution copes
with ranges that scatter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from mapkit.core.case import Case, MapParams
from scripts.case_specs import CaseSpec
from scripts.simulate import ScanConfig, World, plan_motion, world_from_json
from scripts.simulate.scan_model import COURSE_ANGLE_MAX, scan_header
from scripts.simulate.trajectory import Motion, TrajectoryError

from .kinds import KIND_TITLES, draw_kind
from .layout import point_segment_distances

__all__ = [
    "LASERS",
    "RESOLUTIONS",
    "Candidate",
    "EdgeCoverage",
    "Refusal",
    "draw_candidate",
    "edge_coverage",
    "robot_clearance",
]

RESOLUTIONS = (0.02, 0.025, 0.04, 0.05)
LASERS = ("full_turn", "half_turn", "odd_beams", "rear_laser")
KIND_NAMES = {"room": "pillared_room", "corridor": "niche_corridor", "bend": "corridor_bend", "office": "office_rooms"}
ROBOT_CLEARANCE = 0.18  # metres from the robot's centre to anything: a TurtleBot3 Burger is 0.105 m in radius
WINDOW_METRES = (2.5, 4.5)  # a window the robot can tour past every edge of in 90 s at 0.22 m/s
ODD_RANGES = (0.01, 0.04)  # share of beams replaced by inf, nan, 0, too short, range_min, range_max exactly
EDGE_NAMES = ("left", "bottom", "right", "top")


# Dataclasses, not NamedTuples: a field named ``index`` would hide tuple.index, and neither is used as a tuple.
@dataclass(frozen=True)
class Refusal:
    index: int
    name: str
    reason: str


@dataclass(frozen=True)
class Candidate:
    index: int
    kind: str
    laser: str
    world: dict[str, Any]  # the world file's JSON, trajectory included
    spec: CaseSpec  # its ``world`` is filled in when the world file is written (``with_world_file``)

    @property
    def name(self) -> str:
        return self.spec.name

    def with_world_file(self, path: Path) -> CaseSpec:
        return self.spec._replace(world=str(path))


def cycle_order(seed: int) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The order kinds and lasers take turns in for ``seed``, so the first cases differ in both."""
    rng = np.random.default_rng([seed])
    kinds = tuple(sorted(KIND_NAMES)[i] for i in rng.permutation(len(KIND_NAMES)))
    lasers = tuple(LASERS[i] for i in rng.permutation(len(LASERS)))
    return kinds, lasers


def increment_slip(scan: ScanConfig) -> float:
    """How far (radians) the last beam moves when its bearing steps by (angle_max - angle_min) / (beams - 1).

    The scan's float32 ``angle_increment`` differs from that step by a rounding
    error; a laser with a larger one gives the catalogue's
    ``increment_from_angle_max`` more beams that land in another cell.
    """
    header = scan_header(scan)
    return abs((scan.beams - 1) * header.angle_increment - (header.angle_max - header.angle_min))


def draw_laser(model: str, rng: np.random.Generator, exact: bool) -> ScanConfig:
    """A laser of ``model`` with dropouts and nan, and a little range noise unless ``exact``."""
    noise, dropout, nan_rate = (round(float(v), 4) for v in rng.uniform(0.0, [0.015, 0.02, 0.015]))
    noise = 0.0 if exact else noise
    options: dict[str, Any] = {"noise": noise, "dropout": dropout, "nan_rate": nan_rate}
    # Beam counts whose float32 increment slips the most (increment_slip) for these angle ranges.
    if model == "full_turn":
        beams = int(rng.choice([200, 353, 390]))
        return ScanConfig(beams=beams, angle_min=0.0, angle_max=COURSE_ANGLE_MAX, **options)
    if model == "half_turn":
        beams = int(rng.choice([191, 339, 381]))
        return ScanConfig(beams=beams, angle_min=-math.pi / 2, angle_max=math.pi / 2, **options)
    if model == "odd_beams":
        beams = int(rng.choice([135, 191, 381]))
        return ScanConfig(beams=beams, angle_min=-math.pi, angle_max=math.pi, **options)
    lasers = []
    for _ in range(10):
        beams = int(rng.choice([121, 150, 199, 240]))
        if rng.random() < 0.5:
            start, end = -float(rng.uniform(1.6, 2.4)), float(rng.uniform(0.7, 1.3))  # looking back over a shoulder
        else:
            start = math.pi - float(rng.uniform(0.0, 0.4))  # a laser facing backwards
            end = start + float(rng.uniform(2.5, 4.0))
        lasers.append(ScanConfig(beams=beams, angle_min=round(start, 3), angle_max=round(end, 3), **options))
    return max(lasers, key=increment_slip)


def laser_words(scan: ScanConfig) -> str:
    return f"{scan.beams} beams from {scan.angle_min:.3f} to {scan.angle_max:.3f} rad"


def draw_params(rng: np.random.Generator) -> MapParams:
    """A map of random resolution, size and radius whose origin is not on a whole cell."""
    resolution = float(rng.choice(RESOLUTIONS))
    low = max(WINDOW_METRES[0], 100 * resolution)
    high = max(low, min(WINDOW_METRES[1], 400 * resolution))
    width, height = (int(rng.integers(round(low / resolution), round(high / resolution) + 1)) for _ in range(2))
    # The window lies anywhere from about its own size left of (below) the world's zero to a metre past it.
    origin = [
        round(resolution * (int(rng.integers(-cells - 40, 40)) + float(rng.uniform(0.15, 0.85))), 4)
        for cells in (width, height)
    ]
    radius = int(rng.integers(2, 9))
    return MapParams("odom", resolution, width, height, origin[0], origin[1], 0.0, radius)


def robot_clearance(world: World, motion: Motion, until: float) -> float:
    """The least distance from the robot's centre to an obstacle over the first ``until`` seconds of ``motion``."""
    poses = motion.poses(np.arange(0.0, min(until, motion.end) + 0.05, 0.05))
    points = np.stack([poses.x, poses.y], axis=1)
    nearest = point_segment_distances(points, world.segments).min()
    if len(world.circles):
        gaps = np.hypot(points[:, None, 0] - world.circles[:, 0], points[:, None, 1] - world.circles[:, 1])
        nearest = min(nearest, float((gaps - world.circles[:, 2]).min()))
    return float(nearest)


def draw_candidate(seed: int, index: int, scans: tuple[int, int] = (300, 900)) -> Candidate | Refusal:
    """Candidate ``index`` of the term of ``seed``, or why it is unfit; runs last ``scans`` (min, max) scans."""
    kinds, lasers = cycle_order(seed)
    kind = kinds[index % len(kinds)]
    laser = lasers[(index + index // len(kinds)) % len(lasers)]  # each round pairs kinds with other lasers
    name = f"{KIND_NAMES[kind]}_{laser}_{index}"
    rng = np.random.default_rng([seed, index])
    params = draw_params(rng)
    # Half the runs are exact: a noise-free laser and walls on cell boundaries, where beams end within float32
    # rounding of a boundary, so that a bearing a ten-millionth of a radian off lands in the next cell.
    exact = bool(rng.random() < 0.5)
    scan = draw_laser(laser, rng, exact)
    odd_ranges = round(float(rng.uniform(*ODD_RANGES)), 4)
    turns = int(rng.integers(4))
    window = (params.width * params.resolution, params.height * params.resolution)
    # Drawn on the window turned back, so that after the turn it is the map's window.
    layout = draw_kind(kind, rng, *(window if turns % 2 == 0 else window[::-1])).turned(turns)
    simulation_seed = int(rng.integers(1, 2**31))
    description = (
        f"A procedural world, {KIND_TITLES[kind]}; the map is a {params.width}x{params.height}-cell window of "
        f"{params.resolution} m at ({params.origin_x}, {params.origin_y}) with radius {params.radius}, the laser "
        f"{laser.replace('_', ' ')} ({laser_words(scan)}) with odd readings"
        + ("; no range noise, and walls on cell boundaries" if exact else "")
        + "; the robot leaves the map and beams cross all four edges."
    )
    grid = params.resolution if exact else None
    for attempt in range(2):
        world = layout.world_json((params.origin_x, params.origin_y), name, description, grid)
        try:
            loaded = world_from_json(world, source=name)
        except ValueError as error:
            return Refusal(index, name, f"the world is not valid: {error}")
        assert loaded.trajectory is not None, "world_json writes the layout's waypoints"
        try:
            # Planned from the world file's waypoints, which the simulator drives.
            motion = plan_motion(loaded.trajectory)
        except TrajectoryError as error:
            return Refusal(index, name, f"the robot cannot follow its waypoints: {error}")
        if attempt or motion.end >= scans[0] / 10:
            break
        # Too short: drive back the way it came, a revisit of everything it mapped.
        layout.waypoints = layout.waypoints + layout.waypoints[-2::-1]
    duration = round(min(max(motion.end, scans[0] / 10), scans[1] / 10), 1)
    clearance = robot_clearance(loaded, motion, duration)
    if clearance < ROBOT_CLEARANCE:
        return Refusal(index, name, f"the robot passes {clearance:.2f} m from an obstacle")
    spec = CaseSpec(
        name, "hidden", description, "", simulation_seed, params, scan, duration=duration, odd_ranges=odd_ranges
    )
    return Candidate(index, kind, laser, world, spec)


class EdgeCoverage(NamedTuple):
    """What a run does at each edge of its map (left, bottom, right, top)."""

    crossing: tuple[int, int, int, int]  # beams whose segment crosses the edge
    ending: tuple[int, int, int, int]  # beams that end in the edge's column or row of cells
    robot_outside: int  # scans taken with the robot outside the map

    def problems(self, least: int = 50) -> list[str]:
        """What the run misses: an edge too few beams cross or none ends on, a robot that never leaves."""
        found = [f"only {n} beams cross the {EDGE_NAMES[i]} edge" for i, n in enumerate(self.crossing) if n < least]
        found += [f"no beam ends on the {EDGE_NAMES[i]} edge" for i, n in enumerate(self.ending) if n == 0]
        if self.robot_outside == 0:
            found.append("the robot never leaves the map")
        return found


def _crossings(start: np.ndarray, ends: np.ndarray, axis: int, line: float, span: float) -> int:
    """How many segments from ``start`` to ``ends`` (cells) cross ``axis == line`` within ``[0, span)`` across it."""
    a, b = start[axis], ends[:, axis]
    crosses = (a < line) != (b < line)
    with np.errstate(divide="ignore", invalid="ignore"):
        share = (line - a) / (b - a)
    other = start[1 - axis] + share * (ends[:, 1 - axis] - start[1 - axis])
    return int((crosses & (other >= 0) & (other < span)).sum())


def edge_coverage(case: Case) -> EdgeCoverage:
    """Count, as the reference sees the log (int() of the offset in cells), what the beams do at each edge."""
    params = case.params
    size = (params.width, params.height)
    origin = np.array([params.origin_x, params.origin_y])
    crossing, ending = [0, 0, 0, 0], [0, 0, 0, 0]
    outside = 0
    for record in case.records:
        yaw = 2 * math.atan2(record.orientation[2], record.orientation[3])
        start = (np.array(record.position[:2]) - origin) / params.resolution
        outside += int(not (0 <= start[0] < size[0] and 0 <= start[1] < size[1]))
        ranges = np.asarray(record.ranges, dtype=np.float64)
        with np.errstate(invalid="ignore"):
            used = np.flatnonzero((record.range_min < ranges) & (ranges < record.range_max))
        angles = yaw + record.angle_min + used * record.angle_increment
        ends = start + ranges[used, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1) / params.resolution
        for axis, (low_edge, high_edge) in enumerate(((0, 2), (1, 3))):
            span = size[1 - axis]
            crossing[low_edge] += _crossings(start, ends, axis, 0.0, span)
            crossing[high_edge] += _crossings(start, ends, axis, float(size[axis]), span)
            across = (ends[:, 1 - axis] >= 0) & (ends[:, 1 - axis] < span)
            ending[low_edge] += int(((ends[:, axis] >= 0) & (ends[:, axis] < 1) & across).sum())
            ending[high_edge] += int(((ends[:, axis] >= size[axis] - 1) & (ends[:, axis] < size[axis]) & across).sum())
    return EdgeCoverage(_by_edge(crossing), _by_edge(ending), outside)


def _by_edge(counts: list[int]) -> tuple[int, int, int, int]:
    left, bottom, right, top = counts
    return left, bottom, right, top

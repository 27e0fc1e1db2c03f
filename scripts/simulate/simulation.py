"""Run the simulated robot through a world and record its odometry and laser scans.

Odometry is the exact pose, published ``OdomConfig.rate`` times a second
from the first stamp on. Scans are taken ``ScanConfig.rate`` times a
second: each is stamped ``ScanConfig.delay_ns`` after the odometry message
nearest its nominal time, as in the course's recordings, so that the
course's pairing (at most 10 ms apart) keeps every scan; its beams are cast
from the pose at its own stamp. The scan rate therefore may not exceed the
odometry rate. Noise is drawn from ``numpy.random.default_rng(seed)``, so
the same arguments give the same recording.

A world's glass and mirrors, its movers and the laser's angular jitter
each draw from a generator of their own (``noise_stream``), so a run
without them draws exactly the numbers it drew before they existed, and
changing one leaves the others' draws as they were. ``simulate_twin``
records the same trajectory in the static world with a noise-free laser:
the twin's odometry and scan stamps are the noisy run's.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from scripts.recording import OdomSample, Recording, ScanSample

from .errors import SimulatorError
from .movers import mover_circles
from .raycast import cast_rays, cast_rays_to_segments
from .scan_model import COURSE_SCAN, ConfigError, ScanConfig, beam_angles, measure, scan_header
from .surfaces import wrong_readings
from .trajectory import TURTLEBOT3_LIMITS, DriveLimits, Trajectory, plan_motion
from .world import World, static_world

__all__ = [
    "COURSE_ODOM",
    "DEFAULT_START_NS",
    "JITTER_STREAM",
    "SURFACE_STREAM",
    "OdomConfig",
    "SimulationError",
    "TwinRuns",
    "noise_stream",
    "simulate",
    "simulate_twin",
]

DEFAULT_START_NS = 1_000_000_000  # one second of simulated time, so that no stamp is zero
_NOISE_REACH = 8.0  # surfaces this many noise sigmas beyond range_max can still be seen
JITTER_STREAM = 1  # the generators of noise_stream: the beams' angular jitter,
SURFACE_STREAM = 2  # and the wrong readings of glass and mirrors


class SimulationError(SimulatorError, ValueError):
    """The run cannot be simulated as asked; the message says what to change."""


@dataclass(frozen=True)
class OdomConfig:
    """The odometry stream; the defaults are the course's."""

    rate: float = 30.0  # messages per second
    frame: str = "odom"
    child_frame: str = "base_footprint"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise ConfigError("rate", f"must be a positive number, not {self.rate!r}")
        if not self.frame or not self.child_frame:
            raise ConfigError("frame", "the frame names must not be empty")


COURSE_ODOM = OdomConfig()


def simulate(
    world: World,
    trajectory: Trajectory | None = None,
    scan_config: ScanConfig = COURSE_SCAN,
    seed: int = 0,
    *,
    odom_config: OdomConfig = COURSE_ODOM,
    limits: DriveLimits = TURTLEBOT3_LIMITS,
    duration: float | None = None,
    start_ns: int = DEFAULT_START_NS,
) -> Recording:
    """Record a run of ``trajectory`` (default: the world's) in ``world``.

    ``duration`` seconds (default: until the trajectory ends) from
    ``start_ns``. Raises ``SimulationError`` or ``TrajectoryError``.

    >>> from .trajectory import WaypointPath
    >>> from .world import world_from_json
    >>> room = world_from_json({"walls": [{"points": [[-2, -2], [2, -2], [2, 2], [-2, 2]], "closed": True}]})
    >>> run = simulate(room, WaypointPath(((0.0, 0.0),)), duration=0.2)
    >>> len(run.odometry), len(run.scans), run.scans[0].stamp_ns - run.odometry[0].stamp_ns
    (7, 3, 2000000)
    >>> float(run.scans[0].ranges[0])
    2.0
    """
    trajectory = trajectory if trajectory is not None else world.trajectory
    if trajectory is None:
        raise SimulationError(f"{world.source}: the world has no trajectory; give waypoints or a scripted path")
    if duration is not None and not (math.isfinite(duration) and duration >= 0):
        raise SimulationError(f"duration must be a finite number of seconds >= 0, not {duration!r}")
    if scan_config.rate > odom_config.rate:
        raise SimulationError(
            f"the scan rate ({scan_config.rate} Hz) must not exceed the odometry rate ({odom_config.rate} Hz): "
            "every scan is stamped just after an odometry message"
        )
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SimulationError(f"seed must be a whole number >= 0, not {seed!r}")
    motion = plan_motion(trajectory, limits, until=duration)
    length = duration if duration is not None else motion.end
    odom_ns = _ticks(odom_config.rate, length)
    scan_ns = odom_ns[_nearest(odom_ns, _ticks(scan_config.rate, length))] + scan_config.delay_ns
    odom_poses = motion.poses(odom_ns / 1e9)
    odometry = [
        OdomSample(
            index,
            start_ns + int(odom_ns[index]),
            odom_config.frame,
            odom_config.child_frame,
            (float(x), float(y), 0.0),
            _quaternion(float(yaw)),
            (float(forward), float(lateral), 0.0),
            (0.0, 0.0, float(turn)),
        )
        for index, (x, y, yaw, forward, lateral, turn) in enumerate(zip(*odom_poses, strict=True))
    ]
    header = scan_header(scan_config)
    relative_angles = beam_angles(scan_config)
    mount = scan_config.mount
    reach = header.range_max + _NOISE_REACH * scan_config.noise
    rng = np.random.default_rng(seed)
    scan_times = scan_ns / 1e9
    scan_poses = motion.poses(scan_times)
    cast = _scene_caster(world, scan_config, seed)
    scans = []
    for index, (x, y, yaw) in enumerate(zip(scan_poses.x, scan_poses.y, scan_poses.yaw, strict=True)):
        cos, sin = math.cos(yaw), math.sin(yaw)
        origin = (x + cos * mount.x - sin * mount.y, y + sin * mount.x + cos * mount.y)
        angles = yaw + mount.yaw + relative_angles
        if cast is None:
            distances = cast_rays(world, origin, angles, max_distance=reach)
        else:
            distances = cast(float(scan_times[index]), origin, angles, reach)
        scans.append(
            ScanSample(
                index,
                start_ns + int(scan_ns[index]),
                scan_config.frame,
                *header,
                measure(distances, scan_config, rng),
                np.empty(0, dtype=np.float32),
            )
        )
    return Recording(odometry, scans)


def noise_stream(seed: int, stream: int) -> np.random.Generator:
    """The generator of one kind of noise (``JITTER_STREAM``, ``SURFACE_STREAM``), independent of the others."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(stream,)))


_Caster = Callable[[float, tuple[float, float], np.ndarray, float], np.ndarray]


def _scene_caster(world: World, config: ScanConfig, seed: int) -> _Caster | None:
    """A function ``(time, origin, angles, reach) -> true distances`` for a world with glass, movers or jitter.

    None for a plain world and a laser without jitter, which ``cast_rays`` casts as it always has.
    """
    if world.surfaces is None and not world.movers and config.angle_noise == 0:
        return None
    jitter_rng = noise_stream(seed, JITTER_STREAM)
    surface_rng = noise_stream(seed, SURFACE_STREAM)
    beams = config.beams

    def cast(time: float, origin: tuple[float, float], angles: np.ndarray, reach: float) -> np.ndarray:
        # Drawn for every scan, used or not, so each stream stays aligned with the scans.
        cast_angles = angles + jitter_rng.standard_normal(beams) * config.angle_noise
        draws = surface_rng.random((2, beams))
        scene = world
        if world.movers:
            scene = world._replace(circles=np.concatenate([world.circles, mover_circles(world.movers, time)]))
        distances, rows = cast_rays_to_segments(scene, origin, cast_angles, max_distance=reach)
        if world.surfaces is None:
            return distances
        return wrong_readings(
            world.surfaces, world.segments, scene.circles, origin, cast_angles, distances, rows, draws
        )

    return cast


class TwinRuns(NamedTuple):
    noisy: Recording
    twin: Recording  # the same poses and stamps, in the static world, with a noise-free laser


def simulate_twin(
    world: World,
    trajectory: Trajectory | None = None,
    scan_config: ScanConfig = COURSE_SCAN,
    seed: int = 0,
    **options: Any,
) -> TwinRuns:
    """A run as ``simulate`` records it, and its noise-free twin; ``options`` are ``simulate``'s.

    >>> from .world import world_from_json
    >>> glass = {"points": [[1, -1], [1, 1]], "surface": {"type": "glass", "short": 0.0, "long": 1.0}}
    >>> wall, still = {"points": [[2, -1], [2, 1]]}, {"waypoints": [[0, 0]]}
    >>> world = world_from_json({"walls": [glass, wall], "trajectory": still})
    >>> runs = simulate_twin(world, scan_config=ScanConfig(beams=1, angle_max=0.0), duration=0.0)
    >>> float(runs.noisy.scans[0].ranges[0]), float(runs.twin.scans[0].ranges[0])
    (2.0, 1.0)
    """
    noisy = simulate(world, trajectory, scan_config, seed, **options)
    twin = simulate(static_world(world), trajectory, scan_config.noise_free(), seed, **options)
    return TwinRuns(noisy, twin)


def _ticks(rate: float, length: float) -> np.ndarray:
    """Integer nanoseconds of the ticks at ``rate`` Hz from 0 to ``length`` seconds, computed without drift."""
    count = math.floor(length * rate + 1e-9) + 1
    return np.round(np.arange(count) * (1e9 / rate)).astype(np.int64)


def _nearest(stamps: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """Index of the stamp nearest each wanted time; on a tie the earlier."""
    after = np.clip(np.searchsorted(stamps, wanted, side="left"), 1, max(len(stamps) - 1, 1))
    before = after - 1
    if len(stamps) == 1:
        return np.zeros(len(wanted), dtype=np.int64)
    return np.where(wanted - stamps[before] <= stamps[after] - wanted, before, after)


def _quaternion(yaw: float) -> tuple[float, float, float, float]:
    half = math.remainder(yaw, 2 * math.pi) / 2
    return (0.0, 0.0, math.sin(half), math.cos(half))

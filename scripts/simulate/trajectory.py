"""How the simulated robot moves: waypoints driven by a differential-drive robot, or a scripted path.

``plan_motion`` turns either into a ``Motion``, which gives the exact pose
and velocity at any time. Waypoints are driven by a TurtleBot3-like robot
whose controller runs at ``DriveLimits.control_rate``: it turns towards the
next waypoint (on the spot when it faces more than ``heading_gate`` away),
drives with bounded speed and acceleration, slows before sharp corners and
stops at the last waypoint. Between control steps the commanded speeds are
constant, so the robot moves on exact circular arcs. A scripted path is
interpolated linearly in x, y and yaw (yaw the short way round) and obeys
no speed limit: it is what the script says. Nothing checks for collisions:
told to, the robot drives through walls.

Times are seconds from the start of the run.
"""

from __future__ import annotations

import itertools
import math
from typing import Literal, NamedTuple, TypeVar

import numpy as np

from .errors import SimulatorError

__all__ = [
    "TURTLEBOT3_LIMITS",
    "DriveLimits",
    "Motion",
    "PathSample",
    "Poses",
    "ScriptedPath",
    "Trajectory",
    "TrajectoryError",
    "WaypointPath",
    "plan_motion",
]


class TrajectoryError(SimulatorError, ValueError):
    """A trajectory cannot be followed; the message says which waypoint or sample and why."""


class WaypointPath(NamedTuple):
    """Start at ``points[0]`` facing ``start_yaw`` (default: towards the next point), then drive through the rest."""

    points: tuple[tuple[float, float], ...]
    start_yaw: float | None = None


class PathSample(NamedTuple):
    t: float
    x: float
    y: float
    yaw: float


class ScriptedPath(NamedTuple):
    """Poses at given times; the robot waits at the first before it and stays at the last after it."""

    samples: tuple[PathSample, ...]


Trajectory = WaypointPath | ScriptedPath


class DriveLimits(NamedTuple):
    """The robot's limits (TurtleBot3 Burger speeds) and its waypoint controller's settings."""

    max_linear: float = 0.22  # m/s
    max_angular: float = 2.84  # rad/s
    linear_accel: float = 1.0  # m/s^2
    angular_accel: float = 4.0  # rad/s^2
    goal_tolerance: float = 0.05  # m: a waypoint closer than this is reached
    heading_gate: float = 0.6  # rad: facing further away than this, turn on the spot
    control_rate: float = 100.0  # Hz


TURTLEBOT3_LIMITS = DriveLimits()


class Poses(NamedTuple):
    """Poses and body-frame velocities at some times, one array entry per time."""

    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    forward: np.ndarray  # m/s along the robot's heading
    lateral: np.ndarray  # m/s to its left (zero for a driven robot)
    turn: np.ndarray  # rad/s


class Motion(NamedTuple):
    """Knot poses at ``times`` and the constant velocities of each interval after a knot.

    In ``"arcs"`` mode ``forward`` and ``turn`` are the body's speeds and the
    robot moves on a circular arc; in ``"lines"`` mode the world-frame
    velocity ``(vx, vy)`` and ``turn`` are constant. The last knot's
    velocities are zero: the robot stays there.
    """

    mode: Literal["arcs", "lines"]
    times: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    vx: np.ndarray  # "arcs": forward speed; "lines": world x velocity
    vy: np.ndarray  # "arcs": unused (zero); "lines": world y velocity
    turn: np.ndarray

    @property
    def end(self) -> float:
        """When the robot has finished its trajectory (it stands still after)."""
        return float(self.times[-1])

    def poses(self, times: np.ndarray) -> Poses:
        """The poses at ``times`` (seconds, any shape).

        >>> motion = plan_motion(ScriptedPath((PathSample(0, 0, 0, 0), PathSample(2, 1, 0, math.pi / 2))))
        >>> pose = motion.poses(np.array([1.0, 5.0]))
        >>> pose.x.tolist(), pose.forward.tolist()  # doctest: +ELLIPSIS
        ([0.5, 1.0], [0.353..., 0.0])
        """
        times = np.asarray(times, dtype=np.float64)
        knot = np.clip(np.searchsorted(self.times, times, side="right") - 1, 0, len(self.times) - 1)
        elapsed = np.clip(times - self.times[knot], 0.0, None)
        elapsed = np.where(knot == len(self.times) - 1, 0.0, elapsed)
        heading = self.yaw[knot]
        turn = self.turn[knot]
        yaw = heading + turn * elapsed
        if self.mode == "arcs":
            forward = self.vx[knot]
            dx, dy = _arc(forward, turn, heading, elapsed)
            return Poses(self.x[knot] + dx, self.y[knot] + dy, yaw, forward, np.zeros_like(forward), turn)
        vx, vy = self.vx[knot], self.vy[knot]
        cos, sin = np.cos(yaw), np.sin(yaw)
        return Poses(
            self.x[knot] + vx * elapsed,
            self.y[knot] + vy * elapsed,
            yaw,
            vx * cos + vy * sin,
            vy * cos - vx * sin,
            turn,
        )


# The arcs' poses (arrays) and their planning (one step at a time) compute alike.
_Values = TypeVar("_Values", np.ndarray, np.float64)


def _arc(forward: _Values, turn: _Values, heading: _Values, elapsed: _Values) -> tuple[_Values, _Values]:
    """The displacement along an arc; the chord uses sinc so that a straight line needs no special case."""
    half = turn * elapsed / 2
    chord = forward * elapsed * np.sinc(half / math.pi)
    return chord * np.cos(heading + half), chord * np.sin(heading + half)


def plan_motion(trajectory: Trajectory, limits: DriveLimits = TURTLEBOT3_LIMITS, until: float | None = None) -> Motion:
    """The motion of ``trajectory``; waypoints are driven until the last is reached or ``until`` seconds.

    >>> motion = plan_motion(WaypointPath(((0.0, 0.0), (1.0, 0.0))))
    >>> end = motion.poses(np.array([motion.end]))
    >>> round(float(end.x[0]), 2), round(float(end.forward[0]), 2), 4.5 < motion.end < 6
    (0.96, 0.0, True)
    """
    if isinstance(trajectory, ScriptedPath):
        return _interpolate(trajectory)
    return _drive(trajectory, limits, until)


def _interpolate(path: ScriptedPath) -> Motion:
    if not path.samples:
        raise TrajectoryError("a scripted path needs at least 1 sample")
    samples = np.array(path.samples, dtype=np.float64).reshape(-1, 4)
    if not np.isfinite(samples).all():
        raise TrajectoryError(f"scripted path sample {int(np.argwhere(~np.isfinite(samples))[0, 0])} is not finite")
    times = samples[:, 0]
    for index in np.flatnonzero(np.diff(times) <= 0):
        later, earlier = times[index + 1], times[index]
        raise TrajectoryError(f"scripted path sample {index + 1}: time {later} does not follow {earlier}")
    yaw = samples[0, 3] + np.concatenate([[0.0], np.cumsum(_wrap(np.diff(samples[:, 3])))])
    span = np.diff(times)
    velocity = [np.append(np.diff(values) / span, 0.0) for values in (samples[:, 1], samples[:, 2], yaw)]
    return Motion("lines", times, samples[:, 1], samples[:, 2], yaw, *velocity)


def _drive(path: WaypointPath, limits: DriveLimits, until: float | None) -> Motion:
    points = [(float(x), float(y)) for x, y in path.points]
    if not points:
        raise TrajectoryError("a waypoint path needs at least 1 point")
    if not all(math.isfinite(value) for point in points for value in point):
        raise TrajectoryError("every waypoint must be finite")
    if min(limits[:6]) <= 0 or limits.control_rate <= 0:
        raise TrajectoryError(f"every drive limit must be positive: {limits}")
    step = 1.0 / limits.control_rate
    x, y = points[0]
    yaw = path.start_yaw if path.start_yaw is not None else _first_heading(points)
    linear = angular = 0.0
    target = 1
    knots = [(0.0, x, y, yaw)]
    speeds: list[tuple[float, float]] = []
    deadline = until if until is not None else _time_budget(points, limits)
    count = 0
    while target < len(points) or linear != 0.0 or angular != 0.0:
        if count * step >= deadline:
            if until is not None:
                break
            raise TrajectoryError(
                f"waypoint {target} {points[target]} not reached within {deadline:.0f} s: the robot circles it; "
                "move it further from the one before or raise goal_tolerance"
            )
        if target < len(points):
            wanted_linear, wanted_angular = _command(points, target, (x, y, yaw), limits)
        else:
            wanted_linear = wanted_angular = 0.0
        linear = _towards(linear, wanted_linear, limits.linear_accel * step)
        angular = _towards(angular, wanted_angular, limits.angular_accel * step)
        speeds.append((linear, angular))
        dx, dy = _arc(np.float64(linear), np.float64(angular), np.float64(yaw), np.float64(step))
        x, y, yaw = x + float(dx), y + float(dy), yaw + angular * step
        count += 1
        knots.append((count * step, x, y, yaw))
        while target < len(points) and math.dist((x, y), points[target]) < limits.goal_tolerance:
            target += 1
    speeds.append((0.0, 0.0))
    times, xs, ys, yaws = (np.array(column) for column in zip(*knots, strict=True))
    forward, turn = (np.array(column) for column in zip(*speeds, strict=True))
    return Motion("arcs", times, xs, ys, yaws, forward, np.zeros_like(forward), turn)


def _command(
    points: list[tuple[float, float]], target: int, pose: tuple[float, float, float], limits: DriveLimits
) -> tuple[float, float]:
    """The speeds the controller asks for: face the target, drive at it, arrive at the speed the next leg allows."""
    x, y, yaw = pose
    goal_x, goal_y = points[target]
    distance = math.hypot(goal_x - x, goal_y - y)
    error = float(_wrap(math.atan2(goal_y - y, goal_x - x) - yaw))
    # Turn as fast as still allows stopping on the heading, so the turn does not overshoot.
    angular = min(limits.max_angular, 3.0 * abs(error), math.sqrt(2 * limits.angular_accel * abs(error)))
    angular = math.copysign(angular, error)
    arrival = 0.0
    if target + 1 < len(points):
        next_x, next_y = points[target + 1]
        corner = float(_wrap(math.atan2(next_y - goal_y, next_x - goal_x) - math.atan2(goal_y - y, goal_x - x)))
        arrival = limits.max_linear * _facing(corner, limits.heading_gate)
    slowest = arrival if arrival > 0 else 0.0
    # Near the last waypoint the speed also falls linearly so that the robot creeps in, not brakes past it.
    reach = math.sqrt(slowest**2 + 2 * limits.linear_accel * distance)
    if arrival == 0.0:
        reach = min(reach, 2.0 * distance)
    linear = min(limits.max_linear, reach) * _facing(error, limits.heading_gate)
    return linear, angular


def _facing(error: float, gate: float) -> float:
    """1 when facing the goal, falling smoothly to 0 at ``gate`` radians away."""
    if abs(error) >= gate:
        return 0.0
    return (math.cos(error) - math.cos(gate)) / (1.0 - math.cos(gate))


def _towards(value: float, wanted: float, most: float) -> float:
    return value + max(-most, min(most, wanted - value))


def _first_heading(points: list[tuple[float, float]]) -> float:
    start = points[0]
    for point in points[1:]:
        if point != start:
            return math.atan2(point[1] - start[1], point[0] - start[0])
    return 0.0


def _time_budget(points: list[tuple[float, float]], limits: DriveLimits) -> float:
    """Generously more than any reachable path needs: a quarter of top speed plus a full turn per waypoint."""
    length = sum(math.dist(a, b) for a, b in itertools.pairwise(points))
    return length / (0.25 * limits.max_linear) + len(points) * (4 * math.pi / limits.max_angular) + 10.0


def _wrap(angle: np.ndarray | float) -> np.ndarray:
    """Angles brought into [-pi, pi)."""
    return (np.asarray(angle) + math.pi) % (2 * math.pi) - math.pi

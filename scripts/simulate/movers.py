"""Things that move through a world: a person or another robot, which the laser sees as a circle.

A world file may list them under ``"movers"``::

    "movers": [{"name": "person", "radius": 0.2, "speed": 0.8, "repeat": true,
                "trajectory": {"waypoints": [[x, y], ...]}  or  {"path": [[t, x, y, yaw], ...]}}]

A mover's trajectory is read as the robot's (``trajectory``): waypoints
are driven with the robot's controller at top speed ``speed`` (m/s,
default the robot's 0.22; waypoints only), a scripted path is followed as
written. Its clock is the run's: time 0 is the first odometry message.
With ``repeat`` the trajectory starts over each time it ends (make it end
where it starts); without, the mover stays where it ended. Movers are
seen by the laser only: the robot drives through them, and they through
walls. The noise-free twin of a run has no movers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from mapkit.core.case import MapParams

from .trajectory import Motion

__all__ = ["Mover", "footprint_cells", "mover_circles"]


class Mover(NamedTuple):
    name: str
    radius: float  # metres
    motion: Motion  # planned when the world is read, so a bad trajectory is reported with the world file
    repeat: bool = False

    def centres(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where the mover is at ``times`` (seconds from the start of the run).

        >>> from .trajectory import PathSample, ScriptedPath, plan_motion
        >>> walk = plan_motion(ScriptedPath((PathSample(0, 0, 0, 0), PathSample(2, 2, 0, 0))))
        >>> Mover("person", 0.2, walk, repeat=True).centres(np.array([1.0, 3.0]))[0].tolist()
        [1.0, 1.0]
        """
        times = np.asarray(times, dtype=np.float64)
        if self.repeat and self.motion.end > 0:
            times = np.mod(times, self.motion.end)
        poses = self.motion.poses(times)
        return poses.x, poses.y


def mover_circles(movers: Sequence[Mover], time: float) -> np.ndarray:
    """The ``(len(movers), 3)`` circles (x, y, radius) of the movers at ``time`` seconds."""
    rows = []
    for mover in movers:
        x, y = mover.centres(np.array([time]))
        rows.append((float(x[0]), float(y[0]), mover.radius))
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def footprint_cells(movers: Sequence[Mover], times: np.ndarray, params: MapParams) -> np.ndarray:
    """The cells (bool ``[y, x]``) of the map ``params`` that a mover's disc overlapped at any of ``times``.

    A cell is overlapped when its square and the disc share more than a
    boundary point; cell (x, y) is the square from the map's corner plus
    (x, y) to (x + 1, y + 1) cells, in the map's axes.

    >>> from .trajectory import PathSample, ScriptedPath, plan_motion
    >>> still = plan_motion(ScriptedPath((PathSample(0, 1.0, 1.0, 0),)))
    >>> cells = footprint_cells([Mover("post", 0.4, still)], np.array([0.0]), MapParams("m", 0.5, 4, 4, 0, 0, 0, 1))
    >>> cells.astype(int).tolist()
    [[0, 0, 0, 0], [0, 1, 1, 0], [0, 1, 1, 0], [0, 0, 0, 0]]
    """
    covered = np.zeros((params.height, params.width), dtype=bool)
    cos, sin = math.cos(-params.origin_yaw), math.sin(-params.origin_yaw)
    size = params.resolution
    for mover in movers:
        xs, ys = mover.centres(np.asarray(times, dtype=np.float64))
        dx, dy = xs - params.origin_x, ys - params.origin_y
        # The centres in cells of the map's axes.
        map_x = (dx * cos - dy * sin) / size
        map_y = (dx * sin + dy * cos) / size
        reach = mover.radius / size
        for centre_x, centre_y in zip(map_x.tolist(), map_y.tolist(), strict=True):
            low_x, high_x = max(math.floor(centre_x - reach), 0), min(math.ceil(centre_x + reach), params.width)
            low_y, high_y = max(math.floor(centre_y - reach), 0), min(math.ceil(centre_y + reach), params.height)
            if low_x >= high_x or low_y >= high_y:
                continue
            columns = np.arange(low_x, high_x)
            rows = np.arange(low_y, high_y)
            # The square's point nearest the centre, per axis.
            near_x = np.clip(centre_x, columns, columns + 1) - centre_x
            near_y = np.clip(centre_y, rows, rows + 1) - centre_y
            inside = near_x[None, :] ** 2 + near_y[:, None] ** 2 < reach**2
            covered[low_y:high_y, low_x:high_x] |= inside
    return covered

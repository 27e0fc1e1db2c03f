"""Glass and mirrors: walls whose readings are sometimes wrong.

A wall of a world file may say what it is made of, with ``"surface"``:

* ``"solid"`` (the default): a beam that reaches it reads its distance.
* ``"glass"``: with probability ``short`` the beam reads a spurious short
  range, anywhere between the laser and the pane (dust, a reflection
  inside the glass); with probability ``long`` it passes through and reads
  whatever is behind the pane.
* ``"mirror"``: short as glass; with probability ``long`` the beam is
  reflected and reads the length of its whole path to whatever the
  reflection meets, a phantom point behind the mirror.

The surface is a name (``"surface": "glass"``, with the rates of
``DEFAULT_RATES``) or an object giving them
(``{"type": "mirror", "short": 0.05, "long": 0.6}``). A beam that goes on
(through glass, off a mirror) sees every surface after that as solid: one
wrong reading per beam at most. The noise-free twin of a run sees every
surface as solid.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from enum import Enum
from typing import NamedTuple

import numpy as np

from .raycast import NO_SEGMENT, ray_circle_distances, ray_segment_distances

__all__ = ["DEFAULT_RATES", "Surface", "SurfaceKind", "Surfaces", "surfaces_of", "wrong_readings"]


class SurfaceKind(Enum):
    SOLID = "solid"
    GLASS = "glass"
    MIRROR = "mirror"


# (short, long) of a surface given by its name only.
DEFAULT_RATES: dict[SurfaceKind, tuple[float, float]] = {
    SurfaceKind.SOLID: (0.0, 0.0),
    SurfaceKind.GLASS: (0.1, 0.3),
    SurfaceKind.MIRROR: (0.05, 0.4),
}
_CODES = {kind: code for code, kind in enumerate(SurfaceKind)}


class Surface(NamedTuple):
    """What one wall is made of: the chance of a short and of a long (through or reflected) reading."""

    kind: SurfaceKind = SurfaceKind.SOLID
    short: float = 0.0
    long: float = 0.0


class Surfaces(NamedTuple):
    """One entry per row of ``World.segments``."""

    kind: np.ndarray  # int8: the index of the SurfaceKind in its declaration order (0 solid)
    short: np.ndarray  # float64 probabilities
    long: np.ndarray


def surfaces_of(parts: Sequence[tuple[int, Surface]]) -> Surfaces | None:
    """The per-segment surfaces of a world made of ``parts`` (segment count, surface), in segment order.

    None when every surface is solid, so that a world without glass or mirrors is cast as before.

    >>> surfaces_of([(2, Surface()), (1, Surface(SurfaceKind.GLASS, 0.1, 0.3))]).kind.tolist()
    [0, 0, 1]
    >>> surfaces_of([(4, Surface())]) is None
    True
    """
    if all(surface.kind is SurfaceKind.SOLID for _, surface in parts):
        return None
    counts = [count for count, _ in parts]
    return Surfaces(
        np.repeat(np.array([_CODES[surface.kind] for _, surface in parts], dtype=np.int8), counts),
        np.repeat(np.array([surface.short for _, surface in parts], dtype=np.float64), counts),
        np.repeat(np.array([surface.long for _, surface in parts], dtype=np.float64), counts),
    )


def wrong_readings(
    surfaces: Surfaces,
    segments: np.ndarray,
    circles: np.ndarray,
    origin: Sequence[float],
    angles: np.ndarray,
    distances: np.ndarray,
    rows: np.ndarray,
    draws: np.ndarray,
) -> np.ndarray:
    """The true distances of a scan after its glass and mirror hits went wrong.

    ``distances`` and ``rows`` are what ``cast_rays_to_segments`` returned
    for the beams at ``angles``; ``draws`` is ``(2, beams)`` uniform numbers
    in [0, 1): the first decides short, long or right, the second places a
    short return. ``segments`` and ``circles`` are those the beams saw.

    >>> glass = Surfaces(np.array([1], np.int8), np.array([0.5]), np.array([0.5]))
    >>> pane, wall = np.array([[1.0, -1, 1, 1]]), np.array([[1.0, -1, 1, 1], [3.0, -1, 3, 1]])
    >>> draws = np.array([[0.25, 0.75], [0.5, 0.5]])
    >>> wrong_readings(glass, pane, np.empty((0, 3)), (0, 0), np.zeros(2), np.ones(2), np.zeros(2, int), draws).tolist()
    [0.5, inf]
    >>> both = Surfaces(np.array([1, 0], np.int8), np.array([0.5, 0]), np.array([0.5, 0]))
    >>> wrong_readings(both, wall, np.empty((0, 3)), (0, 0), np.zeros(2), np.ones(2), np.zeros(2, int), draws).tolist()
    [0.5, 3.0]
    """
    distances = np.array(distances, dtype=np.float64)
    hit = (rows != NO_SEGMENT) & np.isfinite(distances) & (distances > 0)
    row = np.where(hit, rows, 0)
    kind = np.where(hit, surfaces.kind[row], 0)
    short = np.where(hit, surfaces.short[row], 0.0)
    long = np.where(hit, surfaces.long[row], 0.0)
    pick, place = draws
    goes_short = (kind != 0) & (pick < short)
    goes_on = (kind != 0) & (pick >= short) & (pick < short + long)
    result = np.where(goes_short, distances * place, distances)
    mirror = _CODES[SurfaceKind.MIRROR]
    for beam in np.flatnonzero(goes_on):
        angle = float(angles[beam])
        heading = np.array([math.cos(angle), math.sin(angle)])
        x1, y1, x2, y2 = segments[rows[beam]]
        if kind[beam] == mirror:
            along = np.array([x2 - x1, y2 - y1]) / math.hypot(x2 - x1, y2 - y1)
            heading = 2 * float(heading @ along) * along - heading
        start = (origin[0] + distances[beam] * math.cos(angle), origin[1] + distances[beam] * math.sin(angle))
        others = np.delete(segments, rows[beam], axis=0)
        beyond = min(
            float(ray_segment_distances(start, heading[None, :], others)[0]),
            float(ray_circle_distances(start, heading[None, :], circles)[0]),
        )
        result[beam] = distances[beam] + beyond
    return result

"""The four kinds of procedural world, each drawn around its map window ``[0, w] x [0, h]``.

Every kind puts walls beyond all four edges of the window (so beams end
past them and cross them) and walls or obstacles across the edges (so
beams end on the edge cells), and drives the robot out of the window:

* ``room``: a room larger than the window, pillars and clutter, some of
  them straddling the edges; the robot loops out past every edge;
* ``corridor``: a corridor through the window with niches on both sides,
  the deep ones reaching past the top and bottom edges; the robot drives
  in from past one end, into a niche and out past the other end;
* ``bend``: an L or a U of corridors whose legs cross the edges;
* ``office``: rooms with doors on a grid larger than the window; the robot
  tours the rooms and steps past the window's corners.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .layout import Layout, Point

__all__ = ["KINDS", "KIND_TITLES", "draw_kind"]


def _u(rng: np.random.Generator, low: float, high: float) -> float:
    return float(rng.uniform(low, high))


def draw_room(rng: np.random.Generator, width: float, height: float) -> Layout:
    layout = Layout(width, height)
    left, bottom, right, top = (float(m) for m in rng.uniform(0.8, 1.4, 4))
    corners = [(-left, -bottom), (width + right, -bottom), (width + right, height + top), (-left, height + top)]
    layout.wall(corners, closed=True)
    # One stop past each edge; going round them in turn the robot crosses every edge out and back in.
    stops = [
        (-_u(rng, 0.25, left - 0.45), height * _u(rng, 0.3, 0.7)),
        (width * _u(rng, 0.3, 0.7), -_u(rng, 0.25, bottom - 0.45)),
        (width + _u(rng, 0.25, right - 0.45), height * _u(rng, 0.3, 0.7)),
        (width * _u(rng, 0.3, 0.7), height + _u(rng, 0.25, top - 0.45)),
    ]
    if rng.random() < 0.5:
        stops.reverse()
    first = int(rng.integers(4))
    stops = stops[first:] + stops[:first]
    centre = (width * _u(rng, 0.4, 0.6), height * _u(rng, 0.4, 0.6))
    layout.waypoints = [centre, *stops, stops[0]]
    # A revisit across the middle when the loop leaves time for it.
    if layout.path_length() < 11.0:
        layout.waypoints += [(width * _u(rng, 0.35, 0.65), height * _u(rng, 0.35, 0.65)), stops[2]]
    inner = [(-left, -bottom, width + right, height + top)]
    layout.straddle_edges(rng)
    layout.scatter(rng, int(rng.integers(3, 7)), inner, "pillar")
    layout.scatter(rng, int(rng.integers(3, 7)), inner, "box")
    layout.scatter(rng, int(rng.integers(2, 6)), inner, "bin")
    return layout


def _niches(rng: np.random.Generator, width: float, count: int) -> list[tuple[float, float]]:
    """``count`` niche openings (x0, x1) along ``[0, width]``, apart from each other, left to right."""
    slots = max(1, int(width // 1.25))  # a slot holds a niche the robot fits in, 0.9 m or more
    chosen = sorted(rng.choice(slots, size=min(count, slots), replace=False).tolist())
    span = width / slots
    openings = []
    for slot in chosen:
        size = _u(rng, 0.9, min(1.3, span - 0.2))
        start = slot * span + _u(rng, 0.1, span - size - 0.1)
        openings.append((start, start + size))
    return openings


def _wall_with_niches(
    y: float, x0: float, x1: float, niches: list[tuple[float, float, float]], sign: float
) -> list[Point]:
    """A corridor wall at ``y`` from ``x0`` to ``x1`` with niches (start, end, depth) going ``sign`` in y."""
    points: list[Point] = [(x0, y)]
    for start, end, depth in niches:
        points += [(start, y), (start, y + sign * depth), (end, y + sign * depth), (end, y)]
    points.append((x1, y))
    return points


def draw_corridor(rng: np.random.Generator, width: float, height: float) -> Layout:
    layout = Layout(width, height)
    breadth = _u(rng, 1.2, min(1.7, height - 0.6))
    centre = height * _u(rng, 0.4, 0.6)
    low, high = centre - breadth / 2, centre + breadth / 2
    ends = (-_u(rng, 0.8, 1.5), width + _u(rng, 0.8, 1.5))
    sides = []
    for below in (True, False):
        openings = _niches(rng, width, int(rng.integers(2, 4)))
        deep = int(rng.integers(len(openings)))
        to_edge = low if below else height - high
        depths = [to_edge + _u(rng, 0.6, 1.0) if i == deep else _u(rng, 0.3, 0.9) for i in range(len(openings))]
        sides.append([(start, end, depth) for (start, end), depth in zip(openings, depths, strict=True)])
    layout.wall(_wall_with_niches(low, ends[0], ends[1], sides[0], -1.0))
    layout.wall(_wall_with_niches(high, ends[0], ends[1], sides[1], 1.0))
    layout.wall([(ends[0], low), (ends[0], high)])
    layout.wall([(ends[1], low), (ends[1], high)])
    bottom_deep = max(sides[0], key=lambda niche: niche[2])
    top_deep = max(sides[1], key=lambda niche: niche[2])
    lane = centre + _u(rng, -0.15, 0.15)
    x_bottom, x_top = (bottom_deep[0] + bottom_deep[1]) / 2, (top_deep[0] + top_deep[1]) / 2
    into_top = high + (top_deep[2] - 0.45) * _u(rng, 0.5, 1.0)
    waypoints = [(ends[0] + 0.45, lane)]
    for x, y in sorted([(x_bottom, low - bottom_deep[2] + 0.45), (x_top, into_top)]):
        waypoints += [(x, lane), (x, y), (x, lane)]
    waypoints.append((ends[1] - 0.45, lane))
    waypoints.append(((ends[0] + ends[1]) / 2, lane))  # and back: beams cross what they wrote
    layout.waypoints = waypoints
    # Pillars and bins stand in the corridor and its niches, where the laser sees them.
    inside = [(ends[0], low, ends[1], high)]
    inside += [(start, low - depth, end, low) for start, end, depth in sides[0]]
    inside += [(start, high, end, high + depth) for start, end, depth in sides[1]]
    layout.scatter(rng, int(rng.integers(1, 4)), inside, "pillar")
    layout.scatter(rng, int(rng.integers(2, 5)), inside, "bin")
    return layout


def draw_bend(rng: np.random.Generator, width: float, height: float) -> Layout:
    """A U opening left whose bend is past the right edge, or an L whose legs leave past the left and top edges.

    The outer walls run just past the edges, and short fins (pilasters) from
    them cross the edge lines, so beams end on the edge cells too.
    """
    layout = Layout(width, height)
    left = -_u(rng, 0.8, 1.3)
    breadth = _u(rng, 1.1, 1.5)
    u_shape = rng.random() < 0.6 and (height - 0.4) / 2 >= 1.0
    if u_shape:
        breadth = min(breadth, (height - 0.4) / 2)  # leaves a block of at least 0.5 m between the legs
    h = breadth / 2
    # How far past an edge an outer wall runs: a fin reaching 0.1 m over the edge keeps 0.35 m from the lane.
    below, beyond = _u(rng, 0.05, h - 0.45), _u(rng, 0.05, h - 0.45)
    low = h - below  # the lower leg's centre line
    fin_x = width * _u(rng, 0.15, 0.55)
    layout.wall([(fin_x, -below), (fin_x, _u(rng, 0.03, 0.1))])
    if u_shape:
        high = height + beyond - h
        bend = width + h + _u(rng, 0.1, 0.4)  # even the bend's inner wall is past the right edge
        outline = [(left, low - h), (bend + h, low - h), (bend + h, high + h), (left, high + h)]
        outline += [(left, high - h), (bend - h, high - h), (bend - h, low + h), (left, low + h)]
        layout.wall(outline, closed=True)
        top_x = width * _u(rng, 0.45, 0.85)
        layout.wall([(top_x, height + beyond), (top_x, height - _u(rng, 0.03, 0.1))])
        layout.waypoints = [(left + 0.45, low), (bend, low), (bend, high), (left + 0.45, high), (width * 0.5, high)]
        legs = [(left, low - h, bend + h, low + h), (left, high - h, bend + h, high + h)]
        legs.append((bend - h, low, bend + h, high))
    else:
        bend = width + beyond - h  # the vertical leg's centre line: its outer wall is past the right edge
        top = height + _u(rng, 0.8, 1.3)
        outline = [(left, low - h), (bend + h, low - h), (bend + h, top), (bend - h, top), (bend - h, low + h)]
        layout.wall([*outline, (left, low + h)], closed=True)
        fin_y = _u(rng, low + h + 0.3, max(low + h + 0.35, height - 0.2))
        layout.wall([(width + beyond, fin_y), (width - _u(rng, 0.03, 0.1), fin_y)])
        layout.waypoints = [(left + 0.45, low), (bend, low), (bend, top - 0.45), (bend, low), (width * 0.4, low)]
        legs = [(left, low - h, bend + h, low + h), (bend - h, low, bend + h, top)]
    layout.scatter(rng, int(rng.integers(1, 3)), legs, "pillar")
    layout.scatter(rng, int(rng.integers(2, 5)), legs, "bin")
    layout.scatter(rng, int(rng.integers(0, 2)), legs, "box")
    return layout


def _door(rng: np.random.Generator, low: float, high: float, window: float) -> tuple[float, float]:
    """A door (start, end) in a wall from ``low`` to ``high``, inside ``[0, window]`` where it fits there.

    A door inside the window leaves wall across the window's edge, where beams end on the edge cells.
    """
    size = _u(rng, 0.8, 1.0)
    first, last = max(low + 0.3, 0.2), min(high - 0.3, window - 0.2) - size
    if last < first:
        first, last = low + 0.3, high - 0.3 - size
    start = _u(rng, first, max(first, last))
    return start, start + size


def draw_office(rng: np.random.Generator, width: float, height: float) -> Layout:
    """Two rows of two or three rooms, doors between neighbours, the outer rooms past the window's edges."""
    layout = Layout(width, height)
    left, bottom, right, top = (float(m) for m in rng.uniform(0.75, 1.2, 4))
    columns = 3 if width > 4.4 else 2
    if columns == 3:
        xs = [-left, width * _u(rng, 0.28, 0.34), width * _u(rng, 0.66, 0.72), width + right]
    else:
        xs = [-left, width * _u(rng, 0.4, 0.6), width + right]
    ys = [-bottom, height * _u(rng, 0.4, 0.6), height + top]
    layout.wall([(xs[0], ys[0]), (xs[-1], ys[0]), (xs[-1], ys[2]), (xs[0], ys[2])], closed=True)
    # Doors between the rooms of a row, and up from the two end columns: the tour is a ring.
    side_doors = {(c, r): _door(rng, ys[r], ys[r + 1], height) for c in range(1, columns) for r in range(2)}
    up_doors = {c: _door(rng, xs[c], xs[c + 1], width) for c in (0, columns - 1)}
    for c in range(1, columns):
        (a0, a1), (b0, b1) = side_doors[(c, 0)], side_doors[(c, 1)]
        layout.wall([(xs[c], ys[0]), (xs[c], a0)])
        layout.wall([(xs[c], a1), (xs[c], b0)])
        layout.wall([(xs[c], b1), (xs[c], ys[2])])
    cuts = sorted(up_doors.values())
    points = [xs[0], *[x for door in cuts for x in door], xs[-1]]
    for start, end in zip(points[::2], points[1::2], strict=True):
        layout.wall([(start, ys[1]), (end, ys[1])])

    def stop(c: int, r: int) -> Point:
        # Past the window's edge (or corner) the room c, r reaches beyond.
        x = -_u(rng, 0.2, left - 0.45) if c == 0 else width + _u(rng, 0.2, right - 0.45) if c == columns - 1 else None
        y = -_u(rng, 0.2, bottom - 0.45) if r == 0 else height + _u(rng, 0.2, top - 0.45)
        return (x if x is not None else (xs[c] + xs[c + 1]) / 2, y)

    def through_side(c: int, r: int, rightwards: bool) -> list[Point]:
        middle = sum(side_doors[(c, r)]) / 2
        step = 0.4 if rightwards else -0.4
        return [(xs[c] - step, middle), (xs[c] + step, middle)]

    def through_up(c: int, upwards: bool) -> list[Point]:
        middle = sum(up_doors[c]) / 2
        step = 0.4 if upwards else -0.4
        return [(middle, ys[1] - step), (middle, ys[1] + step)]

    waypoints: list[Point] = [stop(0, 0)]
    for c in range(1, columns):
        waypoints += [*through_side(c, 0, True), stop(c, 0)]
    waypoints += [*through_up(columns - 1, True), stop(columns - 1, 1)]
    for c in range(columns - 1, 0, -1):
        waypoints += [*through_side(c, 1, False), stop(c - 1, 1)]
    waypoints += [*through_up(0, False), waypoints[0]]
    layout.waypoints = waypoints
    for c in range(columns):
        for r in range(2):
            room = [(xs[c], ys[r], xs[c + 1], ys[r + 1])]
            layout.scatter(rng, int(rng.integers(1, 3)), room, "box")
            layout.scatter(rng, int(rng.integers(0, 2)), room, "bin")
    layout.straddle_edges(rng)
    return layout


KINDS: dict[str, Callable[[np.random.Generator, float, float], Layout]] = {
    "room": draw_room,
    "corridor": draw_corridor,
    "bend": draw_bend,
    "office": draw_office,
}
KIND_TITLES = {
    "room": "a room with pillars and clutter",
    "corridor": "a corridor with niches",
    "bend": "an L or U of corridors",
    "office": "an office of rooms with doors",
}


def draw_kind(kind: str, rng: np.random.Generator, width: float, height: float) -> Layout:
    """The layout of ``kind`` around a ``width`` x ``height`` window, drawn from ``rng``."""
    return KINDS[kind](rng, width, height)

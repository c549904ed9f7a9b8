"""Where the base can drive and where the rack can lie: the layout's
geometry that needs no world (only its settings).

The base drives from station to station round each corner by one of the
planner's candidate waypoints (``corner_ways``): the corner waypoint, or one
further out along the corner's diagonal when clutter is in the way. The
beams wait on a rack below side 0, which nobody plans round: it must lie
clear of every one of those ways, whatever the clutter. With more sides the
corners at side 0's ends are flatter and their diagonals point further down,
under side 0 (and a rack of more beams is wider), so a rack depth that
clears the square's ways does not clear the hexagon's: ``rack_depth_needed``
is the depth from which it does, for the settings as they are.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from world.settings import BodySettings, LayoutSettings, MoveSettings, WorldSettings

Point = tuple[float, float]
RACK_DEPTH = 1.0  # the paper's square's rack: this far beyond side 0's station, m
RACK_SPACING = 0.3  # ... with its slots this far apart, m

# Plain floats, no pymunk: `executive validate` checks a layout without
# loading physics. The world's own geometry (world.scene's corners and
# side_frame, World.station, World.corner_waypoint, world.skills.plan_corner)
# is the same arithmetic on Vec2d; tests/world/test_sides.py holds the two equal.


def _unit(x: float, y: float) -> Point:
    length = math.sqrt(x**2 + y**2)
    return (x / length, y / length) if length != 0 else (0.0, 0.0)


def corners(settings: WorldSettings) -> list[Point]:
    """The nominal corners (node positions), counter-clockwise from node 0."""
    lay = settings.layout
    x, y, s, n = lay.origin.x, lay.origin.y, lay.square_side, lay.sides
    if n == 4:
        return [(x, y), (x + s, y), (x + s, y + s), (x, y + s)]
    points = [(x, y)]
    for k in range(n - 1):
        turn = 2 * math.pi * k / n
        px, py = points[-1]
        points.append((px + s * math.cos(turn), py + s * math.sin(turn)))
    return points


def _normal(c: list[Point], k: int) -> Point:
    """Side k's outward normal."""
    (ax, ay), (bx, by) = c[k], c[(k + 1) % len(c)]
    dx, dy = _unit(bx - ax, by - ay)
    return (dy, -dx)


def station(settings: WorldSettings, side: int) -> Point:
    """Side ``side``'s base station: ``layout.station_offset`` out of its middle."""
    c, off = corners(settings), settings.layout.station_offset
    (ax, ay), (bx, by) = c[side], c[(side + 1) % len(c)]
    nx, ny = _normal(c, side)
    return ((ax + bx) / 2 + nx * off, (ay + by) / 2 + ny * off)


def corner_ways(settings: WorldSettings, node: int) -> list[Point]:
    """The planner's candidate waypoints round node ``node``'s corner, in the
    order it tries them: the corner waypoint (``station_offset`` out along
    both sides' normals), then ``move.plan_steps`` more out along the
    corner's diagonal, ``move.plan_step`` apart."""
    c, off, mv = corners(settings), settings.layout.station_offset, settings.move
    (px, py), (qx, qy) = _normal(c, node - 1), _normal(c, node)
    cx, cy = c[node]
    wx, wy = cx + (px + qx) * off, cy + (py + qy) * off
    dx, dy = _unit(wx - cx, wy - cy)
    return [(wx + dx * (mv.plan_step * i), wy + dy * (mv.plan_step * i))
            for i in range(mv.plan_steps + 1)]


def rack_spacing(settings: WorldSettings) -> float:
    """Between the rack's slots: ``layout.rack_spacing`` as given, or the
    square's 0.3 m, closer where that many beams would reach past side 0
    (the rack keeps ``rack_start`` from either end of it: beyond side 0's
    end the base's way round node 1 goes down under it)."""
    lay = settings.layout
    if lay.rack_spacing is not None:
        return lay.rack_spacing
    span = lay.square_side - 2 * lay.rack_start
    return min(RACK_SPACING, span / (lay.sides - 1)) if span > 0 else RACK_SPACING


def rack_slots(settings: WorldSettings, depth: float) -> list[Point]:
    """The centres of the beams on a rack ``depth`` beyond side 0's station."""
    lay, o = settings.layout, settings.layout.origin
    spacing = rack_spacing(settings)
    return [(o.x + lay.rack_start + spacing * i, o.y - lay.station_offset - depth)
            for i in range(lay.sides)]


def _base_box(settings: WorldSettings, at: Point, heading: float) -> list[Point]:
    """The corners of the base's box at ``at``, driving along ``heading``."""
    mv = settings.move
    dx, dy = math.cos(heading), math.sin(heading)
    half_l, half_w = mv.base_length / 2, mv.base_width / 2
    return [(at[0] + dx * a - dy * b, at[1] + dy * a + dx * b)
            for a in (-half_l, half_l) for b in (-half_w, half_w)]


def _hull(points: list[Point]) -> list[Point]:
    """The convex hull, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(set(points))

    def cross(o: Point, a: Point, b: Point) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[Point] = []
    upper: list[Point] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def _lowest_in_strip(hull: list[Point], x0: float, x1: float) -> float | None:
    """The lowest y of a convex polygon between x0 and x1 (None: it is not there)."""
    ys = [y for x, y in hull if x0 <= x <= x1]
    for (ax, ay), (bx, by) in zip(hull, hull[1:] + hull[:1], strict=True):
        for x in (x0, x1):
            if min(ax, bx) <= x <= max(ax, bx) and ax != bx:
                ys.append(ay + (by - ay) * (x - ax) / (bx - ax))
    return min(ys, default=None)


def swept_ways(settings: WorldSettings) -> list[list[Point]]:
    """What the base covers on its ways round the corners: for every corner
    and every candidate waypoint, each leg (station to waypoint, waypoint to
    the next station) as the hull of the base's box at its two ends (the
    base drives a leg with one heading)."""
    sides = settings.layout.sides
    swept = []
    for node in range(sides):
        home, goal = station(settings, (node - 1) % sides), station(settings, node)
        for way in corner_ways(settings, node):
            for a, b in ((home, way), (way, goal)):
                heading = math.atan2(b[1] - a[1], b[0] - a[0])
                swept.append(_hull(_base_box(settings, a, heading)
                                   + _base_box(settings, b, heading)))
    return swept


def rack_depth_needed(settings: WorldSettings) -> float:
    """The least ``layout.rack_depth`` at which every beam on the rack lies
    below every way the base can be planned round a corner (a beam's top is
    its tip's edge), with the planner's clearance (``move.clearance``)
    between them. It grows with the sides: their corners' ways dip under
    side 0. (Only the layout, the bodies and the planner's settings count,
    so it is kept for those: worlds of one mission share it.)"""
    return _rack_depth_needed(settings.layout, settings.bodies, settings.move)


@functools.lru_cache(maxsize=64)
def _rack_depth_needed(layout: LayoutSettings, bodies: BodySettings, move: MoveSettings) -> float:
    from world.settings import WorldSettings

    settings = WorldSettings.model_construct(layout=layout, bodies=bodies, move=move)
    half_width = max(bodies.beam_width / 2, bodies.tip_radius)  # the beams stand along y
    half_length = settings.beam_length / 2 + bodies.tip_radius
    strips = [(x - half_width, x + half_width) for x, _ in rack_slots(settings, 0.0)]
    left, right = strips[0][0], strips[-1][1]
    lowest = [math.inf] * len(strips)  # of the ways, in each beam's strip
    for hull in swept_ways(settings):
        xs = [x for x, _ in hull]
        if max(xs) < left or min(xs) > right:
            continue
        for i, (x0, x1) in enumerate(strips):
            y = _lowest_in_strip(hull, x0, x1)
            if y is not None and y < lowest[i]:
                lowest[i] = y
    # a beam's centre lies at origin.y - station_offset - depth, its top half_length above
    top = min(lowest) - move.clearance  # the highest a beam's top may be
    if top == math.inf:
        return 0.0
    return max(0.0, layout.origin.y - layout.station_offset + half_length - top)


def rack_depth(settings: WorldSettings) -> float:
    """``layout.rack_depth`` as given, or the square's 1.0 m, deeper where the
    ways round the corners need it (``rack_depth_needed``)."""
    lay = settings.layout
    if lay.rack_depth is not None:
        return lay.rack_depth
    return max(RACK_DEPTH, rack_depth_needed(settings))

"""Structures of 3 to 8 sides (`world.layout.sides`): regular polygons, the
square exactly as it was."""

import itertools
import math

import pytest
from pydantic import ValidationError

from world import World, WorldSettings, node_of
from world.scene import corners, side_frame


def settings(sides: int, **layout) -> WorldSettings:
    return WorldSettings.model_validate({"layout": {"sides": sides, **layout}})


def test_the_square_is_the_default_and_exactly_the_papers():
    s = WorldSettings()
    assert s.layout.sides == 4
    o, a = s.layout.origin, s.layout.square_side
    assert [tuple(c) for c in corners(s)] == [
        (o.x, o.y), (o.x + a, o.y), (o.x + a, o.y + a), (o.x, o.y + a)
    ]  # fmt: skip


@pytest.mark.parametrize("sides", [3, 5, 6, 7, 8])
def test_a_structure_is_a_closed_regular_polygon_counter_clockwise(sides):
    s = settings(sides)
    c = corners(s)
    assert len(c) == sides
    lengths = [(c[(k + 1) % sides] - c[k]).length for k in range(sides)]
    assert lengths == pytest.approx([s.layout.square_side] * sides)
    for k in range(sides):  # the outward normal points away from the centre
        centre = sum(c, start=c[0] * 0) / sides
        _, n = side_frame(s, k)
        middle = (c[k] + c[(k + 1) % sides]) / 2
        assert (middle - centre).dot(n) > 0
    turn = 2 * math.pi / sides
    d0, _ = side_frame(s, 0)
    d1, _ = side_frame(s, 1)
    assert d0.get_angle_between(d1) == pytest.approx(turn)


@pytest.mark.parametrize("sides", [3, 6, 8])
def test_a_world_has_a_node_and_a_beam_per_side(sides):
    world = World(settings(sides), seed=1)
    assert world.sides == sides
    assert len(world.scene.nodes) == len(world.scene.beams) == sides
    assert node_of(sides - 1, "second", sides) == 0
    assert node_of(sides - 1, "first", sides) == sides - 1


def test_a_world_refuses_a_side_it_lacks():
    world = World(settings(3))
    with pytest.raises(ValueError, match="the structure has 3 sides, no side 3"):
        world.start("eye.acquire", {"side": 3, "end": "first"})


@pytest.mark.parametrize("sides", [2, 9])
def test_sides_are_three_to_eight(sides):
    with pytest.raises(ValidationError):
        settings(sides)


def test_clutter_names_only_sides_and_corners_the_structure_has():
    with pytest.raises(ValidationError, match=r"the structure has 3 sides .*side 3, corner 4"):
        WorldSettings.model_validate({
            "layout": {"sides": 3},
            "clutter": {"occluded_views": [{"side": 3, "end": "first"}], "clear_corners": [4]},
        })  # fmt: skip


# -- the rack and the base's ways round the corners ---------------------------
def test_the_square_keeps_its_rack():
    world = World(WorldSettings(), seed=0)
    s = world.settings
    assert (s.rack_spacing, s.rack_depth) == (0.3, 1.0)
    o, lay = s.layout.origin, s.layout
    assert [tuple(b.position) for b in world.scene.beams] == [
        (o.x + lay.rack_start + 0.3 * i, o.y - lay.station_offset - 1.0) for i in range(4)
    ]


@pytest.mark.parametrize("sides", [5, 6, 7, 8])
def test_more_sides_keep_the_rack_under_side_0_and_lay_it_deeper(sides):
    s, square = settings(sides), WorldSettings()
    lay = s.layout
    last = lay.rack_start + s.rack_spacing * (sides - 1)
    assert last == pytest.approx(lay.square_side - lay.rack_start)  # as far from node 1
    assert s.rack_depth > square.rack_depth
    # an explicit value is kept as given
    explicit = settings(sides, rack_spacing=0.5, rack_depth=9.0)
    assert (explicit.rack_spacing, explicit.rack_depth) == (0.5, 9.0)


@pytest.mark.parametrize("sides", [3, 4, 5, 6, 8])
def test_the_layout_check_sees_the_world_s_geometry(sides):
    """world.layout works on plain floats (`validate` loads no physics): its
    stations and candidate ways round the corners are the world's."""
    from world import layout

    s = settings(sides, station_offset=1.1)
    world = World(s, seed=3)
    assert layout.corners(s) == [tuple(c) for c in corners(s)]
    for k in range(sides):
        assert layout.station(s, k) == tuple(world.station(k))
        first, *rest = layout.corner_ways(s, k)
        assert first == tuple(world.corner_waypoint(k))
        assert len(rest) == s.move.plan_steps


def _structure_hit_on_the_way(world: World, side: int, seen) -> set[str]:
    """What of the structure (a node, a beam still on the rack) the base's box
    touches anywhere on the way the planner plans from side ``side``'s station
    round the next corner, the clutter as ``seen`` (centre, size)."""
    from world.scene import CT_CLUTTER
    from world.skills import plan_corner

    sc, nxt = world.scene, (side + 1) % world.sides
    way, _ = plan_corner(world, nxt, world.station(side), seen)
    path = [world.station(side), way, world.station(nxt)]
    hit = set()
    for a, b in itertools.pairwise(path):
        steps = int((b - a).length / 0.01) + 1
        for i in range(steps + 1):
            world.teleport(sc.base, a + (b - a) * (i / steps), (b - a).angle)
            for query in sc.space.shape_query(sc.base_shape):
                body = query.shape.body
                if query.shape.collision_type == CT_CLUTTER:
                    continue
                if body in sc.nodes:
                    hit.add(f"node {sc.nodes.index(body)}")
                elif body in sc.beams and sc.beams.index(body) > side:  # the rest are docked
                    hit.add(f"beam {sc.beams.index(body)} on the rack")
    world.teleport(sc.base, path[0], (path[1] - path[0]).angle)
    return hit


@pytest.mark.parametrize("sides", [3, 4, 5, 6, 7, 8])
def test_no_planned_way_round_a_corner_meets_the_rack_or_a_node(sides):
    """Over many layouts (clutter drawn at the corners and the views), the
    system's planner, seeing the clutter as it does (with its perception
    noise), never plans the base into the structure: with the rack of the
    square's depth and spacing, five or more sides failed every layout."""
    import numpy as np

    s = settings(sides)
    noise = s.move.perception_noise
    for seed in range(40):
        world = World(s, seed)
        rng = np.random.default_rng(seed)
        exact = [(c.body.position, c.size) for c in world.scene.clutter]
        for side in range(sides):
            for seen in (exact, [(p + tuple(rng.normal(0.0, noise, 2)), z) for p, z in exact]):
                assert not _structure_hit_on_the_way(world, side, seen), (seed, side)


def test_the_square_s_rack_lies_in_the_hexagon_s_way_and_is_refused():
    """What the check above catches: the square's rack (its depth and
    spacing) under a hexagon, built past the settings' check, is in the way
    round node 1; the settings refuse it, at the depth."""
    from world.settings import LayoutSettings

    square_rack = LayoutSettings(sides=6, rack_spacing=0.3, rack_depth=1.0)
    world = World(WorldSettings.model_construct(layout=square_rack), seed=0)
    assert "beam 5 on the rack" in _structure_hit_on_the_way(world, 0, [])
    with pytest.raises(ValidationError) as refused:
        settings(6, rack_spacing=0.3, rack_depth=1.0)
    [error] = refused.value.errors()
    assert error["loc"] == ("layout", "rack_depth")
    assert "it needs at least 1.79 m" in error["msg"]


@pytest.mark.parametrize("sides", [3, 4, 5, 6, 7, 8])
def test_the_derived_depth_is_the_least_the_check_accepts(sides):
    s = settings(sides)
    assert settings(sides, rack_depth=s.rack_depth).rack_depth == s.rack_depth
    from world.layout import rack_depth_needed

    needed = rack_depth_needed(s)
    if needed > 1.0:  # the square's 1.0 m is deep enough for four sides and fewer
        with pytest.raises(ValidationError, match="lies in the base's way"):
            settings(sides, rack_depth=needed - 0.01)
    assert (needed > 1.0) == (sides > 4)

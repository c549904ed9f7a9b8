"""Structures of 3 to 8 sides (`world.layout.sides`): regular polygons, the
square exactly as it was."""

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

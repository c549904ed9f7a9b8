"""world.chipmunk makes the same Chipmunk calls as pymunk's own properties."""

import math

import pymunk
from pymunk import Vec2d

from world import World, chipmunk


def _state(body: pymunk.Body) -> tuple:
    bbs = tuple(tuple(s.bb) for s in sorted(body.shapes, key=id))
    return (*body.position, body.angle, *body.velocity, body.angular_velocity, bbs)


def _pair(body_type: int) -> tuple[pymunk.Space, pymunk.Body, pymunk.Body]:
    """Two identical spaces' bodies, moving, with an off-centre shape each."""
    space = pymunk.Space()
    bodies = []
    for _ in range(2):
        body = pymunk.Body(2.0, 3.0, body_type=body_type)
        body.position, body.angle = (0.3, -0.2), 0.4
        if body_type != pymunk.Body.STATIC:
            body.velocity, body.angular_velocity = (1.5, -0.5), 0.7
        space.add(body, pymunk.Circle(body, 0.1, (0.5, 0.0)))
        bodies.append(body)
    return space, bodies[0], bodies[1]


def test_place_leaves_a_body_as_pymunks_setters_do():
    for body_type in (pymunk.Body.DYNAMIC, pymunk.Body.KINEMATIC, pymunk.Body.STATIC):
        for angle in (None, 1.1):
            space, ours, theirs = _pair(body_type)
            chipmunk.place(space, ours, Vec2d(1.25, 0.75), angle)
            theirs.position = Vec2d(1.25, 0.75)
            if angle is not None:
                theirs.angle = angle
            if theirs.body_type != pymunk.Body.STATIC:
                theirs.velocity, theirs.angular_velocity = (0, 0), 0
            space.reindex_shapes_for_body(theirs)
            assert _state(ours) == _state(theirs), (body_type, angle)
            assert ours.position == (1.25, 0.75)


def test_position_and_the_motion_check_read_what_pymunk_reads():
    body = pymunk.Body(1.0, 1.0)
    body.position = (0.1, 0.2)
    assert chipmunk.position(body) == tuple(body.position)
    assert not chipmunk.any_moving((body,), 0.01, 0.1)
    body.velocity = (0.0, -0.02)
    assert chipmunk.any_moving((body,), 0.01, 0.1)
    body.velocity, body.angular_velocity = (0.0, 0.0), 0.2
    assert chipmunk.any_moving((body,), 0.01, 0.1)
    assert not chipmunk.any_moving((body,), 0.01, 0.3)


def test_a_settled_scene_stays_settled_until_something_moves_it():
    world = World(seed=0)
    world.step()
    before = world.physics_steps
    world.step()
    assert world.physics_steps == before  # nothing moves: no physics
    x = world.node_position(1).x
    world.scene.nodes[1].velocity = (0.1, 0.0)
    world.step()
    assert world.physics_steps == before  # the settle check is remembered
    world.velocities_changed()
    world.step()
    assert world.physics_steps > before
    assert world.node_position(1).x > x


def test_the_contact_readers_agree_with_pymunks_arbiter():
    space = pymunk.Space()
    shapes = []
    for x, vx in ((0.0, 1.0), (0.15, -1.0)):  # overlapping, closing
        body = pymunk.Body(1.0, 1.0)
        body.position, body.velocity = (x, 0.0), (vx, 0.0)
        shape = pymunk.Circle(body, 0.1)
        shape.collision_type = 7
        space.add(body, shape)
        shapes.append(shape)
    bystander = pymunk.Circle(space.static_body, 0.1, (5.0, 5.0))
    space.add(bystander)
    seen = []

    def post_solve(arb, space, data):
        seen.append((chipmunk.between(arb, *shapes), chipmunk.between(arb, *shapes[::-1]),
                     chipmunk.between(arb, shapes[0], bystander),
                     chipmunk.impulse_length(arb), arb.total_impulse.length))

    space.on_collision(7, 7, post_solve=post_solve)
    space.step(0.01)
    assert seen
    for ours, reversed_, other, length, theirs in seen:
        assert ours and reversed_ and not other
        assert length == theirs > 0


def test_the_arm_reaches_chipmunk_when_something_reads_it():
    world = World(seed=0)
    sc = world.scene
    before = tuple(sc.ee.position)
    world.place_arm((1.5, -0.25), 0.3)
    assert tuple(sc.ee.position) == before  # kept back: nothing read it yet
    assert world.arm_pose() == (Vec2d(1.5, -0.25), 0.3)  # the accessor gives it first
    for body in (sc.ctrl, sc.ee):
        assert (*body.position, body.angle, *body.velocity) == (1.5, -0.25, 0.3, 0.0, 0.0)
    world.place_arm((0.5, 0.25), -0.1)
    world.sync()
    assert tuple(sc.ctrl.position) == tuple(sc.ee.position) == (0.5, 0.25)
    # a physics step, a digest and the end of a run give it too
    for give in (lambda w: w._physics(1), lambda w: w.digest(),
                 lambda w: w.run("manipulator.move", {"side": 0})):
        world = World(seed=0)
        world.place_arm((1.5, -0.25), 0.3)
        give(world)
        assert world.scene.ee.angle != 0.0 and world._arm_pose is None


def test_a_kept_back_arm_leaves_the_physics_as_placing_it_at_once():
    held_back, at_once = World(seed=3), World(seed=3)
    for world in (held_back, at_once):
        world.scene.nodes[0].velocity = (0.05, 0.0)
        world.velocities_changed()
    for i in range(5):
        pose = ((0.1 * i, 0.2), 0.05 * i)
        held_back.place_arm(*pose)
        at_once.place_arm(*pose)
        at_once.sync()
        held_back.step()
        at_once.step()
    assert held_back.physics_steps == at_once.physics_steps > 0
    assert held_back.digest() == at_once.digest()


def test_step_is_pymunks_step():
    world = World(seed=2)
    world.scene.nodes[0].velocity = (0.3, 0.1)
    world.place_arm((1.0, 0.0), 0.2)
    world.sync()
    ours = world.scene.space
    theirs = ours.copy()
    for _ in range(50):
        chipmunk.step(ours, 0.01)
        theirs.step(0.01)
    def state(space: pymunk.Space) -> list:
        return [(*b.position, b.angle, *b.velocity, b.angular_velocity,
                 sorted(tuple(s.bb) for s in b.shapes)) for b in space.bodies]

    assert state(ours) == state(theirs)
    assert any(b.velocity != (0, 0) for b in ours.bodies)  # the steps moved something
    assert not ours._locked


def test_step_refuses_a_callback_that_changes_the_space():
    space, body, _ = _pair(pymunk.Body.DYNAMIC)
    space.step(0.01)  # pymunk checks the new bodies first
    space.on_collision(post_solve=lambda arb, space, data: space.add(pymunk.Body()))
    body.position = (0.3, -0.2)  # the two bodies overlap
    try:
        chipmunk.step(space, 0.01)
    except RuntimeError as e:
        assert "changed the space" in str(e)
    else:
        raise AssertionError("a queued change went unnoticed")


def test_distance_is_vec2ds():
    _, one, other = _pair(pymunk.Body.DYNAMIC)
    other.position = (0.7, 0.4)
    assert chipmunk.distance(one, other, (0.02, 0)) == (
        one.position - other.local_to_world((0.02, 0))).length


def test_place_skips_zeroing_only_the_velocities_known_to_be_zero():
    space, body, _ = _pair(pymunk.Body.DYNAMIC)
    still: set[pymunk.Body] = set()
    chipmunk.place(space, body, (0.1, 0.1), None, still)
    assert body.velocity == (0, 0) and body.angular_velocity == 0 and still == {body}
    body.velocity = (1.0, 0.0)  # behind the caller's back: it trusts ``still``
    chipmunk.place(space, body, (0.2, 0.1), None, still)
    assert body.velocity == (1.0, 0.0) and body.position == (0.2, 0.1)


def test_a_teleport_after_a_physics_step_zeroes_the_speed_it_gave():
    world = World(seed=0)
    beam, node = world.scene.beams[0], world.scene.nodes[0]
    node.velocity = (2.0, 0.0)
    world.velocities_changed()
    world.teleport(beam, world.node_position(0) + Vec2d(0.15, 0.0), math.pi / 2)  # in its way
    world._physics(6)  # the node hits the beam
    assert beam.velocity.length > 0.01
    world.teleport(beam, (0.0, -2.0), 0.0)
    assert beam.velocity == (0, 0) and beam.angular_velocity == 0
    beam.velocity = (0.5, 0.0)  # set outside the world, as its docstring asks
    world.velocities_changed()
    world.teleport(beam, (0.0, -2.5), 0.0)
    assert beam.velocity == (0, 0)


def test_touches_is_whether_shape_query_finds_anything():
    world = World(seed=4)  # clutter on the plane
    sc = world.scene
    assert not any(shape.sensor for shape in sc.space.shapes)  # else touching is not hitting
    found = set()
    for x in range(-10, 40):
        for y in range(-10, 40, 3):
            world.teleport(sc.base, (0.1 * x, 0.1 * y), 0.3 * x)
            hit = bool(sc.space.shape_query(sc.base_shape))
            assert chipmunk.touches(sc.space, sc.base_shape) == hit
            found.add(hit)
    assert found == {True, False}


def test_first_hit_elsewhere_reads_pymunks_segment_query():
    from world.scene import LOS_FILTER

    world = World(seed=4)
    sc = world.scene
    mine = (sc.nodes[1], sc.beams[0])
    answers = set()
    for x in range(-5, 20):
        for y in range(-5, 20, 2):
            start, end = (0.1 * x, 0.1 * y), (1.3 - 0.07 * x, 0.05 * y)
            hit = sc.space.segment_query_first(start, end, 0.0, LOS_FILTER)
            theirs = hit is not None and hit.shape.body not in mine
            assert chipmunk.first_hit_elsewhere(sc.space, start, end, LOS_FILTER, mine) == theirs
            answers.add((hit is None, theirs))
    assert answers == {(True, False), (False, False), (False, True)}  # each case met

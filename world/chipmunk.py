"""Chipmunk called directly on the world's hot paths.

pymunk's ``Body`` properties go through Python descriptors and a
``__setattr__`` mixin (about 0.7 us per read or write), and its step and
queries build Python answers around Chipmunk's: a mission pays them tens of
thousands of times. These functions make the Chipmunk calls the pymunk code
they replace makes, with the same arguments, so the state they leave is bit
for bit the same; they only leave out what changes nothing (setting a zero
velocity a body holds already, building an answer nobody reads). They rely
on pymunk internals (``Body._body``, ``Body._shapes``, ``Shape._shape``,
``Space._space`` and its step's bookkeeping) of the pinned pymunk ~= 7.4;
tests/world/test_chipmunk.py checks them against pymunk's own calls.
"""

from __future__ import annotations

import math

import pymunk
from pymunk._chipmunk import ffi, lib

_STATIC = pymunk.Body.STATIC
_ZERO_OWNER = ffi.new("cpVect *")  # (0.0, 0.0): a ready struct converts faster than (0, 0)
_ZERO = _ZERO_OWNER[0]
_set_position = lib.cpBodySetPosition
_set_angle = lib.cpBodySetAngle
_set_velocity = lib.cpBodySetVelocity
_set_angular_velocity = lib.cpBodySetAngularVelocity
_get_type = lib.cpBodyGetType
_reindex = lib.cpSpaceReindexShapesForBody
_get_position = lib.cpBodyGetPosition
_get_angle = lib.cpBodyGetAngle
_get_velocity = lib.cpBodyGetVelocity
_get_angular_velocity = lib.cpBodyGetAngularVelocity
_local_to_world = lib.cpBodyLocalToWorld
_space_step = lib.cpSpaceStep
_shape_query = lib.cpSpaceShapeQuery
_segment_query_first = lib.cpSpaceSegmentQueryFirst
_shape_body = lib.cpShapeGetBody
_SEGMENT_INFO = ffi.new("cpSegmentQueryInfo *")  # cpSpaceSegmentQueryFirst's out-parameter
_arbiter_shapes = lib.cpArbiterGetShapes
_total_impulse = lib.cpArbiterTotalImpulse
_SHAPE_A = ffi.new("cpShape *[1]")  # cpArbiterGetShapes' out-parameters
_SHAPE_B = ffi.new("cpShape *[1]")


def place(
    space: pymunk.Space,
    body: pymunk.Body,
    position: tuple[float, float],
    angle: float | None = None,
    still: set[pymunk.Body] | None = None,
) -> None:
    """``body.position = position`` (then ``body.angle = angle``), velocities
    zeroed unless the body is static, its shapes reindexed in ``space``.

    ``still``: the bodies whose velocities are zero already (so they are not
    set again: setting a value it holds leaves a body as it was); the body
    placed joins them.
    """
    ptr = body._body
    _set_position(ptr, position)
    if angle is not None:
        _set_angle(ptr, angle)
    if still is None or body not in still:
        if _get_type(ptr) != _STATIC:
            _set_velocity(ptr, _ZERO)
            _set_angular_velocity(ptr, 0.0)
        if still is not None:
            still.add(body)
    if body._shapes:
        _reindex(space._space, ptr)


def position(body: pymunk.Body) -> tuple[float, float]:
    """``body.position`` as a plain pair."""
    p = _get_position(body._body)
    return p.x, p.y


def angle(body: pymunk.Body) -> float:
    """``body.angle``."""
    return _get_angle(body._body)


def local_to_world(body: pymunk.Body, local: tuple[float, float]) -> tuple[float, float]:
    """``body.local_to_world(local)`` as a plain pair."""
    p = _local_to_world(body._body, local)
    return p.x, p.y


def set_position(body: pymunk.Body, position: tuple[float, float]) -> None:
    """``body.position = position`` (shapes not reindexed)."""
    _set_position(body._body, position)


def set_velocity(body: pymunk.Body, velocity: tuple[float, float]) -> None:
    """``body.velocity = velocity``."""
    _set_velocity(body._body, velocity)


def step(space: pymunk.Space, dt: float) -> None:
    """``space.step(dt)``: the same ``cpSpaceStep``, without pymunk's Python
    around it when it has nothing to do (no body added to check, no shape
    removed to keep alive, not threaded; a callback that queues changes is refused)."""
    if space._bodies_to_check or space._removed_shapes or space.threaded:
        space.step(dt)
        return
    space._locked = True
    try:
        _space_step(space._space, dt)
    finally:
        space._locked = False
    if space._add_later or space._remove_later or space._post_step_callbacks:
        raise RuntimeError("a callback changed the space during a step: use space.step")


def distance(body: pymunk.Body, other: pymunk.Body, local: tuple[float, float]) -> float:
    """Vec2d's ``(body.position - other.local_to_world(local)).length``."""
    p = _get_position(body._body)
    q = _local_to_world(other._body, local)
    return math.sqrt((p.x - q.x) ** 2 + (p.y - q.y) ** 2)


def any_moving(bodies: tuple[pymunk.Body, ...], speed: float, spin: float) -> bool:
    """Does any of ``bodies`` move faster than ``speed`` along x or y, or turn
    faster than ``spin``?"""
    for body in bodies:
        ptr = body._body
        v = _get_velocity(ptr)
        if abs(v.x) > speed or abs(v.y) > speed or abs(_get_angular_velocity(ptr)) > spin:
            return True
    return False


def touches(space: pymunk.Space, shape: pymunk.Shape) -> bool:
    """Does ``shape`` touch a shape of ``space``, sensors aside (what
    ``space.shape_query(shape)`` finds, without building its answer)?"""
    return bool(_shape_query(space._space, shape._shape, ffi.NULL, ffi.NULL))


def first_hit_elsewhere(
    space: pymunk.Space,
    start: tuple[float, float],
    end: tuple[float, float],
    shape_filter: pymunk.ShapeFilter,
    bodies: tuple[pymunk.Body, ...],
) -> bool:
    """Does the segment ``start``-``end`` hit a shape first, and one on none of
    ``bodies``? (``space.segment_query_first(start, end, 0.0, shape_filter)``
    is not None and its shape's body not in ``bodies``.)"""
    shape = _segment_query_first(space._space, start, end, 0.0, shape_filter, _SEGMENT_INFO)
    if shape == ffi.NULL:
        return False
    body = _shape_body(shape)
    return all(body != b._body for b in bodies)


def between(arbiter: pymunk.Arbiter, one: pymunk.Shape, other: pymunk.Shape) -> bool:
    """Is ``arbiter`` the contact of ``one`` and ``other`` (in either order)?"""
    _arbiter_shapes(arbiter._arbiter, _SHAPE_A, _SHAPE_B)
    a, b, x, y = _SHAPE_A[0], _SHAPE_B[0], one._shape, other._shape
    return (a == x and b == y) or (b == x and a == y)


def impulse_length(arbiter: pymunk.Arbiter) -> float:
    """``arbiter.total_impulse.length``."""
    v = _total_impulse(arbiter._arbiter)
    return math.sqrt(v.x**2 + v.y**2)

"""The concrete actions: one ``ActionRun`` subclass per skill of ``ACTIONS``.

Each is a small controller over phases. Autonomous and teleoperated attempts
share the controller; an operator changes its pace (the attempt's target
duration, from their learning curve) and its precision (their placement
errors instead of the eye's estimate; a slip is a gross placement error).
Whether an attempt succeeds is decided by the physics or the geometry, never
by a draw on the result.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pymunk
from pymunk import Vec2d

from world import chipmunk
from world.actions import TIME_EPS, ActionRun, Verdict, node_of
from world.scene import CT_CLUTTER, LOS_FILTER, side_frame

if TYPE_CHECKING:  # pragma: no cover
    from world.core import World

# Numerical guards, not settings. A duration or a length below these is taken
# as zero (they keep divisions and loops finite); a teleoperated eye moves at
# least this fast, so that it gets to its goal however long the operator takes.
MIN_DURATION = 1e-6  # s
MIN_LENGTH = 1e-12  # m
MIN_EYE_SPEED = 1e-3  # m/s


def _ok(detail: str) -> Verdict:
    return Verdict("success", detail)


def _fail(detail: str) -> Verdict:
    return Verdict("failure", detail)


def _angle_diff(a: float, b: float) -> float:
    return (b - a + math.pi) % (2 * math.pi) - math.pi


def _unit(rng: np.random.Generator) -> Vec2d:
    a = float(rng.uniform(0, 2 * math.pi))
    return Vec2d(math.cos(a), math.sin(a))


def _sign(rng: np.random.Generator) -> int:
    """+1 or -1, a fair coin."""
    return 1 if rng.random() < 0.5 else -1


def _step_toward(
    p: tuple[float, float], goal: tuple[float, float], step: float
) -> tuple[tuple[float, float], bool]:
    """(``goal``, True) when it is within ``step`` of ``p``; otherwise (``step``
    along the way, False). The controllers' hot paths move on plain pairs: this
    is Vec2d's arithmetic of ``p + (goal - p).normalized() * step``."""
    px, py = p
    gx, gy = goal
    vx, vy = gx - px, gy - py
    length = math.sqrt(vx**2 + vy**2)
    if length <= step:
        return goal, True
    return (px + vx / length * step, py + vy / length * step), False


class _Paced(ActionRun):
    """Common start: an operator's target duration and slip for this attempt."""

    slip = False

    def _pace(self, autonomous_time: float) -> float:
        if self.operator is None:
            self.slip = False
            return autonomous_time
        t, self.slip = self.operator.draw_attempt(self.skill, self.rng)
        return t


# ---------------------------------------------------------------- grasp
class Grasp(_Paced):
    """The operator places beam ``side`` in the grip (pre-scripted step 1)."""

    def on_start(self) -> Verdict | None:
        w, k = self.world, self.params["side"]
        op = self.operator
        assert op is not None  # World.start refuses an autonomous grasp
        if w.held is not None:
            return _fail(f"gripper already holds beam {w.held}")
        if w.base_side != k:
            return _fail(f"manipulator is at side {w.base_side}'s station, not side {k}'s")
        tele = w.settings.teleop
        self.T = self._pace(0.0)
        err = op.placement_error(self.rng, tele.grasp_scale)[0]
        if self.slip:
            err += tele.grasp_slip * _sign(self.rng)
        self.offset = float(err)
        self.phase = "placing"
        return None

    def on_step(self, dt: float) -> Verdict | None:
        if self.elapsed + TIME_EPS < self.T:
            self.sleep_until(self.T)
            return None
        w, k = self.world, self.params["side"]
        if abs(self.offset) > w.settings.manipulator.seat_tolerance:
            _carry_pose(w, k)
            return _fail(f"beam not seated in the grip ({self.offset * 1000:+.0f} mm)")
        seat_beam(w, k, self.offset)
        return _ok(f"beam {k} in the grip")


def _carry_pose(w: World, k: int) -> None:
    """Put beam k where the arm carries it to dock its first end (unless an
    end is latched already: then it stays where it is)."""
    if any(key[0] == k for key in w.latches):
        return
    arm, sc = w.settings.manipulator, w.scene
    d, n = side_frame(w.settings, k)
    reach = w.settings.bodies.node_radius + w.settings.bodies.tip_radius
    tip = w.nominal_corner(k) + d * (reach + arm.standoff)
    centre = tip + d * (w.settings.beam_length / 2) + n * w.settings.layout.carry_offset
    w.teleport(sc.beams[k], centre, d.angle)


def seat_beam(w: World, k: int, offset: float) -> None:
    """Beam k in the grip, `offset` along it from its centre."""
    _carry_pose(w, k)
    sc = w.scene
    beam = sc.beams[k]
    grip = beam.local_to_world((offset, 0))
    w.teleport(sc.ctrl, grip, beam.angle)
    w.teleport(sc.ee, grip, beam.angle)
    w.attach_grip(k, offset)


# -------------------------------------------------------------- acquire
def line_of_sight(
    world: World,
    eye: tuple[float, float],
    heading: float,
    point: tuple[float, float],
    bodies: tuple[pymunk.Body, ...],
) -> str | None:
    """None when ``point`` is seen from ``eye``; otherwise why not. On plain
    pairs: Vec2d's arithmetic of to = point - eye, to.length, to.angle."""
    es = world.settings.eye
    (px, py), (ex, ey) = point, eye
    dx, dy = px - ex, py - ey
    if math.sqrt(dx**2 + dy**2) > es.range:
        return "target out of range"
    if abs(_angle_diff(heading, math.atan2(dy, dx))) > math.radians(es.fov_deg) / 2:
        return "target out of the field of view"
    if chipmunk.first_hit_elsewhere(world.scene.space, eye, point, LOS_FILTER, bodies):
        return "line of sight blocked"
    return None


def targets_blocked(world: World, side: int, end: str, eye: tuple[float, float]) -> str | None:
    """None when the eye at ``eye``, looking at them, sees both targets: the
    node beam ``side``'s ``end`` docks into and that tip (only their bodies do
    not block the view)."""
    node = node_of(side, end, world.sides)
    sc = world.scene
    nx, ny = chipmunk.position(sc.nodes[node])
    tx, ty = world.tip_position(side, end)
    ex, ey = eye
    # Vec2d's ((node + tip) / 2 - eye).angle
    heading = math.atan2((ny + ty) / 2 - ey, (nx + tx) / 2 - ex)
    bodies = (sc.nodes[node], sc.beams[side])
    for p in ((nx, ny), (tx, ty)):
        why = line_of_sight(world, eye, heading, p, bodies)
        if why is not None:
            return why
    return None


class Acquire(_Paced):
    """The roving eye acquires beam ``side``'s ``end`` and the node it docks into."""

    def _blocked(self, eye: tuple[float, float]) -> str | None:
        return targets_blocked(self.world, self.params["side"], self.params["end"], eye)

    def on_start(self) -> Verdict | None:
        w, k, end = self.world, self.params["side"], self.params["end"]
        es = w.settings.eye
        w.clear_acquisitions()  # the eye servos on what it sees: moving it loses the others
        if self.operator is None:
            angles = es.retry_angles_deg  # positive: away from the side's middle
            sign = -1.0 if end == "first" else 1.0
            angle = sign * angles[self.failures_before % len(angles)]
            self.goal = w.viewpoint(k, end, angle)
            self.speed = es.speed
        else:
            tele = w.settings.teleop
            T = self._pace(0.0)
            limit, step = tele.view_limit_deg, tele.view_step_deg
            candidates = sorted(range(-limit, limit + 1, step), key=lambda a: (abs(a), a))
            goal = w.viewpoint(k, end, 0.0)
            for a in candidates:  # a person sees the clutter and picks a clear view
                v = w.viewpoint(k, end, float(a))
                if self._blocked(v) is None:
                    goal = v
                    break
            goal = goal + Vec2d(*self.operator.placement_error(self.rng, tele.acquire_scale))
            if self.slip:
                goal = w.viewpoint(k, end, 0.0) + _unit(self.rng) * tele.acquire_slip
            self.goal = goal
            travel = max(tele.eye_travel_time, T - es.frames * es.frame_time)
            self.speed = max(MIN_EYE_SPEED, (goal - w.scene.eye.position).length / travel)
        self.phase = "travel"
        self.count = 0
        self.look = 0.0
        self.next_frame = 0.0
        self.why = "line of sight blocked"
        return None

    def on_step(self, dt: float) -> Verdict | None:
        w = self.world
        es = w.settings.eye
        eye = w.scene.eye
        if self.phase == "travel":
            k, end = self.params["side"], self.params["end"]
            nx, ny = chipmunk.position(w.scene.nodes[node_of(k, end, w.sides)])
            tx, ty = w.tip_position(k, end)
            (x, y), there = _step_toward(chipmunk.position(eye), self.goal, self.speed * dt)
            # looking at the middle of its targets: ((node + tip) / 2 - pos).angle
            w.teleport(eye, (x, y), math.atan2((ny + ty) / 2 - y, (nx + tx) / 2 - x))
            if there:
                self.phase = "look"
            return None
        self.look += dt
        if self.look + TIME_EPS >= self.next_frame:
            self.next_frame += es.frame_time
            jx, jy = self.rng.normal(0.0, es.jitter, size=2)
            ex, ey = chipmunk.position(eye)
            why = self._blocked((ex + jx, ey + jy))  # Vec2d's eye.position + Vec2d(*jitter)
            if why is None:
                self.count += 1
            else:
                self.count, self.why = 0, why
            if self.count >= es.frames:
                k, end = self.params["side"], self.params["end"]
                node = w.node_position(node_of(k, end, w.sides))
                w.record_acquisition(k, end, (node - eye.position).length)
                return _ok("acquired")
        if self.look + TIME_EPS >= es.timeout:
            return _fail(self.why)
        return None


# ---------------------------------------------------------------- crane
class Brace(_Paced):
    """The crane braces the node beam ``side``'s ``end`` docks into: it opens its
    grasp on any other node first (the paper's step 6 in one task), moves the
    hook over the node, grasps it from above and holds it."""

    def on_start(self) -> Verdict | None:
        w = self.world
        n = self.node = node_of(self.params["side"], self.params["end"], w.sides)
        cr, tele = w.settings.crane, w.settings.teleop
        hook = w.scene.hook
        self.notes["freed"] = False
        if self.operator is not None and w.crane_stuck:
            w.free_crane()  # the operator's intervention
            self.notes["freed"] = True
        self.stuck_at: float | None = None
        if w.braced(n) and not w.crane_stuck:
            self.T, self.rel, self.travel = cr.check_time, 0.0, 0.0
            self.phase = "check"
            return None
        other = (w.brace is not None and w.brace[0] != n) or (
            w.crane_belief is not None and w.crane_belief != n)
        node = w.node_position(n)
        if self.operator is None:
            self.rel = cr.release_time if other else 0.0
            self.goal = node + Vec2d(*self.rng.normal(0.0, cr.goal_noise, size=2))
            belief = w.crane_belief_pos if w.crane_belief_pos is not None else hook.position
            self.travel = (self.goal - belief).length / cr.speed
            self.T = self.rel + self.travel + cr.grasp_time
            self.speed = cr.speed
            if w.crane_stuck:
                self.stuck_at = 0.0
            elif self.rng.random() < cr.stuck_probability:
                u = float(self.rng.uniform(cr.stuck_from, cr.stuck_until))
                self.stuck_at = self.rel + u * (self.travel + cr.grasp_time)
        else:
            self.T = self._pace(0.0)
            err = Vec2d(*self.operator.placement_error(self.rng, tele.brace_scale))
            if self.slip:
                err += _unit(self.rng) * tele.brace_slip
            self.goal = node + err
            self.rel = min(cr.release_time, tele.brace_release_share * self.T) if other else 0.0
            dwell = min(cr.grasp_time, tele.brace_grasp_share * self.T)
            self.travel = self.T - self.rel - dwell
            self.speed = (self.goal - hook.position).length / max(self.travel, MIN_DURATION)
        self.phase = "release" if self.rel > 0 else "travel"
        return None

    def on_step(self, dt: float) -> Verdict | None:
        w, n = self.world, self.node
        t = self.elapsed
        if self.phase == "release" and t + TIME_EPS >= self.rel:
            w.clear_brace()  # the gripper opens even when the gantry is stuck
            w.crane_believes_free()
            self.phase = "travel"
        if self.stuck_at is not None and t + TIME_EPS >= self.stuck_at and not w.crane_stuck:
            w.stick_crane(n)
        if self.phase == "travel" and not w.crane_stuck and t + TIME_EPS >= self.rel:
            hook = w.scene.hook
            w.teleport(hook, _step_toward(chipmunk.position(hook), self.goal, self.speed * dt)[0])
        if t + TIME_EPS < self.T:
            if self.phase == "travel" and t + TIME_EPS >= self.rel + self.travel:
                self.phase = "grasp"
            self._doze(t)
            return None
        freed = "freed the stuck crane; " if self.notes["freed"] else ""
        if self.phase == "check":
            return Verdict("success", "already braced", noop=True)
        w.crane_believes_braced(n, Vec2d(*self.goal))
        if w.crane_stuck:  # the system cannot tell: it reports what it commanded
            return _ok("braced")
        hook = w.scene.hook
        if (hook.position - w.node_position(n)).length > w.settings.crane.hook_tolerance:
            w.crane_believes_free()
            return _fail(freed + "hook missed the node")
        w.set_brace(n)
        w.crane_believes_braced(n, Vec2d(*hook.position))
        return _ok(freed + "braced")

    def _doze(self, t: float) -> None:
        """Sleep to the next deadline when nothing can happen before it: not while
        the hook travels, nor once the crane may stick (it sticks again if an
        operator frees it meanwhile)."""
        if self.phase == "travel":
            return
        deadline = self.rel if self.phase == "release" else self.T
        if self.stuck_at is not None:
            if t + TIME_EPS >= self.stuck_at:
                return
            deadline = min(deadline, self.stuck_at)
        self.sleep_until(deadline)


class ReleaseBrace(_Paced):
    """The crane opens its grasp on the node of beam ``side``'s ``end``."""

    def on_start(self) -> Verdict | None:
        w = self.world
        n = self.node = node_of(self.params["side"], self.params["end"], w.sides)
        self.notes["freed"] = False
        if self.operator is not None and w.crane_stuck:
            w.free_crane()
            self.notes["freed"] = True
        if not (w.braced(n) or w.crane_belief == n):
            return _fail(f"crane is not holding node {n}")
        self.T = self._pace(w.settings.crane.release_time)
        self.phase = "release"
        return None

    def on_step(self, dt: float) -> Verdict | None:
        if self.elapsed + TIME_EPS < self.T:
            self.sleep_until(self.T)
            return None
        w, n = self.world, self.node
        if w.braced(n):
            w.clear_brace()
        w.crane_believes_free()
        return _ok("freed the stuck crane; released" if self.notes["freed"] else "released")


# ----------------------------------------------------------------- dock
class Dock(_Paced):
    """Visual servoing of a beam end into its node; the latch decides."""


    def on_start(self) -> Verdict | None:
        w, k, end = self.world, self.params["side"], self.params["end"]
        s = w.settings
        arm, bd, tele = s.manipulator, s.bodies, s.teleop
        self.recover = 0.0
        if w.held is None and w.dropped_beam == k:
            # A catastrophic failure before: the beam is recovered into the
            # grip (a repair, which takes its time) and docking goes on.
            seat_beam(w, k, 0.0)
            self.recover = arm.repair_time
        if w.held != k:
            return _fail(f"not holding beam {k}")
        if (k, end) in w.latches:
            return Verdict("success", "already latched", noop=True)
        if end == "second" and (k, "first") not in w.latches:
            return _fail("first end not latched")
        dist = w.acquired.get((k, end))
        if dist is None and self.operator is None:  # an operator sees the workspace
            return _fail(f"no pose estimate: beam {k} {end} end not acquired")
        self.node = node = node_of(k, end, w.sides)
        self.latched = False
        self.peak = 0.0
        self.count = 0
        self.lateral: float | None = None
        self.fix = 0.0
        T: float | None
        if self.operator is None:
            assert dist is not None  # checked above
            scale = dist / s.layout.view_distance
            err = self.trial.bias * scale + self.rng.normal(
                0.0, arm.noise_scale * scale, size=2
            )
            w.set_hand_mass(bd.ee_mass)
            self.drops = False  # the system drops a beam only as the physics makes it
            T = None
        else:
            T = self._pace(0.0)
            err = self.operator.placement_error(self.rng, tele.dock_scale)
            if self.slip:
                sign = _sign(self.rng)
                err = err + np.array([0.0, sign * tele.dock_slip * arm.lateral_tolerance])
            w.set_hand_mass(self.operator.profile.hand_mass)
            self.drops = bool(self.rng.random() < self.operator.profile.drop_rate)
            noticed = self.operator.notices(w, self.skill, self.params)
            if w.crane_stuck and not w.braced(node) and noticed:
                self.fix = self.operator.true_expected_time("crane.brace")
        self.err = np.asarray(err, dtype=float)
        self.phase = "repair" if self.recover > 0 else "fix crane" if self.fix > 0 else "transport"
        self.repair_detail = "; ".join(
            what for what, spent in (("beam recovered into the grip", self.recover),
                                     ("the operator freed the stuck crane", self.fix))
            if spent > 0)
        self.repair = self.recover + self.fix  # the outcome's: none of it is docking
        self._plan(T)
        return None

    def _plan(self, T: float | None) -> None:
        """The transport's end pose and duration (``T``: a teleoperated attempt's
        target duration; None: the autonomous servo's pace)."""
        w, k, end = self.world, self.params["side"], self.params["end"]
        s = w.settings
        arm, bd = s.manipulator, s.bodies
        h = s.beam_length / 2
        off = w.grip_offset
        N = w.node_position(self.node)
        self.node_start = Vec2d(*N)
        reach = bd.node_radius + bd.tip_radius
        self.first = end == "first"
        if end == "first":
            d, _ = side_frame(s, k)
            u = -d
        else:
            self.pivot = w.tip_position(k, "first")
            u = (N - self.pivot).normalized()
        perp = Vec2d(-u.y, u.x)
        nhat = N + u * float(self.err[0]) + perp * float(self.err[1])
        if end == "second":
            u = (nhat - self.pivot).normalized()
        self.u = u
        if end == "first":
            theta = (-u).angle
            tip0 = nhat - u * (reach + arm.standoff)
            centre0 = tip0 - u * h
        else:
            theta = u.angle
            centre0 = self.pivot + u * h
            tip0 = centre0 + u * h
        ee0 = centre0 + Vec2d(off, 0).rotated(theta)
        tip1 = nhat - u * (reach - arm.press_depth)
        self.ee1 = ee0 + (tip1 - tip0)
        self.ee0, self.theta = ee0, theta
        self.from_pos, self.from_angle = w.arm_pose()
        self.to_ee0 = ee0 - self.from_pos
        self.swing = h + off  # the second end's grip, from the pivot
        self.back = -u * arm.insert_speed
        dtheta = _angle_diff(self.from_angle, theta)
        self.dtheta = dtheta
        move = (ee0 - self.from_pos).length + abs(dtheta) * h
        insert = (self.ee1 - ee0).length / arm.insert_speed
        if T is None:
            self.t_transport = move / arm.transport_speed + arm.servo_time
        else:
            tele = s.teleop
            # the crane's fixing comes before and apart: T is docking's alone
            self.t_transport = max(tele.dock_transport_time, T - insert - tele.dock_press_time)
        self.tp = 0.0

    def _pose(self, f: float) -> tuple[tuple[float, float], float]:
        """The arm's pose a share ``f`` of the way through the transport."""
        if self.first:
            # Vec2d's from_pos + (ee0 - from_pos) * f
            (x, y), (dx, dy) = self.from_pos, self.to_ee0
            return (x + dx * f, y + dy * f), self.from_angle + self.dtheta * f
        ang = self.from_angle + self.dtheta * f
        # Vec2d's pivot + Vec2d(h + grip_offset, 0).rotated(ang)
        (x, y), r = self.pivot, self.swing
        cos, sin = math.cos(ang), math.sin(ang)
        return (x + (r * cos - 0 * sin), y + (r * sin + 0 * cos)), ang

    def _start_insert(self) -> None:
        w, k, end = self.world, self.params["side"], self.params["end"]
        w.watch_contact(w.scene.tips[k][end], w.scene.node_shapes[self.node])
        self.needs_physics = True
        w.monitor(self)
        self.phase = "insert"
        self.t_press = 0.0
        arm = w.settings.manipulator  # what each physics step reads, bound once
        self.probe, self.latch_force, self.latch_frames = (
            w.scene.probe, arm.latch_force, arm.latch_frames)

    def on_physics_step(self, dt: float) -> None:
        if self.latched or self.world.held != self.params["side"]:
            return
        f = self.probe.force  # world.contact_force
        if f > self.peak:
            self.peak = f
        self.count = self.count + 1 if f >= self.latch_force else 0
        if self.count >= self.latch_frames:
            w, arm = self.world, self.world.settings.manipulator
            k, end = self.params["side"], self.params["end"]
            beam = w.scene.beams[k]
            axis = Vec2d(1, 0).rotated(beam.angle)
            tip = w.tip_position(k, end)
            self.lateral = abs(axis.cross(w.node_position(self.node) - tip))
            if self.lateral <= arm.lateral_tolerance:
                w.latch(k, end, self.node)
                self.latched = True
                w.set_arm_velocity((0, 0))

    def _stop(self) -> None:
        self.world.set_arm_velocity((0, 0))
        self.world.unwatch_contact()
        self.needs_physics = False

    def on_abort(self) -> None:
        self._stop()

    def on_step(self, dt: float) -> Verdict | None:
        w = self.world
        if w.held != self.params["side"]:
            self._stop()
            return Verdict("catastrophic", "grip overloaded: beam dropped")
        if self.latched:
            self._stop()
            w.relax_arm()
            return _ok("latched")
        phase = self.phase
        if phase == "transport":  # the most frequent phase first
            tp = self.tp = self.tp + dt
            f = min(1.0, tp / self.t_transport) if self.t_transport > 0 else 1.0
            position, angle = self._pose(f)
            w.place_arm(position, angle)
            if f >= 1.0:
                self._start_insert()
            return None
        # The waits read the grip and the latch, which only the physics changes.
        if phase == "repair":
            if self.elapsed + TIME_EPS >= self.recover:
                self.phase = "fix crane" if self.fix > 0 else "transport"
            else:
                self.sleep_until(self.recover)
            return None
        if phase == "fix crane":
            if self.elapsed + TIME_EPS >= self.recover + self.fix:
                w.brace_by_hand(self.node)
                self.phase = "transport"
            else:
                self.sleep_until(self.recover + self.fix)
            return None
        arm = w.settings.manipulator
        if phase == "insert":
            if self.drops:  # the operator's grip gives as the beam goes in
                w.drop_beam()
                self._stop()
                return Verdict("catastrophic", "the operator dropped the beam")
            # Vec2d's rem = ee1 - ctrl.position; rem / dt or rem.normalized() * speed
            (ex, ey), (cx, cy) = self.ee1, w.arm_control_position()
            rx, ry = ex - cx, ey - cy
            length, speed = math.sqrt(rx**2 + ry**2), arm.insert_speed
            if length <= speed * dt:
                w.set_arm_velocity((rx / dt, ry / dt))
                self.phase = "press"
            else:
                w.set_arm_velocity((rx / length * speed, ry / length * speed))
            return None
        if phase == "press":
            w.set_arm_velocity((0, 0))
            self.t_press += dt
            if self.t_press + TIME_EPS >= arm.press_timeout:
                self.phase = "backoff"
                self.t_back = 0.0
            return None
        # backoff
        self.t_back += dt
        if self.t_back <= arm.backoff / arm.insert_speed + TIME_EPS:
            w.set_arm_velocity(self.back)
            return None
        self._stop()
        w.relax_arm()
        self.miss_seen = True  # pressed and backed off: where it touched, or that it did not
        return _fail(self._why())

    def _why(self) -> str:
        w, arm = self.world, self.world.settings.manipulator
        moved = (w.node_position(self.node) - self.node_start).length
        if not w.braced(self.node) and moved > arm.rolled_distance:
            return "node rolled away"
        if self.peak < arm.latch_force:
            return "no contact force: stopped short of the node"
        if self.lateral is not None and self.lateral > arm.lateral_tolerance:
            return f"misaligned by {self.lateral * 1000:.0f} mm: latch did not engage"
        return "latch did not engage"


# -------------------------------------------------------- release beam
class ReleaseBeam(_Paced):
    """Open the grip on beam ``side`` and bring the arm back to the base."""

    def on_start(self) -> Verdict | None:
        w, k = self.world, self.params["side"]
        if w.held != k:
            return _fail(f"not holding beam {k}")
        self.T = self._pace(w.settings.manipulator.release_time)
        self.phase = "release"
        return None

    def on_step(self, dt: float) -> Verdict | None:
        if self.elapsed + TIME_EPS < self.T:
            self.sleep_until(self.T)
            return None
        w, k = self.world, self.params["side"]
        w.release_grip()
        w.place_arm(Vec2d(*w.scene.base.position), w.scene.base.angle)
        both = (k, "first") in w.latches and (k, "second") in w.latches
        return _ok("released" if both else "released (beam not latched at both ends)")


# ------------------------------------------------------------------ move
class Move(_Paced):
    """Drive the base from side ``side``'s station round the corner to the next."""

    def on_start(self) -> Verdict | None:
        w, k = self.world, self.params["side"]
        s = w.settings
        mv, tele = s.move, s.teleop
        if w.base_side != k:
            return _fail(f"base is at side {w.base_side}'s station, not side {k}'s")
        if w.held is not None:
            return _fail(f"still holding beam {w.held}")
        T = self._pace(0.0)
        nxt = (k + 1) % w.sides
        start = Vec2d(*w.scene.base.position)
        # After a collision the base first retraces its way back to the
        # station, then plans afresh from there.
        back = list(w.base_way_back)
        home = back[-1] if back else start
        goal = w.station(nxt)
        if self.operator is None:
            noise = [Vec2d(*self.rng.normal(0.0, mv.perception_noise, size=2))
                     for _ in w.scene.clutter]
        else:
            noise = [Vec2d(*self.operator.placement_error(self.rng, tele.move_scale))
                     for _ in w.scene.clutter]
        seen = [(c.body.position + e, c.size) for c, e in zip(w.scene.clutter, noise,
                                                              strict=True)]
        way, _ = plan_corner(w, nxt, home, seen)
        if self.operator is not None and self.slip and seen:
            near = min(seen, key=lambda ps: (ps[0] - way).length)[0]
            way = way + (near - way).normalized() * tele.move_slip
        # the clutter as seen, as plain floats (the same values), and the speeds near it
        self.seen_at = [(float(x), float(y)) for (x, y), _ in seen]
        self.zone, self.clutter_speed, self.open_speed = (
            mv.clutter_zone, mv.clutter_speed, mv.open_speed)
        self.path = [start, *back, way, goal]
        self.headings = [(b - a).angle for a, b in zip(self.path, self.path[1:], strict=False)]
        self.home = len(back)  # index of the station in the path
        self.seen = seen
        self.seg = 0
        self.speed: float | None = None  # None: the autonomous speeds of MoveSettings
        if self.operator is not None:
            length = sum((b - a).length for a, b in zip(self.path, self.path[1:], strict=False))
            self.speed = length / max(T, MIN_DURATION)
        self.phase = "drive"
        return None

    def _speed(self, p: tuple[float, float]) -> float:
        if self.speed is not None:
            return self.speed
        (x, y), zone = p, self.zone
        for cx, cy in self.seen_at:
            if math.sqrt((x - cx) ** 2 + (y - cy) ** 2) < zone:  # Vec2d's (p - c).length
                return self.clutter_speed
        return self.open_speed

    def on_step(self, dt: float) -> Verdict | None:
        w = self.world
        base = w.scene.base
        old, old_angle = chipmunk.position(base), chipmunk.angle(base)
        # the path is driven on plain pairs, with Vec2d's arithmetic
        (x, y), path, last = old, self.path, len(self.path) - 1
        budget = self._speed(old) * dt
        while budget > MIN_LENGTH and self.seg < last:
            tx, ty = path[self.seg + 1]
            vx, vy = tx - x, ty - y
            length = math.sqrt(vx**2 + vy**2)
            if length <= budget:
                budget -= length
                x, y = tx, ty
                self.seg += 1
            else:
                x, y = x + vx / length * budget, y + vy / length * budget
                budget = 0.0
        heading = self.headings[min(self.seg, last - 1)]
        p = (x, y)
        w.teleport(base, p, heading)
        sc = w.scene
        # the scene has no sensors: touching is hitting (and rare: then what it hit)
        if chipmunk.touches(sc.space, sc.base_shape):
            hits = [h.shape for h in sc.space.shape_query(sc.base_shape) if h.shape is not None]
            w.teleport(base, old, old_angle)
            w.base_stopped(self._way_back())
            what = "clutter" if hits[0].collision_type == CT_CLUTTER else "the structure"
            return _fail(f"collided with {what}")
        w.place_arm(p, heading)
        if self.seg >= len(self.path) - 1:
            w.base_arrived((self.params["side"] + 1) % w.sides)
            return _ok(f"at side {w.base_side}'s station")
        return None

    def on_abort(self) -> None:
        # cut short (a takeover, a take-back): the next move starts where this
        # one stopped, and must first go back the way it came
        if self.phase == "drive":
            self.world.base_stopped(self._way_back())

    def _way_back(self) -> list[Vec2d]:
        """The waypoints from where the base stopped back to its station."""
        if self.seg >= self.home:  # past the station: retrace what it drove
            return self.path[self.home : self.seg + 1][::-1]
        return self.path[self.seg + 1 : self.home + 1]  # still on its way back


def plan_corner(
    w: World, corner: int, home: Vec2d, seen: list[tuple[Vec2d, float]]
) -> tuple[Vec2d, bool]:
    """The base's way round ``corner`` from ``home`` to the next station: the
    first candidate out along the corner's diagonal whose two legs keep the
    planner's clearance from the clutter as ``seen`` (centre, size); (the
    last candidate, False) when none does."""
    mv = w.settings.move
    goal = w.station(corner)
    waypoint = w.corner_waypoint(corner)
    diag = (waypoint - w.nominal_corner(corner)).normalized()

    def need(size: float) -> float:  # clearance of the base's centre line from clutter
        return mv.base_width / 2 + mv.clutter_radius * size + mv.clearance

    way = waypoint
    for i in range(mv.plan_steps + 1):
        way = waypoint + diag * (mv.plan_step * i)
        if all(_seg_dist(p, home, way) >= need(sz) and _seg_dist(p, way, goal) >= need(sz)
               for p, sz in seen):
            return way, True
    return way, False


def _seg_dist(p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    """Distance from ``p`` to the segment ``a``-``b``: on plain pairs, Vec2d's
    arithmetic of ab = b - a; t = clamp((p - a).dot(ab) / ab.dot(ab));
    (p - (a + ab * t)).length."""
    (px, py), (ax, ay), (bx, by) = p, a, b
    abx, aby = bx - ax, by - ay
    pax, pay = px - ax, py - ay
    if math.sqrt(abx**2 + aby**2) < MIN_LENGTH:
        return math.sqrt(pax**2 + pay**2)
    t = max(0.0, min(1.0, (pax * abx + pay * aby) / (abx * abx + aby * aby)))
    cx, cy = ax + abx * t, ay + aby * t
    return math.sqrt((px - cx) ** 2 + (py - cy) ** 2)


SKILLS = {
    "manipulator.grasp": Grasp,
    "eye.acquire": Acquire,
    "crane.brace": Brace,
    "crane.release": ReleaseBrace,
    "manipulator.dock": Dock,
    "manipulator.release": ReleaseBeam,
    "manipulator.move": Move,
}

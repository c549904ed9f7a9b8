"""The world's validated settings: layout, bodies, physics, agents, faults,
how a teleoperated attempt errs, and what handing an agent back costs.

One pydantic v2 model, ``WorldSettings``, that a mission file fills (every
section and field has a default giving the paper's scenario). ``extra="forbid"``
everywhere and no tuple fields, so the JSON Schema (draft 7) works for editors.
Positions are ``Vec`` objects ``{x, y}`` in metres; angles are in degrees.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from world import layout as geometry

End = Literal["first", "second"]


class _Model(BaseModel):
    # Every number finite and within the bounds its Field states (shown in
    # the schema): an infinite mass aborts Chipmunk, a huge one overflows.
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class Vec(_Model):
    """A point or offset on the plane, metres."""

    x: float = Field(default=0.0, ge=-100, le=100)
    y: float = Field(default=0.0, ge=-100, le=100)


class ViewRef(_Model):
    """One of the acquisitions of the structure (eight of the square): side k,
    first or second end."""

    side: int = Field(ge=0, le=7, description="0 .. layout.sides - 1")
    end: End


class LayoutSettings(_Model):
    """Where things are. The structure is a regular polygon of ``sides`` sides
    (the paper's square: 4), counter-clockwise from node 0 at ``origin`` with
    side 0 along +x. Node k sits at a corner; beam k spans node k to node k+1."""

    sides: int = Field(
        default=4, ge=3, le=8, description="sides of the structure: beams, nodes and stations"
    )
    square_side: float = Field(
        default=1.3, gt=0.5, le=5.0, description="a side's length, node centre to centre, m"
    )
    origin: Vec = Field(default_factory=Vec, description="node 0's nominal position")
    node_jitter: float = Field(
        default=0.004, ge=0, le=0.05, description="seeded placement noise, m"
    )
    station_offset: float = Field(
        default=0.9, gt=0, description="base station distance out of a side", le=10
    )
    carry_offset: float = Field(
        default=0.3, ge=0, description="beam held this far out of its side", le=10
    )
    view_distance: float = Field(
        default=1.4, gt=0.3, description="eye viewpoint distance from its node", le=10
    )
    view_along: float = Field(
        default=0.3, description="eye viewpoint offset along the side, m", ge=-10, le=10
    )
    park_crane: Vec = Field(
        default_factory=lambda: Vec(x=0.65, y=0.65),
        description="where the crane's hook waits at the start, m",
    )
    rack_start: float = Field(
        default=0.2,
        description="the beam rack's first slot, along side 0 from node 0, m",
        ge=-10,
        le=10,
    )
    rack_spacing: float | None = Field(
        default=None,
        gt=0,
        description="between beams on the rack, m; unset: 0.3, closer where the rack "
        "would reach past side 0 (more than four sides)",
        le=10,
    )
    rack_depth: float | None = Field(
        default=None,
        ge=0,
        description="the rack lies this far beyond side 0's station, m; unset: 1.0, deeper "
        "where the base's ways round the corners need it (more than four sides); a depth "
        "that puts the rack in their way is refused",
        le=10,
    )
    eye_start: float = Field(
        default=0.6,
        ge=0,
        description="the eye starts this far behind the base, looking in, m",
        le=10,
    )


class BodySettings(_Model):
    """Masses, sizes and friction of the bodies."""

    node_mass: float = Field(default=4.0, ge=0.01, description="kg", le=1000)
    node_radius: float = Field(default=0.10, ge=0.01, description="m", le=1)
    node_floor_friction: float = Field(default=0.5, ge=0, description="N, sliding friction", le=1e4)
    node_floor_torque: float = Field(default=0.05, ge=0, description="N m", le=1e4)
    beam_mass: float = Field(default=2.0, ge=0.01, description="kg", le=1000)
    beam_width: float = Field(default=0.05, ge=0.005, description="m", le=1)
    tip_radius: float = Field(
        default=0.025, ge=0.005, description="the round tip at each beam end, m", le=1
    )
    dock_gap: float = Field(
        default=0.08,
        gt=0,
        description="beam shorter than the side by this: the second end's gap",
        le=1,
    )
    beam_floor_friction: float = Field(default=1.0, ge=0, description="N, sliding friction", le=1e4)
    beam_floor_torque: float = Field(default=0.2, ge=0, description="N m", le=1e4)
    ee_mass: float = Field(
        default=5.0, ge=0.01, description="end effector (arm wrist) mass, kg", le=1000
    )
    ee_size: float = Field(
        default=0.2, ge=0.01, description="side of the end effector's box (its inertia), m", le=1
    )
    node_friction: float = Field(
        default=0.4, ge=0, description="contact friction coefficient", le=10
    )
    beam_friction: float = Field(
        default=0.3, ge=0, description="contact friction coefficient", le=10
    )
    tip_friction: float = Field(
        default=0.2, ge=0, description="contact friction coefficient", le=10
    )


class PhysicsSettings(_Model):
    control_dt: float = Field(default=0.1, ge=0.001, le=1.0, description="control period, s")
    substeps: int = Field(default=6, ge=1, le=100, description="physics steps per control period")
    iterations: int = Field(default=10, ge=1, le=100, description="solver iterations per step")
    settle_speed: float = Field(
        default=1e-3,
        gt=0,
        description="physics keeps stepping while a body moves faster (m/s)",
        le=10,
    )

    @property
    def dt(self) -> float:
        return self.control_dt / self.substeps


class ManipulatorSettings(_Model):
    """Arm impedance, grip, latch, visual servoing and its estimation errors."""

    stiffness: float = Field(default=1500.0, gt=0, description="arm impedance, N/m", le=1e5)
    damping: float = Field(default=150.0, ge=0, description="N s/m", le=1e4)
    rot_stiffness: float = Field(
        default=200.0, gt=0, description="arm's rotational impedance, N m/rad", le=1e5
    )
    rot_damping: float = Field(default=20.0, ge=0, description="N m s/rad", le=1e4)
    grip_force: float = Field(default=38.0, gt=0, description="N before the grip slips", le=1e4)
    lateral_damping: float = Field(
        default=3.0, ge=0, description="N, Coulomb-like lateral damping of the wrist", le=1e4
    )
    grip_torque: float = Field(
        default=20.0, gt=0, description="N m before the grip turns in the hand", le=1e4
    )
    drop_distance: float = Field(
        default=0.01, gt=0, description="grip slip that loses the beam, m", le=1
    )
    seat_tolerance: float = Field(
        default=0.015, gt=0, description="grasp offset that fails a grasp", le=1
    )
    latch_force: float = Field(
        default=15.0, gt=0, description="N sustained to engage the latch", le=1e4
    )
    latch_frames: int = Field(
        default=6, ge=1, description="physics steps the force must hold", le=1000
    )
    lateral_tolerance: float = Field(
        default=0.008, gt=0, description="latch alignment tolerance, m", le=1
    )
    press_depth: float = Field(
        default=0.02, ge=0, description="commanded insertion past contact", le=1
    )
    standoff: float = Field(default=0.06, gt=0, description="pre-contact distance, m", le=1)
    transport_speed: float = Field(
        default=0.03, ge=0.001, description="m/s, kinematic approach", le=10
    )
    insert_speed: float = Field(default=0.03, ge=0.001, description="m/s, insertion", le=10)
    servo_time: float = Field(
        default=6.0, ge=0, description="visual servo settling per attempt, s", le=3600
    )
    press_timeout: float = Field(
        default=2.0, gt=0, description="s pressing without a latch", le=3600
    )
    backoff: float = Field(
        default=0.06, ge=0, description="retreat after a failed attempt, m", le=1
    )
    bias_scale: float = Field(
        default=0.008, ge=0, description="per-trial estimation bias sd, m", le=1
    )
    bias_correction: float = Field(
        default=0.1,
        ge=0,
        le=1,
        description="share of its estimation bias the system corrects after an autonomous "
        "miss, from where the contact was (0: the bias never changes)",
    )
    noise_scale: float = Field(
        default=0.004, ge=0, description="per-attempt estimation noise sd, m", le=1
    )
    release_time: float = Field(default=3.0, gt=0, description="open the grip, s", le=3600)
    repair_time: float = Field(
        default=60.0,
        ge=0,
        description="s to recover a dropped beam into the grip (a repair)",
        le=3600,
    )
    rolled_distance: float = Field(
        default=0.01, gt=0, description="an unbraced node moved this far has rolled away, m", le=1
    )


class CraneSettings(_Model):
    speed: float = Field(default=0.15, ge=0.001, description="hook speed, m/s", le=10)
    grasp_time: float = Field(
        default=4.0, ge=0, description="lower and close on the node, s", le=3600
    )
    release_time: float = Field(
        default=3.0, ge=0, description="let go of the node it braces, s", le=3600
    )
    brace_force: float = Field(
        default=150.0, gt=0, description="N the brace holds the node with", le=1e5
    )
    brace_bias: float = Field(
        default=0.5, ge=0, description="m/s the brace pulls a node back at, at most", le=10
    )
    hook_tolerance: float = Field(
        default=0.02, gt=0, description="hook offset that misses a node, m", le=1
    )
    goal_noise: float = Field(
        default=0.002, ge=0, description="sd of the autonomous hook's goal about the node, m", le=1
    )
    check_time: float = Field(
        default=1.0, ge=0, description="s to confirm a brace that is in place already", le=3600
    )
    stuck_probability: float = Field(
        default=0.15, ge=0, le=1, description="chance an autonomous brace sticks"
    )
    stuck_from: float = Field(
        default=0.15, ge=0, le=1, description="a stuck brace stops between this fraction ..."
    )
    stuck_until: float = Field(
        default=0.7, ge=0, le=1, description="... and this one of its travel and grasp"
    )

    @model_validator(mode="after")
    def _stuck_range(self) -> CraneSettings:
        if self.stuck_from > self.stuck_until:
            raise ValueError("crane.stuck_from must not exceed crane.stuck_until")
        return self


class EyeSettings(_Model):
    speed: float = Field(default=0.25, ge=0.001, description="m/s", le=10)
    fov_deg: float = Field(default=70.0, gt=0, lt=180, description="full field of view")
    range: float = Field(default=3.5, gt=0, description="farthest it sees, m", le=100)
    frames: int = Field(default=5, ge=1, description="consecutive clear frames to acquire", le=1000)
    frame_time: float = Field(default=0.4, gt=0, description="s per processed frame", le=3600)
    timeout: float = Field(default=4.0, gt=0, description="s of looking before giving up", le=3600)
    jitter: float = Field(default=0.01, ge=0, description="per-frame pose jitter, m", le=1)
    retry_angles_deg: list[Annotated[float, Field(ge=-180, le=180)]] = Field(
        default_factory=lambda: [0.0, 45.0, -45.0, 80.0, -80.0],
        min_length=1,
        description="autonomous viewpoint per attempt of a trial (cycled); + is away "
        "from the side's middle",
    )


class ClutterSettings(_Model):
    """Static clutter: occluders of the eye's default views, obstacles for the base."""

    occlusion_probability: float = Field(default=0.25, ge=0, le=1, description="per view, seeded")
    occluded_views: list[ViewRef] = Field(default_factory=list, description="always occluded")
    clear_views: list[ViewRef] = Field(default_factory=list, description="never occluded")
    occluder_size: float = Field(default=0.25, gt=0, description="side of its box, m", le=10)
    occluder_distance: float = Field(
        default=0.55, gt=0, description="from the node along the view", le=10
    )
    occluder_jitter: float = Field(default=0.03, ge=0, description="occluder position sd, m", le=1)
    corner_clutter_probability: float = Field(default=0.5, ge=0, le=1, description="per corner")
    cluttered_corners: list[Annotated[int, Field(ge=0, le=7)]] = Field(
        default_factory=list, description="always cluttered"
    )
    clear_corners: list[Annotated[int, Field(ge=0, le=7)]] = Field(
        default_factory=list, description="never cluttered"
    )
    clutter_size: float = Field(default=0.35, gt=0, description="side of its box, m", le=10)
    clutter_jitter: float = Field(
        default=0.08, ge=0, description="sd of its place about the corner's way, m", le=1
    )
    friction: float = Field(default=0.5, ge=0, description="contact friction coefficient", le=10)
    drivable: bool = Field(
        default=True,
        description="redraw a layout the base's planner cannot drive round "
        "(seeing the clutter exactly); false keeps every draw",
    )

    @model_validator(mode="after")
    def _not_both(self) -> ClutterSettings:
        """A view both occluded and clear, or a corner both cluttered and
        clear, cannot be had: said, not settled by whichever list wins."""
        views = sorted({(v.side, v.end) for v in self.occluded_views}
                       & {(v.side, v.end) for v in self.clear_views})  # fmt: skip
        corners = sorted(set(self.cluttered_corners) & set(self.clear_corners))
        both = [*(f"view side {k} {end} in occluded_views and clear_views" for k, end in views),
                *(f"corner {c} in cluttered_corners and clear_corners" for c in corners)]
        if both:
            raise ValueError(f"each of these is in both lists: {'; '.join(both)}")
        return self


class MoveSettings(_Model):
    open_speed: float = Field(
        default=0.25, ge=0.001, description="autonomous speed away from clutter", le=10
    )
    clutter_speed: float = Field(
        default=0.06, ge=0.001, description="autonomous speed near clutter", le=10
    )
    clutter_zone: float = Field(
        default=0.8, gt=0, description="distance counted as near clutter", le=10
    )
    clearance: float = Field(
        default=0.04, ge=0, description="planned margin from perceived clutter", le=1
    )
    clutter_radius: float = Field(
        default=0.6, gt=0, description="the planner's radius of a clutter box, x its size", le=10
    )
    plan_step: float = Field(
        default=0.05,
        ge=0.001,
        description="between candidate corner waypoints, out along the corner's diagonal, m",
        le=1,
    )
    plan_steps: int = Field(
        default=40, ge=0, description="candidate waypoints beyond the corner waypoint", le=1000
    )
    perception_noise: float = Field(default=0.07, ge=0, description="clutter position sd, m", le=1)
    base_length: float = Field(default=0.5, gt=0, description="m", le=5)
    base_width: float = Field(default=0.4, gt=0, description="m", le=5)


class TeleopSettings(_Model):
    """How a teleoperated attempt errs and paces itself. Placement errors are
    normal with sd = the operator profile's ``precision`` x a skill's scale; a
    slip (the profile's ``failure_rate``) adds a gross error of a skill's size."""

    grasp_scale: float = Field(default=1.5, ge=0, description="grip offset error scale", le=1000)
    grasp_slip: float = Field(default=0.03, ge=0, description="grip offset of a slip, m", le=10)
    acquire_scale: float = Field(default=20.0, ge=0, description="viewpoint error scale", le=1000)
    acquire_slip: float = Field(
        default=0.4, ge=0, description="a slip's viewpoint this far off the default one, m", le=10
    )
    view_limit_deg: int = Field(
        default=90,
        ge=0,
        le=180,
        description="an operator looks for a clear view within this angle of the default one ...",
    )
    view_step_deg: int = Field(default=10, ge=1, description="... in steps of this angle", le=180)
    eye_travel_time: float = Field(
        default=0.2, gt=0, description="shortest time an operator drives the eye, s", le=3600
    )
    brace_scale: float = Field(default=3.0, ge=0, description="hook placement error scale", le=1000)
    brace_slip: float = Field(default=0.05, ge=0, description="hook offset of a slip, m", le=10)
    brace_release_share: float = Field(
        default=0.2,
        ge=0,
        le=1,
        description="most of a brace's time spent releasing another node first",
    )
    brace_grasp_share: float = Field(
        default=0.4, ge=0, le=1, description="most of a brace's time spent grasping the node"
    )
    dock_scale: float = Field(default=1.0, ge=0, description="tip placement error scale", le=1000)
    dock_slip: float = Field(
        default=2.5,
        ge=0,
        description="lateral error of a slip, in latch lateral tolerances",
        le=100,
    )
    dock_press_time: float = Field(
        default=0.3, ge=0, description="s of a dock's time kept for pressing home", le=3600
    )
    dock_transport_time: float = Field(
        default=0.5, gt=0, description="shortest time an operator transports the beam, s", le=3600
    )
    move_scale: float = Field(
        default=10.0, ge=0, description="clutter perception error scale", le=1000
    )
    move_slip: float = Field(
        default=0.3,
        ge=0,
        description="a slip's waypoint this far toward the nearest clutter, m",
        le=10,
    )


class HandoffSettings(_Model):
    """What a change of performer costs the robot. (The operator's side, the
    switch-in, is the operator profile's ``switch_in_time``.)"""

    re_engage_time: float = Field(
        default=3.0,
        ge=0,
        description="s the robot takes, after the operator had an agent, to "
        "re-localise and re-plan before it acts autonomously again: the eye's five 0.4 s frames "
        "to re-estimate what the operator moved, and a second to re-plan and confirm",
        le=3600,
    )


class WorldSettings(_Model):
    """Everything the world needs besides the seed. Defaults: the paper's scenario."""

    layout: LayoutSettings = Field(default_factory=LayoutSettings)
    bodies: BodySettings = Field(default_factory=BodySettings)
    physics: PhysicsSettings = Field(default_factory=PhysicsSettings)
    manipulator: ManipulatorSettings = Field(default_factory=ManipulatorSettings)
    crane: CraneSettings = Field(default_factory=CraneSettings)
    eye: EyeSettings = Field(default_factory=EyeSettings)
    clutter: ClutterSettings = Field(default_factory=ClutterSettings)
    move: MoveSettings = Field(default_factory=MoveSettings)
    teleop: TeleopSettings = Field(default_factory=TeleopSettings)
    handoff: HandoffSettings = Field(default_factory=HandoffSettings)

    @model_validator(mode="after")
    def _geometry(self) -> WorldSettings:
        b, lay = self.bodies, self.layout
        beam_len = lay.square_side - 2 * (b.node_radius + b.tip_radius) - b.dock_gap
        if beam_len <= 0.1:
            raise ValueError("layout.square_side is too small for the node and tip radii")
        if self.manipulator.standoff >= b.dock_gap - 0.005:
            raise ValueError("manipulator.standoff must be < bodies.dock_gap - 0.005")
        n, cl = lay.sides, self.clutter
        views = [*cl.occluded_views, *cl.clear_views]
        sides = sorted({v.side for v in views if v.side >= n})
        corners = sorted({c for c in [*cl.cluttered_corners, *cl.clear_corners] if not 0 <= c < n})
        if sides or corners:
            named = ", ".join([*(f"side {k}" for k in sides), *(f"corner {c}" for c in corners)])
            raise ValueError(
                f"the structure has {n} sides (layout.sides): clutter names {named}; "
                f"sides and corners are 0 to {n - 1}"
            )
        return self

    @model_validator(mode="after")
    def _rack_clear(self) -> WorldSettings:
        """An explicit ``layout.rack_depth`` that puts a beam on the rack in the
        base's way round a corner is refused at that setting: the planner does
        not plan round the rack, so every attempt of that move would collide.
        (An unset one is derived deep enough: ``geometry.rack_depth``.)"""
        depth = self.layout.rack_depth
        if depth is None:
            return self
        needed = geometry.rack_depth_needed(self)
        if depth < needed:
            least = math.ceil(needed * 100) / 100  # to the centimetre, rounded up
            message = (
                f"a rack {depth:g} m beyond side 0's station lies in the base's way round the "
                f"corners of {self.layout.sides} sides: it needs at least {least:g} m "
                "(leave rack_depth unset to have that)"
            )
            # raised as a ValidationError of its own to locate it at the setting
            # (a ValueError here would be reported at `world:`)
            raise ValidationError.from_exception_data(
                type(self).__name__,
                [{"type": "value_error", "loc": ("layout", "rack_depth"), "input": depth,
                  "ctx": {"error": ValueError(message)}}],
            )
        return self

    @property
    def rack_depth(self) -> float:
        """How far the rack lies beyond side 0's station: ``layout.rack_depth``
        as given, or derived from the polygon (``geometry.rack_depth``)."""
        return geometry.rack_depth(self)

    @property
    def rack_spacing(self) -> float:
        """Between the rack's slots: ``layout.rack_spacing`` as given, or
        derived from the polygon (``geometry.rack_spacing``)."""
        return geometry.rack_spacing(self)

    @property
    def beam_length(self) -> float:
        """Distance between the two tip centres of a beam."""
        b = self.bodies
        return self.layout.square_side - 2 * (b.node_radius + b.tip_radius) - b.dock_gap

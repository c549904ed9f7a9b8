"""Render the scene as a PNG with matplotlib (Agg): nodes, beams, latches, the
brace and hook, the eye with its view cone, clutter, the manipulator."""

from __future__ import annotations

import contextlib
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import Circle, Polygon, Wedge

from world.actions import TIME_EPS
from world.core import World


def _poly(shape):
    body = shape.body
    return [body.local_to_world(v) for v in shape.get_vertices()]


def render(world: World, path: str | Path, title: str | None = None) -> Path:
    """Draw ``world`` as it is now into ``path`` (PNG)."""
    world.sync()
    sc, s = world.scene, world.settings
    fig, ax = plt.subplots(figsize=(7, 7), dpi=110)
    for c in sc.clutter:
        colour = "#b07040" if c.kind == "occluder" else "#808080"
        ax.add_patch(Polygon(_poly(c.shape), closed=True, fc=colour, ec="k", alpha=0.8))
        ax.text(c.body.position.x, c.body.position.y, c.kind, fontsize=5, ha="center",
                va="center", color="w", zorder=6)
    bp = _poly(sc.base_shape)
    ax.add_patch(Polygon(bp, closed=True, fc="#4060c0", ec="k", alpha=0.7))
    ax.plot([sc.base.position.x, sc.ee.position.x], [sc.base.position.y, sc.ee.position.y],
            color="#4060c0", lw=3, alpha=0.6)
    ax.add_patch(Circle(sc.ee.position, 0.04, fc="#203080", ec="k", zorder=5))
    for k, (body, shape) in enumerate(zip(sc.beams, sc.beam_shapes, strict=True)):
        held = world.held == k
        ax.add_patch(Polygon(_poly(shape), closed=True,
                             fc="#e0c020" if held else "#c8b070", ec="k", zorder=3))
        for end, tip in sc.tips[k].items():
            p = body.local_to_world(tip.offset)
            latched = (k, end) in world.latches
            ax.add_patch(Circle(p, tip.radius, fc="#20a040" if latched else "#d04040",
                                ec="k", zorder=4))
        ax.text(body.position.x, body.position.y + 0.06, f"beam {k}", fontsize=7,
                ha="center", zorder=6)
    for i, (body, circle) in enumerate(zip(sc.nodes, sc.node_shapes, strict=True)):
        braced = world.braced(i)
        ax.add_patch(Circle(body.position, circle.radius, fc="#7030a0" if braced else "#b090d0",
                            ec="k", lw=2 if braced else 1, zorder=4))
        ax.text(body.position.x, body.position.y, str(i), color="w", ha="center",
                va="center", fontsize=9, zorder=6)
    hook = sc.hook.position
    ax.add_patch(Circle(hook, 0.06, fill=False, ec="#e08000" if not world.crane_stuck
                        else "#ff0000", lw=2.5, zorder=7))
    ax.plot([hook.x - 0.09, hook.x + 0.09], [hook.y, hook.y], color="#e08000", lw=1, zorder=7)
    ax.plot([hook.x, hook.x], [hook.y - 0.09, hook.y + 0.09], color="#e08000", lw=1, zorder=7)
    if world.brace is not None:
        n = sc.nodes[world.brace[0]].position
        ax.plot([hook.x, n.x], [hook.y, n.y], color="#e08000", lw=3, zorder=7)
    eye = sc.eye
    half = s.eye.fov_deg / 2
    deg = math.degrees(eye.angle)
    ax.add_patch(Wedge(eye.position, s.eye.range * 0.5, deg - half, deg + half,
                       fc="#40c0ff", alpha=0.12, ec="#40a0e0"))
    ax.add_patch(Circle(eye.position, 0.06, fc="#40a0e0", ec="k", zorder=6))
    bodies = (*sc.nodes, *sc.beams, sc.base, eye, *(c.body for c in sc.clutter))
    xs = [b.position.x for b in bodies]
    ys = [b.position.y for b in bodies]
    pad = 0.5
    lo = min(min(xs), min(ys)) - pad
    hi = max(max(xs), max(ys)) + pad
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_aspect("equal")
    ax.grid(alpha=0.2)
    state = []
    if world.crane_stuck:
        state.append("CRANE STUCK")
    if world.held is not None:
        state.append(f"holding beam {world.held}")
    running = ", ".join(r.skill for r in world.active)
    if running:
        state.append(f"[{running}]")
    ax.set_title(title or f"seed {world.seed}  t = {world.now:.1f} s  {' '.join(state)}",
                 fontsize=10)
    path = Path(path)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path


def render_at(seed: int, at: float, out: str | Path, operator: str = "intermediate") -> Path:
    """Run the demo square on ``seed`` until simulated time ``at`` and render it."""
    from world.demo import run_square, shipped_profiles
    from world.operators import make_operator

    world = World(seed=seed)
    op = make_operator(operator, shipped_profiles())

    class _Stop(Exception):
        pass

    orig = world.step

    def step():
        if world.now + TIME_EPS >= at:
            raise _Stop
        orig()

    world.step = step  # type: ignore[method-assign]
    with contextlib.suppress(_Stop):
        run_square(world, op)
    return render(world, out)

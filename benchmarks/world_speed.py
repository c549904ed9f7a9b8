"""World speed: real-time factor of a square's worth of actions, and the bare
``space.step`` rate of the same scene, measured in the same run.

    python benchmarks/world_speed.py [--squares 5] [--operator intermediate] [--json]

The real-time factor is simulated seconds per wall second over whole squares
(9 steps x 4 sides, with retries and the operator's teleoperated attempts) run
by the plain-script driver ``world.demo.run_square``. ``python_over_physics``
is what the Python around Pymunk costs (controllers, the step framework, the
driver) per unit of the physics it drives: (CPU of the squares - their
physics steps at the bare rate) / the latter. Figures are printed, never
asserted.
"""

from __future__ import annotations

import argparse
import copy
import json
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pymunk

from world import World, make_operator
from world.demo import run_square, shipped_profiles


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--squares", type=int, default=5)
    p.add_argument("--operator", default="intermediate")
    p.add_argument("--steps", type=int, default=20000, help="bare space.step calls")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)

    sim = wall = cpu = 0.0
    attempts = physics_steps = periods = 0
    last = None
    for seed in range(a.squares):
        world = World(seed=seed)
        op = make_operator(a.operator, shipped_profiles())
        t0, c0 = time.perf_counter(), time.process_time()
        outcomes = run_square(world, op)
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        sim += world.now
        periods += world.ticks
        attempts += len(outcomes)
        physics_steps += world.physics_steps
        last = world

    # the bare physics of the same scene: the last square's final state, all
    # bodies, floor-friction joints, latches and the brace in place
    space = copy.deepcopy(last.scene.space)
    dt = last.settings.physics.dt
    for _ in range(200):
        space.step(dt)
    t0 = time.process_time()
    for _ in range(a.steps):
        space.step(dt)
    bare = a.steps / (time.process_time() - t0)
    bare_rtf = bare * dt
    physics_cpu = physics_steps / bare

    figures = {
        "squares": a.squares,
        "operator": a.operator,
        "attempts": attempts,
        "sim_seconds": round(sim, 1),
        "wall_seconds": round(wall, 4),
        "cpu_seconds": round(cpu, 4),
        "real_time_factor": round(sim / wall, 1),
        "control_periods": periods,
        "cpu_us_per_control_period": round(cpu / periods * 1e6, 2),
        "python_over_physics": round((cpu - physics_cpu) / physics_cpu, 2),
        "physics_steps": physics_steps,
        "physics_fraction_of_sim_time": round(physics_steps * dt / sim, 4),
        "bare_space_steps_per_s": round(bare),
        "bare_physics_real_time_factor": round(bare_rtf, 1),
        "bodies": len(space.bodies),
        "constraints": len(space.constraints),
        "pymunk": pymunk.version,
        "python": platform.python_version(),
    }
    if a.json:
        print(json.dumps(figures))
    else:
        print(f"{a.squares} squares ({attempts} attempts, operator {a.operator}): "
              f"{sim:.0f} simulated s in {wall:.3f} wall s")
        print(f"  real-time factor           {sim / wall:10.0f}  (target >= 1000)")
        print(f"  physics stepped            {100 * physics_steps * dt / sim:10.1f} % "
              f"of simulated time ({physics_steps} steps of {dt * 1000:.2f} ms)")
        print(f"  bare space.step, same scene {bare:9.0f} steps/s "
              f"({len(space.bodies)} bodies, {len(space.constraints)} constraints)"
              f" = real-time factor {bare_rtf:.0f} if stepped all the time")
        print(f"  CPU per control period     {cpu / periods * 1e6:10.1f} us "
              f"({periods} periods, {cpu:.3f} CPU s)")
        print(f"  Python over physics        {(cpu - physics_cpu) / physics_cpu:10.2f} x "
              f"(the squares' CPU less {physics_cpu:.3f} s of bare physics, over it)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

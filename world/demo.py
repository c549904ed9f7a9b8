"""Drive the square with a plain script: no tree, no models.

``python -m world demo [--seed N] [--sides 1] [--operator novice]`` runs the
paper's nine steps per side with a fixed rule (up to ``max_auto`` autonomous
attempts, then the operator; grasp is always the operator's) and prints every
attempt's outcome. ``run_square`` is what the benchmark times.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from importlib import resources

import yaml

from world.actions import ActionOutcome
from world.core import World
from world.operators import (
    OperatorProfile,
    SimulatedOperator,
    make_operator,
    parse_operator_profiles,
)


def shipped_profiles() -> dict[str, OperatorProfile]:
    """The bundled operator profiles (package data of `missions`), for this
    plain-script driver. The executive reads profile files strictly, with
    line and column (`trees.profiles`, which the world may not import); the
    bundled file is held to that reader by its tests, so a safe load of it
    serves here."""
    text = resources.files("missions").joinpath("operators.yaml").read_text(encoding="utf-8")
    return parse_operator_profiles(yaml.safe_load(text), "missions/operators.yaml")


def side_steps(k: int) -> list[tuple[str, dict]]:
    """The paper's nine steps of side ``k``."""
    return [
        ("manipulator.grasp", {"side": k}),  # 1 (the operator's, pre-scripted)
        ("eye.acquire", {"side": k, "end": "first"}),  # 2
        ("crane.brace", {"side": k, "end": "first"}),  # 3
        ("manipulator.dock", {"side": k, "end": "first"}),  # 4
        ("eye.acquire", {"side": k, "end": "second"}),  # 5
        ("crane.brace", {"side": k, "end": "second"}),  # 6: release node k, brace k+1
        ("manipulator.dock", {"side": k, "end": "second"}),  # 7
        ("manipulator.release", {"side": k}),  # 8
        ("manipulator.move", {"side": k}),  # 9
    ]


def do_task(
    world: World,
    skill: str,
    params: dict,
    operator: SimulatedOperator,
    max_auto: int = 3,
    report: Callable[[str, dict, ActionOutcome], None] | None = None,
    max_attempts: int = 12,
) -> list[ActionOutcome]:
    """One trial: autonomous attempts (watched by the operator, who may take over),
    then the operator's. A dropped beam is re-grasped by the operator."""
    from world.actions import ACTIONS

    world.new_trial(skill, params)
    outcomes: list[ActionOutcome] = []
    auto_left = max_auto if ACTIONS[skill].autonomous else 0
    while len(outcomes) < max_attempts:
        by = None if auto_left > 0 else operator
        run = world.start(skill, params, by)
        while not run.done:
            if by is None and operator.wants_control(run, world):
                run.abort()
                auto_left = 0
                break
            world.step()
        out = run.outcome
        assert out is not None  # the run is done
        outcomes.append(out)
        if report:
            report(skill, params, out)
        if out.result == "success":
            break
        if by is None:
            auto_left = max(0, auto_left - 1)
        if out.result == "catastrophic" and skill == "manipulator.dock":
            outcomes += do_task(world, "manipulator.grasp", {"side": params["side"]},
                                operator, report=report)
    return outcomes


def run_square(
    world: World,
    operator: SimulatedOperator,
    sides: Iterable[int] = range(4),
    max_auto: int = 3,
    report: Callable[[str, dict, ActionOutcome], None] | None = None,
) -> list[ActionOutcome]:
    """The nine steps of each side in ``sides``, in order; every attempt's outcome."""
    outcomes: list[ActionOutcome] = []
    for k in sides:
        for skill, params in side_steps(k):
            outcomes += do_task(world, skill, params, operator, max_auto, report)
    return outcomes


def main(seed: int = 0, sides: int = 1, operator: str = "intermediate") -> int:
    world = World(seed=seed)
    op = make_operator(operator, shipped_profiles())

    def report(skill: str, params: dict, out: ActionOutcome) -> None:
        args = ",".join(f"{k}={v}" for k, v in params.items())
        print(f"t={out.t_end:8.1f}s  {skill:20s} {args:18s} {out.by:12s} "
              f"{out.result:12s} {out.duration:6.1f}s  {out.detail}")

    run_square(world, op, range(sides), report=report)
    print(f"simulated {world.now:.1f} s; latches {sorted(world.latches)}; "
          f"digest {world.digest()}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

"""A lower bound on a mission's time that no policy can beat on its seed.

Each task of the expanded tree takes at least its floor (`world.floors`: the
least time a successful attempt of it can take, by the system or by this
operator, in this world); a mission that succeeds has run every task of a
sequence one after the other, the tasks of a parallel side by side, and one
child of a selector at least. So its time is at least the tree's critical
path of floors: a sequence sums its children, a parallel that needs all of
them takes the longest, and anything that may succeed without a child's
success (a selector's other children, a parallel that needs fewer) counts
the least of them. Hand-offs, failures and repairs only add time, so the
bound leaves them out; it is loose where floors are (docs of the floors),
never wrong: `tests/lab/test_bound.py` holds every run of a sweep to it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from world.floors import task_floor

if TYPE_CHECKING:  # pragma: no cover
    from trees.plan import PlanNode
    from world.core import World
    from world.operators import SimulatedOperator


OPERATOR_STINTS = 3  # trials.arbitrated.MAX_AUTONOMY_CHANGES = 5 changes: at most 3 stints
# Decorators whose success needs their child's (the child's bound is theirs),
# and those that can succeed without it (nothing is certain: 0).
NEEDS_CHILD = ("retry", "timeout")
MAY_SKIP_CHILD = ("invert", "force_success", "once", "condition")


def operator_attempts(root: PlanNode) -> dict[tuple[str, tuple], int]:
    """The most teleoperated attempts each (skill, params) can get in a run
    of the tree: the world numbers them per (skill, params), across the tasks
    that share it; a task's attempt limit counts the attempts of one trial,
    and a take-back starts another (MAX_AUTONOMY_CHANGES bounds those: at
    most three operator stints); a retry runs its child again."""
    most: dict[tuple[str, tuple], int] = {}

    def walk(node: PlanNode, runs: int) -> None:
        if node.kind == "task" and node.skill is not None:
            key = (node.skill, tuple(sorted(node.params.items())))
            most[key] = most.get(key, 0) + runs * OPERATOR_STINTS * node.attempts
        for child in node.children:
            walk(child, runs * (node.attempts if node.kind == "retry" else 1))

    walk(root, 1)
    return most


def mission_bound(
    root: PlanNode,
    world: World,
    operator: SimulatedOperator,
    attempts: dict[tuple[str, tuple], int] | None = None,
) -> float:
    """The least time in which the tree under `root` can succeed (inf: never)."""
    attempts = operator_attempts(root) if attempts is None else attempts
    kind = root.kind
    if kind == "task":
        assert root.skill is not None
        n = attempts[(root.skill, tuple(sorted(root.params.items())))]
        return task_floor(world, root.skill, dict(root.params), operator, n)
    if kind == "force_failure":
        return math.inf
    if kind in MAY_SKIP_CHILD:
        return 0.0
    parts = sorted(mission_bound(child, world, operator, attempts) for child in root.children)
    if not parts:
        return 0.0
    if kind == "sequence" or kind in NEEDS_CHILD:
        return sum(parts)
    if kind == "parallel":  # it succeeds once `needed` children have: the needed-th fastest
        needed = len(parts) if root.success == "all" else 1 if root.success == "one" else (
            int(root.success))
        return parts[needed - 1]
    if kind == "selector":
        return parts[0]
    raise ValueError(f"no bound known for a {kind} node ({root.id})")

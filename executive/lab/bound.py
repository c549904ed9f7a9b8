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

from typing import TYPE_CHECKING

from world.floors import task_floor

if TYPE_CHECKING:  # pragma: no cover
    from trees.plan import PlanNode
    from world.core import World
    from world.operators import SimulatedOperator


def mission_bound(root: PlanNode, world: World, operator: SimulatedOperator) -> float:
    """The least time in which the tree under `root` can succeed."""
    if root.kind == "task":
        assert root.skill is not None
        return task_floor(world, root.skill, dict(root.params), operator)
    parts = [mission_bound(child, world, operator) for child in root.children]
    if not parts:
        return 0.0
    if root.kind == "sequence":
        return sum(parts)
    if root.kind == "parallel" and root.success == "all":
        return max(parts)
    return min(parts)

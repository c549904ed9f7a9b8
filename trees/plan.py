"""Checking a mission against the world and expanding it into a plan.

Before anything is built, every task's agent must be in the mission and able
to perform the action, every subtree must exist, every `$variable` must be
defined, and every parameter must have the type and value the action
expects. The same walk expands repeats and subtrees into a concrete tree of
`PlanNode`s with stable ids (`square/side[2]/dock_first`), since checking a
use of a subtree means knowing its arguments. Every problem is collected and
located; nothing is built unless there are none.

Unrolling is budgeted: the size of the expanded tree (the product of nested
repeats' counts and subtrees' uses) is computed from the mission before
anything is expanded, and a mission over `MAX_PLAN_NODES` is refused at the
count that makes it too big; one deeper than `MAX_PLAN_DEPTH` levels (a
chain of subtrees using subtrees) at the use that takes it over, so that
every reader of a run's log takes its tree. A subtree's definition is checked once, on its
own; a use inside another subtree's check is bound, not expanded again.

This module runs the check and is where the plan's names are imported
from; the work is in its rooms, none importing this one: the expander
(trees/plan_expand.py), the budget (trees/plan_budget.py), the types of
parameters (trees/plan_params.py), the tree as written
(trees/plan_walk.py) and the plan's nodes (trees/plan_nodes.py).
"""

from __future__ import annotations

import os

from trees.checks import check_plan, structure_errors
from trees.errors import MissionError, SourceError
from trees.loader import SchemaErrors, load_mission_source
from trees.plan_budget import MAX_PLAN_DEPTH, MAX_PLAN_NODES, _Budget
from trees.plan_expand import _Expander
from trees.plan_nodes import Plan, PlanNode, TaskPlan
from trees.plan_params import (
    PARAM_TYPES,
    Scope,
    _Typed,
    declared_scope,
    fits,
    param_defaults,
    param_types,
)
from trees.schema import Mission
from trees.source import Located

__all__ = [  # the plan's names, whichever room holds them: its readers import them from here
    "MAX_PLAN_DEPTH",
    "MAX_PLAN_NODES",
    "PARAM_TYPES",
    "Plan",
    "PlanNode",
    "Scope",
    "TaskPlan",
    "load_plan",
    "param_defaults",
    "param_types",
    "plan_mission",
]


def _check(
    mission: Mission,
    located: Located,
    need_calibration: bool,
    broken: frozenset[str] = frozenset(),
    read_calibration: bool = False,
) -> tuple[list[SourceError], Plan | None]:
    """Every problem of a mission past the schema, and its plan if none;
    `read_calibration` reads the calibration data through too (validate
    does: a run would refuse a file it cannot read)."""
    expander = _Expander(mission, located, broken)
    expander.check_header()
    calibration = None
    empty = False  # the calibration file was read and holds no attempts
    if mission.calibration is not None:
        base = os.path.dirname(os.path.abspath(located.path))
        calibration = os.path.normpath(os.path.join(base, mission.calibration))
        if need_calibration and not os.path.isfile(calibration):
            expander.fail(("calibration",), f"calibration file not found: {calibration}")
        elif read_calibration:
            from arbitration.calibration import read_trials

            try:
                empty = not read_trials(calibration)
            except ValueError as exc:  # read_trials' one error: every bad line, said
                expander.fail(("calibration",), f"calibration data unreadable: {exc}")
    too_big = _Budget(mission, located).errors()
    if too_big:  # nothing is unrolled
        return expander.errors + too_big, None
    # Each subtree on its own first, so that mistakes inside it are found
    # even where it is never used, or used wrongly.
    expander.definition_only = True
    for name, definition in mission.subtrees.items():
        types = param_types(definition)
        for key, default in param_defaults(definition).items():
            if not fits(type(default), types[key]):
                expander.fail(
                    ("subtrees", name, "params", key, "default"),
                    f"the default of parameter '{key}' must be {types[key].__name__}, "
                    f"got {default!r}",
                )
        scope: Scope = declared_scope(types, {p: _Typed(t) for p, t in types.items()})
        expander.expand(definition.tree, ("subtrees", name, "tree"), scope, name, (name,))
    expander.definition_only = False
    root = expander.expand(mission.tree, ("tree",), {}, "", ())
    if root is not None and root.kind in ("task", "condition"):
        expander.fail(("tree",), f"the root of a mission must be a composite, not a {root.kind}")
    if expander.errors or expander.partial or root is None:
        shape = [] if root is None else structure_errors(root, located)
        return [*expander.errors, *shape], None
    findings = check_plan(root, mission, located, empty)
    if findings.errors:
        return list(findings.errors), None
    return [], Plan(located.path, mission, root, calibration, findings.warnings)



def plan_mission(
    mission: Mission, located: Located, need_calibration: bool = True,
    read_calibration: bool = False,
) -> Plan:
    """Check a validated mission against the world and expand it.
    `need_calibration=False` lets the calibration file be missing (for the
    command that makes it); `read_calibration` reads its data through."""
    errors, plan = _check(mission, located, need_calibration, read_calibration=read_calibration)
    if plan is None:
        raise MissionError(errors)
    return plan


def load_plan(
    path: str, text: str | bytes | None = None, need_calibration: bool = True,
    read_calibration: bool = False,
) -> Plan:
    """Read, validate, check and expand a mission file; MissionError holds
    every problem, located: those against the schema and, for the parts that
    fit it, those of the checks after it."""
    try:
        mission, located = load_mission_source(path, text)
    except SchemaErrors as exc:
        if exc.salvaged is None:
            raise
        later, _ = _check(exc.salvaged, exc.located, need_calibration, exc.broken,
                          read_calibration)  # fmt: skip
        raise MissionError([*exc.errors, *later]) from None
    return plan_mission(mission, located, need_calibration, read_calibration)

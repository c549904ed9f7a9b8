"""From a checked plan to a py_trees tree.

Composites map onto py_trees' own (with memory, so a finished task is never
run again when its sequence is ticked); every task becomes an `Arbitrated`
decorator around its `AutonomousTask`. Every behaviour carries the plan's
stable id as `node_id` (`trees.node_ids`: py_trees' own ids are random
uuids). A compiled tree needs nothing to be drawn; `setup_tree` hands it the
run's `Runtime` through py_trees' `setup(**kwargs)` before it is ticked.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import py_trees
from py_trees.common import Status

from trees.arbitrated import Arbitrated
from trees.events import StatusEvent
from trees.node_ids import Identified, Parallel, Selector, Sequence, node_id_of
from trees.plan import Plan, PlanNode
from trees.runtime import Runtime


def compile_node(node: PlanNode) -> py_trees.behaviour.Behaviour:
    if node.kind == "task":
        return Arbitrated(node.as_task())
    children = [compile_node(child) for child in node.children]
    behaviour: Sequence | Selector | Parallel
    if node.kind == "sequence":
        behaviour = Sequence(node.name, memory=True, children=children)
    elif node.kind == "selector":
        behaviour = Selector(node.name, memory=True, children=children)
    elif node.kind == "parallel":
        policy = (
            py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=True)
            if node.success == "all"
            else py_trees.common.ParallelPolicy.SuccessOnOne()
        )
        behaviour = Parallel(node.name, policy=policy, children=children)
    else:
        raise ValueError(f"unknown plan node kind {node.kind!r}")
    behaviour.node_id = node.id
    return behaviour


def compile_plan(plan: Plan) -> py_trees.behaviour.Behaviour:
    """The py_trees root of a checked mission."""
    return compile_node(plan.root)


def setup_tree(root: py_trees.behaviour.Behaviour, runtime: Runtime) -> None:
    """Give every behaviour of `root` what a run needs (py_trees' setup)."""
    for behaviour in root.iterate():
        behaviour.setup(runtime=runtime)


def walk(root: py_trees.behaviour.Behaviour) -> Iterator[py_trees.behaviour.Behaviour]:
    """Every behaviour, parents before children, in the order they run."""
    yield root
    for child in root.children:
        yield from walk(child)


def describe(root: py_trees.behaviour.Behaviour) -> list[dict[str, Any]]:
    """Each node's id, parent, kind and name: the log header's tree."""
    rows = []
    for behaviour in walk(root):
        parent = behaviour.parent
        rows.append(
            {
                "id": node_id_of(behaviour),
                "parent": node_id_of(parent) if parent is not None else None,
                "kind": type(behaviour).__name__,
                "name": behaviour.name,
            }
        )
    return rows


class StatusTracker:
    """Emits a `status` event for every node whose status changed since the
    last look; called after each tick. It looks only at the nodes whose
    status was set since (they say so), in the tree's order, so a tick costs
    what it touched, not the size of the tree."""

    def __init__(self, root: py_trees.behaviour.Behaviour, runtime: Runtime):
        self.runtime = runtime
        self.order: dict[Identified, int] = {}
        self.last: dict[Identified, Status] = {}
        self._touched: set[Identified] = set()
        for index, behaviour in enumerate(walk(root)):
            if not isinstance(behaviour, Identified):
                raise TypeError(f"behaviour {behaviour.name!r} is not part of a compiled tree")
            self.order[behaviour] = index
            self.last[behaviour] = behaviour.status
            behaviour.on_status_change = self._touched.add

    def emit_changes(self) -> None:
        if not self._touched:
            return
        now = self.runtime.now
        touched = sorted(self._touched, key=self.order.__getitem__)
        self._touched.clear()
        for behaviour in touched:
            status = behaviour.status
            if status != self.last[behaviour]:
                self.runtime.events.emit(
                    StatusEvent(now, behaviour.node_id, self.last[behaviour].name, status.name)
                )
                self.last[behaviour] = status

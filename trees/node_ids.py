"""The plan's stable node ids on py_trees behaviours, and their status
changes.

py_trees names every behaviour with a random uuid; each behaviour of a
compiled tree carries the plan's stable id (`square/side[2]/dock_first`) as
`node_id`, which the log, the status tracker and the tests read. Every one of
them is an `Identified`: the task behaviours inherit it, and the composites
are py_trees' own with it mixed in. They keep py_trees' class names, because
the log header's `kind` of a node is its class name.

An `Identified` also says when its status is set to a new value (py_trees
sets it in `tick` and in `stop`, a parent's stop included), so the status
tracker looks only at what a tick touched instead of walking the tree.
"""

from __future__ import annotations

from collections.abc import Callable

import py_trees
from py_trees.common import Status


class Identified:
    """A behaviour that carries the plan's stable id of its node and reports
    each change of its status to `on_status_change`, if set."""

    node_id: str
    on_status_change: Callable[[Identified], None] | None = None
    _status: Status = Status.INVALID

    @property
    def status(self) -> Status:
        return self._status

    @status.setter
    def status(self, value: Status) -> None:
        if value is not self._status and self.on_status_change is not None:
            self.on_status_change(self)
        self._status = value


class Sequence(Identified, py_trees.composites.Sequence):
    """py_trees' sequence, with a node id."""


class Selector(Identified, py_trees.composites.Selector):
    """py_trees' selector, with a node id."""


class Parallel(Identified, py_trees.composites.Parallel):
    """py_trees' parallel, with a node id."""


def node_id_of(behaviour: py_trees.behaviour.Behaviour) -> str:
    """The stable id of a behaviour of a compiled tree."""
    if not isinstance(behaviour, Identified):
        raise TypeError(f"behaviour {behaviour.name!r} is not part of a compiled tree")
    return behaviour.node_id

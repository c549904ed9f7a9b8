"""The plan's stable node ids on py_trees behaviours.

py_trees names every behaviour with a random uuid; each behaviour of a
compiled tree carries the plan's stable id (`square/side[2]/dock_first`) as
`node_id`, which the log, the status tracker and the tests read. Every one of
them is an `Identified`: the task behaviours inherit it, and the composites
are py_trees' own with it mixed in. They keep py_trees' class names, because
the log header's `kind` of a node is its class name.
"""

from __future__ import annotations

import py_trees


class Identified:
    """A behaviour that carries the plan's stable id of its node."""

    node_id: str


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

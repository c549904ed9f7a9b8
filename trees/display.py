"""Rendering a compiled tree as text (unicode, ascii) or Graphviz dot."""

from __future__ import annotations

import py_trees

from trees import nodes
from trees.compiler import compile_plan
from trees.node_ids import Selector, Sequence
from trees.plan import Plan


def structure(plan: Plan) -> py_trees.behaviour.Behaviour:
    """The mission's tree, compiled for looking at, not for running (no
    setup: it has no world, store or operator)."""
    return compile_plan(plan)


def render(
    root: py_trees.behaviour.Behaviour, fmt: str = "unicode", show_status: bool = False
) -> str:
    if fmt == "unicode":
        return py_trees.display.unicode_tree(root, show_status=show_status)
    if fmt == "ascii":
        return py_trees.display.ascii_tree(root, show_status=show_status)
    if fmt == "dot":
        return py_trees.display.dot_tree(root).to_string()
    raise ValueError(f"unknown format {fmt!r}: unicode, ascii or dot")


def annotation(behaviour: py_trees.behaviour.Behaviour) -> str:
    """What the drawing adds to a node's name to tell its kind and settings
    (py_trees draws every decorator `-^-` and every leaf `-->`)."""
    if isinstance(behaviour, nodes.Condition):
        arguments = " ".join(f"{k}={v}" for k, v in behaviour.params.items())
        return f"{behaviour.check} {arguments}".strip()
    if isinstance(behaviour, nodes.Retry):
        return f"retry, {behaviour.num_failures} runs"
    if isinstance(behaviour, nodes.Timeout):
        return f"timeout {behaviour.seconds:g} s"
    if isinstance(behaviour, nodes.ParallelOf):
        return f"{behaviour.needed} of {len(behaviour.children)}"
    if isinstance(behaviour, Sequence | Selector) and not behaviour.memory:
        return "reactive"
    return _DECORATOR_WORDS.get(type(behaviour), "")


_DECORATOR_WORDS: dict[type, str] = {
    nodes.Inverter: "invert",
    nodes.FailureIsSuccess: "force_success",
    nodes.SuccessIsFailure: "force_failure",
    nodes.OneShot: "once",
}


def render_plan(plan: Plan, fmt: str = "unicode") -> str:
    """The mission's tree drawn, each node's kind and settings beside its
    name where py_trees' symbols do not tell them."""
    root = structure(plan)
    for behaviour in root.iterate():
        extra = annotation(behaviour)
        if extra:
            behaviour.name = f"{behaviour.name} ({extra})"
    return render(root, fmt)

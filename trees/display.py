"""Rendering a compiled tree as text (unicode, ascii) or Graphviz dot."""

from __future__ import annotations

import py_trees

from trees.compiler import compile_plan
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


def render_plan(plan: Plan, fmt: str = "unicode") -> str:
    return render(structure(plan), fmt)

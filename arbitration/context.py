"""A task's parameters and its context: which of them key its system model.

A trial is recorded with its task's parameters (`side`, `end`, ...: plain
JSON values). A mission may say, per skill, which parameters make a
*context*: then the system model of a task is built from the attempts of the
trials whose parameters agree with the task's on those names (borrowing from
the skill's other attempts where that is little data,
`SystemModel.for_context`). An empty context is the whole skill, the
paper's model.

Here are the checks and the one text form of both (JSON with sorted keys,
no spaces): the store's column, a cache key, and what two contexts are
compared by.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from types import MappingProxyType

from arbitration import checks

ParamValue = bool | int | float | str
Params = Mapping[str, ParamValue]
"""A task's parameters, or a context (some of them): name -> value."""


def checked(params: object, what: str = "params") -> Mapping[str, ParamValue]:
    """`params` as a read-only mapping with sorted names; a ValueError names
    a bad name or value (values are bool, int, finite float or str)."""
    if not isinstance(params, Mapping):
        raise ValueError(f"{what} must be a mapping of names to values, got {params!r}")
    for name, value in params.items():
        checks.name(name, f"a name in {what}")
        if not isinstance(value, (bool, int, float, str)):
            raise ValueError(f"{what}[{name!r}] must be a bool, number or string, got {value!r}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"{what}[{name!r}] must be finite, got {value}")
    return MappingProxyType(dict(sorted(params.items())))


def to_text(params: Params) -> str:
    """The one text form: JSON, sorted keys, no spaces (`{}` when empty)."""
    return json.dumps(dict(params), sort_keys=True, separators=(",", ":"), allow_nan=False)


def from_text(text: str) -> Mapping[str, ParamValue]:
    """Parameters from their text form (what the store keeps); a
    ValueError for text that is none (a damaged or foreign store's), deep
    nesting included (json's RecursionError)."""
    if not isinstance(text, str):
        raise ValueError(f"params must be JSON text, got {text!r}")
    try:
        value = json.loads(text)
    except RecursionError:
        raise ValueError("params must be a JSON object of names to values, not nested") from None
    except ValueError as e:
        raise ValueError(f"params must be JSON text: {e}") from None
    return checked(value)


def within(params: Params | None, context: Params) -> bool:
    """Whether a trial with `params` (None: not recorded) belongs to
    `context`: it has every name of the context with the same value, and
    of the same type (True is not 1). Every trial is within the empty
    context; a trial without recorded parameters only within that one."""
    if not context:
        return True
    if params is None:
        return False
    for name, value in context.items():
        if name not in params:
            return False
        mine = params[name]
        if type(mine) is not type(value) or mine != value:
            return False
    return True

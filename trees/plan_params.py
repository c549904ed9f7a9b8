"""The types of a mission's parameters while it is checked (a room of
`trees.plan`): the scope of loop variables and subtree parameters, the
types a subtree's parameters are declared with and their defaults, and the
placeholder a parameter's value is while a subtree's definition is
checked on its own (only its type known).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

from trees.schema import ParamDef, ParamValue, SubtreeDef

# The values of loop variables and subtree parameters; `@name` (never a
# variable's name) holds where a loop variable's values come from: the path
# of its repeat's `count`, so that a side out of range is reported there;
# `%name` the type a subtree parameter is declared with (a loop variable has
# none: it is an int), so that a value of the wrong type is reported once,
# as the declaration's mistake, not once per use or per value.
Scope = dict[str, object]
PARAM_TYPES: dict[str, type] = {"int": int, "float": float, "str": str, "bool": bool}


def param_types(definition: SubtreeDef) -> dict[str, type]:
    """A subtree's parameters and their types."""
    return {
        key: PARAM_TYPES[kind.type if isinstance(kind, ParamDef) else kind]
        for key, kind in definition.params.items()
    }


def fits(actual: type, declared: type) -> bool:
    """Does a value of type `actual` fit where `declared` is wanted? An int
    fits a float, as in Python; a bool is no int (its type is bool)."""
    return actual is declared or (actual is int and declared is float)


def as_declared(value: object, declared: type) -> object:
    """`value`, which fits `declared`, as that type: an int given for a
    float becomes a float, so that a parameter holds its declared type."""
    if declared is float and type(value) is int:
        return float(value)
    return value


def declared_scope(types: dict[str, type], values: dict[str, object]) -> Scope:
    """The scope inside a subtree: its parameters' `values` and the types
    they are declared with (`%name`)."""
    return {**values, **{"%" + key: kind for key, kind in types.items()}}


def variable_names(scope: Scope) -> list[str]:
    """The variables of `scope`, without the marks beside them (`@`, `%`)."""
    return [k for k in scope if not k.startswith(("@", "%"))]


def param_defaults(definition: SubtreeDef) -> dict[str, ParamValue]:
    """The defaults of a subtree's parameters that have one."""
    return {k: v.default for k, v in definition.params.items() if isinstance(v, ParamDef)}


@dataclass(frozen=True)
class _Typed:
    """A subtree parameter's value while its definition is checked on its
    own: only the type is known."""

    kind: type


def _param(value: object) -> ParamValue:
    """A bound parameter's value, which the checks made a ParamValue (or a
    `_Typed` placeholder, in a subtree checked on its own, whose plan is
    thrown away)."""
    return cast(ParamValue, value)


def _type_of(value: object) -> type:
    return value.kind if isinstance(value, _Typed) else type(value)

"""What the team can observe of the assembly: the conditions a mission may
test (a `condition` node of a tree).

Each condition reads what the robots themselves sense or believe, never the
simulator's ground truth: a latch reports it engaged, the crane knows which
node it believes it braces (a stuck crane may be wrong, and so is the
condition), the eye holds a pose estimate, the base knows its station and
the gripper what it holds. ``CONDITIONS`` is the registry the mission
checks read (name -> ``ConditionSpec``, parameters as ``ACTIONS`` declares
them); ``observe`` answers one on a world.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from world.actions import ENDS, SIDES, node_of


@dataclass(frozen=True)
class ConditionSpec:
    """A condition's name, its parameters (name -> type), their allowed
    values, and what it says."""

    name: str
    params: MappingProxyType
    allowed: MappingProxyType
    description: str


def _spec(name: str, params: dict[str, type], description: str) -> ConditionSpec:
    allowed = {"side": SIDES, "end": ENDS}
    return ConditionSpec(
        name,
        MappingProxyType(params),
        MappingProxyType({k: v for k, v in allowed.items() if k in params}),
        description,
    )


CONDITIONS: Mapping[str, ConditionSpec] = MappingProxyType(
    {
        c.name: c
        for c in (
            _spec(
                "docked",
                {"side": int, "end": str},
                "beam `side`'s `end` is latched into its node (the latch reports it)",
            ),
            _spec(
                "braced",
                {"side": int, "end": str},
                "the crane believes it braces the node beam `side`'s `end` docks into",
            ),
            _spec(
                "acquired",
                {"side": int, "end": str},
                "the eye holds a pose estimate of beam `side`'s `end` and its node",
            ),
            _spec("at_station", {"side": int}, "the base is at side `side`'s station"),
            _spec("holding", {"side": int}, "the manipulator's gripper holds beam `side`"),
        )
    }
)


def _observers() -> dict[str, Callable[[Any, Mapping[str, Any]], bool]]:
    def node(w: Any, p: Mapping[str, Any]) -> int:
        return node_of(p["side"], p["end"], w.sides)

    return {
        "docked": lambda w, p: (p["side"], p["end"]) in w.latches,
        "braced": lambda w, p: w.crane_belief == node(w, p),
        "acquired": lambda w, p: (p["side"], p["end"]) in w.acquired,
        "at_station": lambda w, p: w.base_side == p["side"],
        "holding": lambda w, p: w.held == p["side"],
    }


_OBSERVE = _observers()


def observe(world: Any, name: str, params: Mapping[str, Any]) -> bool:
    """Does condition `name` with `params` hold on `world` now, as the team
    sees it? (KeyError for a condition not in ``CONDITIONS``.)"""
    return bool(_OBSERVE[name](world, params))

"""The Pymunk world of the square assembly (docs/design.md): scene, agents,
actions, faults, simulated operators and the simulated clock.

Imports pymunk, numpy, pydantic, pyyaml and the standard library only;
numpy for its seeded generators and element-wise arithmetic, nothing whose
bytes depend on the CPU (docs/determinism.md).
Each name below is imported from its module when first used, so checking a
mission (which needs the settings and the actions) loads neither pymunk nor
numpy.
"""

# ruff: noqa: F401  (the TYPE_CHECKING imports are the re-exported names)

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names, for type checkers; at run time, __getattr__
    from world.actions import (
        ACTIONS,
        AGENTS,
        CLOCK_DIGITS,
        ENDS,
        SIDES,
        SYSTEM,
        TIME_EPS,
        ActionOutcome,
        ActionRun,
        ActionSpec,
        Verdict,
        node_of,
    )
    from world.core import Anomaly, NoDrivableLayout, SimulatedAttempt, SystemStats, World
    from world.interface import (
        ACCEPT,
        DECLINE,
        OperatorLike,
        OutcomeLike,
        RunLike,
        SceneLike,
        SpaceLike,
        TaskOffer,
        WorldLike,
    )
    from world.operators import (
        OperatorProfile,
        ProfileError,
        ProfileIssue,
        SimulatedOperator,
        make_operator,
        parse_operator_profiles,
    )
    from world.settings import WorldSettings

_HOMES = {
    "world.actions": ("ACTIONS", "AGENTS", "CLOCK_DIGITS", "ENDS", "SIDES", "SYSTEM", "TIME_EPS",
                      "ActionOutcome", "ActionRun", "ActionSpec", "Verdict", "node_of"),
    "world.core": ("Anomaly", "NoDrivableLayout", "SimulatedAttempt", "SystemStats", "World"),
    "world.interface": ("ACCEPT", "DECLINE", "OperatorLike", "OutcomeLike", "RunLike",
                        "SceneLike", "SpaceLike", "TaskOffer", "WorldLike"),
    "world.operators": ("OperatorProfile", "ProfileError", "ProfileIssue", "SimulatedOperator",
                        "make_operator", "parse_operator_profiles"),
    "world.settings": ("WorldSettings",),
}  # fmt: skip
_MODULE_OF = {name: module for module, names in _HOMES.items() for name in names}
__all__ = sorted(_MODULE_OF)


def __getattr__(name: str) -> Any:
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'world' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value

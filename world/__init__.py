"""The Pymunk world of the square assembly (DESIGN.md): scene, agents,
actions, faults, simulated operators and the simulated clock.

Imports pymunk, numpy, pydantic, pyyaml and the standard library only.
"""

from world.actions import (
    ACTIONS,
    AGENTS,
    ENDS,
    SIDES,
    ActionOutcome,
    ActionRun,
    ActionSpec,
    Verdict,
    node_of,
)
from world.core import Anomaly, AttemptRecord, GroupStats, SystemStats, World
from world.operators import (
    OperatorProfile,
    ProfileError,
    ProfileIssue,
    SimulatedOperator,
    make_operator,
    parse_operator_profiles,
)
from world.settings import WorldSettings

__all__ = [
    "ACTIONS",
    "AGENTS",
    "ENDS",
    "SIDES",
    "ActionOutcome",
    "ActionRun",
    "ActionSpec",
    "Anomaly",
    "AttemptRecord",
    "GroupStats",
    "OperatorProfile",
    "ProfileError",
    "ProfileIssue",
    "SimulatedOperator",
    "SystemStats",
    "Verdict",
    "World",
    "WorldSettings",
    "make_operator",
    "node_of",
    "parse_operator_profiles",
]

"""The Pymunk world of the square assembly (DESIGN.md): scene, agents,
actions, faults, simulated operators and the simulated clock.

Imports pymunk, numpy, pydantic, pyyaml and the standard library only.
"""

from world.actions import (
    ACTIONS,
    AGENTS,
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
from world.core import Anomaly, SimulatedAttempt, SystemStats, World
from world.interface import OperatorLike, OutcomeLike, RunLike, SceneLike, SpaceLike, WorldLike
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
    "SYSTEM",
    "TIME_EPS",
    "ActionOutcome",
    "ActionRun",
    "ActionSpec",
    "Anomaly",
    "OperatorLike",
    "OperatorProfile",
    "OutcomeLike",
    "ProfileError",
    "ProfileIssue",
    "RunLike",
    "SceneLike",
    "SimulatedAttempt",
    "SimulatedOperator",
    "SpaceLike",
    "SystemStats",
    "Verdict",
    "World",
    "WorldLike",
    "WorldSettings",
    "make_operator",
    "node_of",
    "parse_operator_profiles",
]

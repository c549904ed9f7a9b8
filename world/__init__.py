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
    DEFAULT_PROFILES,
    OperatorProfile,
    ProfileError,
    SimulatedOperator,
    load_operator_profiles,
    make_operator,
    parse_operator_profiles,
)
from world.settings import WorldSettings

__all__ = [
    "ACTIONS",
    "AGENTS",
    "DEFAULT_PROFILES",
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
    "load_operator_profiles",
    "make_operator",
    "node_of",
    "parse_operator_profiles",
]

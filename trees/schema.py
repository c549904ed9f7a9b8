"""The mission format: pydantic models of a mission file.

A mission names its agents, the settings of its skills (operator prior,
fixed mode for pre-scripted tasks), its policy, reusable subtrees and the
tree itself. Tree nodes are mappings keyed by their kind, whose value is
the node's name:

    sequence: side            # children run in order (`memory: false`: reactive)
    selector: try_both        # children tried in order until one succeeds
    parallel: look_and_brace  # children run at once; `success: all | one | N`
    repeat: square            # `count` copies of `child`, loop variable `var`
    task: dock_first          # one task of a skill, e.g. manipulator.dock
    subtree: side_of_square   # a named subtree, with `args` for its params
    condition: docked_yet     # what the team can observe, e.g. `check: docked`
    retry: dock_again         # run `child` again after a failure, `attempts` in all
    timeout: quick_look       # fail `child` after `seconds` of simulated time
    invert: not_braced        # success <-> failure of `child`
    force_success: best_effort    # `child`'s failure counts as success
    force_failure: look_only      # `child`'s success counts as failure
    once: first_time_only     # `child` runs once; later ticks give its result

The node kinds and the py_trees composites and decorators they compile to
are listed in `trees.nodes`; `docs/missions.md` is the author's guide.

Values written `$name` refer to a loop variable or a subtree parameter.
Models are strict (YAML 1.1's `on`/`no` are not strings) and forbid unknown
keys, so the JSON Schema (draft 7) they produce helps editors too.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Annotated, Literal

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag, create_model

from arbitration import cost
from world import WorldSettings

Name = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", max_length=64)]
SkillName = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*\.[A-Za-z_][A-Za-z0-9_]*$")]
ParamValue = bool | int | float | str
Mode = Literal["autonomous", "operator"]
NODE_KINDS = (
    "sequence",
    "selector",
    "parallel",
    "repeat",
    "task",
    "subtree",
    "condition",
    "retry",
    "timeout",
    "invert",
    "force_success",
    "force_failure",
    "once",
)
DECORATOR_KINDS = ("retry", "timeout", "invert", "force_success", "force_failure", "once")
DEFAULT_ATTEMPTS = 20  # a task's attempt limit when neither it nor the mission sets one
TAG_PREFIX = "node:"  # union tags in error locations; never a key of the data


class Strict(BaseModel):
    # allow_inf_nan: no number of a mission is infinite (a price, a prior, a param)
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


TAKEOVER_DESCRIPTION = (
    "may the operator take control of an autonomous attempt on their own? "
    "Default: yes for an arbitrated task, no for a task whose mode is fixed"
)


class TaskNode(Strict):
    task: Name = Field(description="the task's name, unique among its siblings")
    skill: SkillName = Field(description="agent.action, e.g. manipulator.dock")
    params: dict[str, ParamValue] = Field(default_factory=dict)
    mode: Mode | None = Field(None, description="fix the mode: a pre-scripted task")
    takeover: bool | None = Field(None, description=TAKEOVER_DESCRIPTION)
    policy: str | None = Field(
        None, description="this task's policy, e.g. threshold:2; the mission's by default"
    )
    operator_prior: float | None = Field(
        None, gt=0, description="expected seconds of an operator's first trial of this task"
    )
    attempts: int | None = Field(
        None, ge=1, le=1000, description="attempts before the task fails; the mission's by default"
    )


class SequenceNode(Strict):
    sequence: Name
    children: list[Node] = Field(min_length=1)
    memory: bool = Field(
        True,
        description="true: a child that succeeded is not run again; false (reactive): every "
        "tick starts again from the first child",
    )


class SelectorNode(Strict):
    selector: Name
    children: list[Node] = Field(min_length=1)
    memory: bool = Field(
        True,
        description="true: go on with the running child; false (reactive): every tick tries "
        "again from the first child",
    )


class ParallelNode(Strict):
    parallel: Name
    children: list[Node] = Field(min_length=1)
    success: Literal["all", "one"] | Annotated[int, Field(ge=1)] = Field(
        "all", description="succeed when all / one / this many children succeed"
    )


class ConditionNode(Strict):
    condition: Name = Field(description="the condition's name, unique among its siblings")
    check: str = Field(description="what to observe: docked, braced, acquired, at_station, holding")
    params: dict[str, ParamValue] = Field(default_factory=dict)


class RetryNode(Strict):
    retry: Name
    attempts: int = Field(ge=1, le=1000, description="runs of `child` at most, the first included")
    child: Node


class TimeoutNode(Strict):
    timeout: Name
    seconds: float = Field(gt=0, description="simulated seconds before `child` is stopped")
    child: Node


class InvertNode(Strict):
    invert: Name
    child: Node


class ForceSuccessNode(Strict):
    force_success: Name
    child: Node


class ForceFailureNode(Strict):
    force_failure: Name
    child: Node


class OnceNode(Strict):
    once: Name
    child: Node


class RepeatNode(Strict):
    repeat: Name
    count: int = Field(ge=1, le=1000)
    var: Name | None = Field(None, description="loop variable, 0..count-1")
    child: Node


class SubtreeNode(Strict):
    subtree: Name = Field(description="which subtree to use")
    name: Name | None = Field(None, description="this node's name; the subtree's by default")
    args: dict[str, ParamValue] = Field(default_factory=dict)


def _node_kind(value: object) -> str | None:
    if isinstance(value, dict):
        kinds = [k for k in NODE_KINDS if k in value]
        if len(kinds) == 1:
            return TAG_PREFIX + kinds[0]
    elif isinstance(value, BaseModel):
        return TAG_PREFIX + next(k for k in NODE_KINDS if k in type(value).model_fields)
    return None


Node = Annotated[
    Annotated[SequenceNode, Tag(TAG_PREFIX + "sequence")]
    | Annotated[SelectorNode, Tag(TAG_PREFIX + "selector")]
    | Annotated[ParallelNode, Tag(TAG_PREFIX + "parallel")]
    | Annotated[RepeatNode, Tag(TAG_PREFIX + "repeat")]
    | Annotated[TaskNode, Tag(TAG_PREFIX + "task")]
    | Annotated[SubtreeNode, Tag(TAG_PREFIX + "subtree")]
    | Annotated[ConditionNode, Tag(TAG_PREFIX + "condition")]
    | Annotated[RetryNode, Tag(TAG_PREFIX + "retry")]
    | Annotated[TimeoutNode, Tag(TAG_PREFIX + "timeout")]
    | Annotated[InvertNode, Tag(TAG_PREFIX + "invert")]
    | Annotated[ForceSuccessNode, Tag(TAG_PREFIX + "force_success")]
    | Annotated[ForceFailureNode, Tag(TAG_PREFIX + "force_failure")]
    | Annotated[OnceNode, Tag(TAG_PREFIX + "once")],
    Discriminator(
        _node_kind,
        custom_error_type="node_kind",
        custom_error_message=f"a tree node needs exactly one of the keys {', '.join(NODE_KINDS)}",
    ),
]


class SkillSettings(Strict):
    operator_prior: float | None = Field(
        None, gt=0, le=1e5, description="expected seconds of an operator's first trial"
    )
    mode: Mode | None = Field(None, description="fix the mode of every task of this skill")
    takeover: bool | None = Field(None, description=TAKEOVER_DESCRIPTION)
    context: list[Name] = Field(
        default_factory=list,
        description="task parameters that key the system model, e.g. [end]: a task's model "
        "is built from the attempts of tasks with the same values (borrowing from the "
        "skill's other attempts where those are few); none: one model for the skill",
    )


# The mission's prices are arbitration's `Prices`, field for field: the
# settings model is made from the dataclass, so the two cannot drift.
if TYPE_CHECKING:
    PricesSettings = Strict
else:
    PricesSettings = create_model(
        "Prices",
        __base__=Strict,
        __doc__=cost.Prices.__doc__,
        **{
            f.name: (float, Field(f.default, ge=0, le=1e6))
            for f in dataclasses.fields(cost.Prices)
        },
    )


class PolicySettings(Strict):
    name: str = Field("principled", description="principled, full, autonomous, operator, ...")
    prices: PricesSettings = Field(default_factory=PricesSettings)
    take_back: float | None = Field(
        None, gt=1, le=1e6, description="take-back constant c; leave out for infinity (never)"
    )


ParamType = Literal["int", "float", "str", "bool"]


class ParamDef(Strict):
    """A subtree parameter with a default: used where a use leaves it out."""

    type: ParamType
    default: ParamValue


class SubtreeDef(Strict):
    description: str = ""
    params: dict[Name, ParamType | ParamDef] = Field(
        default_factory=dict,
        description="name: type, or name: {type, default} for a parameter a use may leave out",
    )
    tree: Node


class Mission(Strict):
    mission: Name = Field(description="the mission's name; the root of node ids")
    description: str = ""
    world: WorldSettings = Field(default_factory=WorldSettings)
    agents: list[Name] = Field(min_length=1)
    skills: dict[SkillName, SkillSettings] = Field(default_factory=dict)
    policy: PolicySettings = Field(default_factory=PolicySettings)
    attempts: int = Field(
        DEFAULT_ATTEMPTS,
        ge=1,
        le=1000,
        description="attempts of a task (system's and operator's) before it fails, for every "
        "task that sets none",
    )
    calibration: str | None = Field(
        None, description="JSON-lines attempts for the system model, relative to this file"
    )
    subtrees: dict[Name, SubtreeDef] = Field(default_factory=dict)
    tree: Node


for _model in (
    SequenceNode,
    SelectorNode,
    ParallelNode,
    RepeatNode,
    RetryNode,
    TimeoutNode,
    InvertNode,
    ForceSuccessNode,
    ForceFailureNode,
    OnceNode,
    SubtreeDef,
    Mission,
):
    _model.model_rebuild()

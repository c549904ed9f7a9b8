"""The building blocks of the mission format (`trees.schema`) and of its
tree's node kinds (`trees.kinds`): the strict base model, names, values
and modes. Imports nothing of trees/."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

NAME_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*$"
SKILL_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*\.[A-Za-z_][A-Za-z0-9_]*$"
Name = Annotated[str, Field(pattern=NAME_PATTERN, max_length=64)]
SkillName = Annotated[str, Field(pattern=SKILL_PATTERN)]
# Each pattern in words, for the error of a value that does not match it
# (pydantic's own message shows the regular expression).
PATTERN_WORDS = {
    NAME_PATTERN: "a name is letters, digits and _, not starting with a digit",
    SKILL_PATTERN: "a skill is agent.action, e.g. manipulator.dock",
}
ParamValue = bool | int | float | str
Mode = Literal["autonomous", "operator"]
DEFAULT_ATTEMPTS = 20  # a task's attempt limit when neither it nor the mission sets one
TAG_PREFIX = "node:"  # union tags in error locations; never a key of the data


class Strict(BaseModel):
    # allow_inf_nan: no number of a mission is infinite (a price, a prior, a param)
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


TAKEOVER_DESCRIPTION = (
    "may the operator take control of an autonomous attempt on their own? "
    "Default: yes for an arbitrated task, no for a task whose mode is fixed"
)

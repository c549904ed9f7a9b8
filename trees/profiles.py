"""Reading an operator profile file as strictly as a mission file.

The YAML goes through the same positioned reader (`trees.source`): duplicate
keys, anchors, aliases, tags and merge keys are refused with line and
column. The plain data is then validated by the world's own profile model
(`world.parse_operator_profiles`), and every problem it names by data path is
mapped back to where that path stands in the file, an unknown key or a
curve's unknown family said as the mission loader says it. All errors come
at once, as one MissionError of `path:line:col: message` lines. A mission
file given for a profile file is said to be one, in one line.
"""

from __future__ import annotations

from trees.errors import MissionError, did_you_mean, unknown_key
from trees.source import read_yaml
from world import OperatorProfile, ProfileError, ProfileIssue, parse_operator_profiles
from world.operators import dotted, shown


def load_operator_profiles(
    path: str, text: str | bytes | None = None
) -> dict[str, OperatorProfile]:
    """The profiles of the file at `path` (or of `text`, `path` then only
    naming it), keyed by operator name; MissionError with every problem."""
    located = read_yaml(path, text, what="operator profile")
    data = located.data
    if isinstance(data, dict) and isinstance(data.get("mission"), str):  # a profile is a mapping
        has = " and ".join(f"{key}:" for key in ("mission", "tree") if key in data)
        message = (
            f"not an operator profile file: it looks like a mission (it has {has}), "
            "not a mapping of operator name -> profile"
        )
        raise MissionError([located.error(("mission",), message, at_key=True)])
    try:
        return parse_operator_profiles(data)
    except ProfileError as exc:
        errors = [located.error(i.path, _in_words(i), at_key=i.at_key) for i in exc.issues]
        raise MissionError(errors) from None


def _in_words(issue: ProfileIssue) -> str:
    """`issue` as the mission loader words it where a word is not one of
    its choices: a close one, and for a key every valid one."""
    if not issue.choices:
        return str(issue)
    if issue.at_key:
        return unknown_key(f"{dotted(issue.path[:-1])}: ", shown(issue.given), issue.choices)
    return f"{issue}{did_you_mean(issue.given, issue.choices)}"


__all__ = ["load_operator_profiles"]

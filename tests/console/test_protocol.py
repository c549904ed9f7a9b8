"""The protocol's parser: what a client may say, and that anything else is
refused with a ProtocolError saying why (never another error)."""

import contextlib
import json

import jsonschema
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from executive.console.protocol import SCHEMA, ProtocolError, error, parse

GOOD = [
    {"op": "accept"},
    {"op": "accept", "node": "square/side[0]/grasp"},
    {"op": "decline"},
    {"op": "decline", "node": "square/side[0]/dock_first", "offer": 3},
    {"op": "accept", "offer": 2**53 - 1},
    {"op": "drive", "agent": "eye", "vx": 0.1, "vy": -0.2},
    {"op": "drive", "agent": "manipulator", "vx": 0, "vy": 0, "w": 0.3},
    {"op": "act", "action": "grip"},
    {"op": "take_over"},
    {"op": "take_over", "agent": "crane"},
]

BAD = [
    "", "not json", "[]", "3", "null", '"accept"', "{}", '{"op": 3}', '{"op": "state"}',
    '{"op": "fly"}', '{"op": "accept", "extra": 1}', '{"op": "drive", "agent": "eye"}',
    '{"op": "drive", "agent": "eye", "vx": "1", "vy": 0}',
    '{"op": "drive", "agent": "eye", "vx": true, "vy": 0}',
    '{"op": "drive", "agent": "eye", "vx": NaN, "vy": 0}',
    '{"op": "drive", "agent": "eye", "vx": Infinity, "vy": 0}',
    '{"op": "drive", "agent": "eye", "vx": 1e400, "vy": 0}',
    '{"op": "drive", "agent": "eye", "vx": 101, "vy": 0}',
    '{"op": "drive", "agent": "robot", "vx": 0, "vy": 0}',
    '{"op": "act"}', '{"op": "act", "action": "jump"}', '{"op": "act", "action": ""}',
    '{"op": "take_over", "agent": 7}', '{"op": "accept", "node": ["a"]}',
    '{"op": "accept", "offer": 0}', '{"op": "accept", "offer": -1}',
    '{"op": "accept", "offer": true}', '{"op": "accept", "offer": 1.5}',
    '{"op": "accept", "offer": "3"}', '{"op": "decline", "offer": 9007199254740992}',
    "[" * 100_000, '{"op": "accept", "node": "' + "x" * 5000 + '"}', b"\xff\xfe",
]  # fmt: skip


@pytest.mark.parametrize("message", GOOD)
def test_what_a_client_may_say_parses_and_is_in_the_schema(message):
    assert parse(json.dumps(message)) == {**message, **({"w": 0.0} if message["op"] == "drive"
                                                        and "w" not in message else {})}
    jsonschema.Draft202012Validator(SCHEMA).validate(message)


@pytest.mark.parametrize("text", BAD)
def test_anything_else_is_refused_saying_why(text):
    with pytest.raises(ProtocolError) as refused:
        parse(text)
    assert str(refused.value)
    jsonschema.Draft202012Validator(SCHEMA).validate(error(str(refused.value)))


JSON = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=True) | st.integers() | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner,
                                                                max_size=5),
    max_leaves=12,
)  # fmt: skip
OPS = st.sampled_from(["accept", "decline", "drive", "act", "take_over", "state", "x"])


@settings(max_examples=300, deadline=None)
@given(st.one_of(JSON, st.dictionaries(st.sampled_from(
    ["op", "agent", "vx", "vy", "w", "action", "node", "z"]), JSON | OPS, max_size=5)))
def test_fuzzed_messages_parse_or_are_refused_never_crash(data):
    try:
        text = json.dumps(data)
    except (ValueError, TypeError):
        return
    try:
        message = parse(text)
    except ProtocolError:
        return
    jsonschema.Draft202012Validator(SCHEMA).validate(message)  # what passes is in the schema


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=64) | st.text(max_size=64))
def test_fuzzed_bytes_and_text_are_refused_or_parse(raw):
    with contextlib.suppress(ProtocolError):
        parse(raw)


def test_docs_console_md_holds_the_schema_as_the_code_has_it():
    from pathlib import Path

    from executive.console.protocol import schema_text

    text = (Path(__file__).resolve().parents[2] / "docs" / "console.md").read_text()
    block = text.split("<!-- the schema: executive.console.protocol.schema_text() -->\n```json\n")
    assert len(block) == 2 and block[1].split("\n```")[0] == schema_text()
    assert "![the console" in text and (Path(__file__).resolve().parents[2] / "docs"
                                        / "console.png").is_file()  # fmt: skip


def test_the_agents_and_actions_are_the_worlds():
    """One place for each: a person may act as the world's skills take
    actions and drive the world's agents, and nothing else."""
    from world.actions import AGENTS
    from world.person import ACTS

    for act in {a for acts in ACTS.values() for a in acts}:
        assert parse(json.dumps({"op": "act", "action": act})) == {"op": "act", "action": act}
    for agent in AGENTS:
        assert parse(json.dumps({"op": "take_over", "agent": agent}))["agent"] == agent
    with pytest.raises(ProtocolError, match="unknown action 'dock'"):
        parse(json.dumps({"op": "act", "action": "dock"}))  # a skill, not an action
    act_enum = SCHEMA["$defs"]["act"]["properties"]["action"]["enum"]
    assert sorted(act_enum) == sorted({a for acts in ACTS.values() for a in acts})

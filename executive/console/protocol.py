"""The console's protocol: JSON objects with an `op` on one WebSocket.

`SCHEMA` is the JSON Schema of every message, both ways (docs/console.md
prints it; the tests validate every message the server sends against it).
`parse` checks a client's message by hand, strictly (no unknown field, every
number finite and bounded), and raises `ProtocolError` saying what is wrong:
the server answers that with an `error` and changes nothing.
"""

from __future__ import annotations

import json
import math
from typing import Any

from world.actions import AGENTS as WORLD_AGENTS
from world.person import ACTS

AGENTS = list(WORLD_AGENTS)
# a person's actions (the `act` op): each skill's, as the world takes them, once each
ACTIONS = list(dict.fromkeys(act for acts in ACTS.values() for act in acts))
MAX_VELOCITY = 100.0  # |vx|, |vy|, |w| a drive may carry (the world clamps to its top speeds)
MAX_MESSAGE = 4096  # characters of a client's message


class ProtocolError(ValueError):
    """A client's message that is refused; the text says why."""


MAX_OFFER = 2**53  # an offer's number (the `offer` of accept, decline) is below it

_FIELDS: dict[str, dict[str, Any]] = {
    "accept": {"node": str, "offer": int},
    "decline": {"node": str, "offer": int},
    "drive": {"agent": str, "vx": float, "vy": float, "w": float},
    "act": {"action": str},
    "take_over": {"agent": str, "node": str},
}
_REQUIRED = {"drive": {"agent", "vx", "vy"}, "act": {"action"}}


def parse(text: str | bytes) -> dict[str, Any]:
    """A client's message as a checked dict; ProtocolError if it is not one."""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError:
            raise ProtocolError("a message is UTF-8 JSON text") from None
    if len(text) > MAX_MESSAGE:
        raise ProtocolError(f"a message is at most {MAX_MESSAGE} characters")
    try:
        message = json.loads(text, parse_constant=_no_constant)
    except (ValueError, RecursionError) as exc:
        raise ProtocolError(f"not JSON: {exc}") from None
    if not isinstance(message, dict):
        raise ProtocolError("a message is a JSON object with an 'op'")
    op = message.get("op")
    if not isinstance(op, str) or op not in _FIELDS:
        raise ProtocolError(f"unknown op {op!r} (the client's ops: {', '.join(_FIELDS)})")
    fields = _FIELDS[op]
    unknown = sorted(set(message) - set(fields) - {"op"})
    if unknown:
        raise ProtocolError(f"{op}: unknown field(s) {', '.join(unknown)}")
    missing = sorted(_REQUIRED.get(op, set()) - set(message))
    if missing:
        raise ProtocolError(f"{op}: missing field(s) {', '.join(missing)}")
    checked: dict[str, Any] = {"op": op}
    for name, value in message.items():
        if name == "op":
            continue
        if fields[name] is float:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ProtocolError(f"{op}: {name} must be a number")
            if not math.isfinite(value) or abs(value) > MAX_VELOCITY:
                raise ProtocolError(f"{op}: {name} must be finite, at most {MAX_VELOCITY:g}")
            checked[name] = float(value)
        elif fields[name] is int:
            if isinstance(value, bool) or not isinstance(value, int) or \
                    not 0 < value < MAX_OFFER:  # fmt: skip
                raise ProtocolError(f"{op}: {name} must be a whole number from 1")
            checked[name] = value
        else:
            if not isinstance(value, str) or not 0 < len(value) <= 200:
                raise ProtocolError(f"{op}: {name} must be a non-empty string")
            checked[name] = value
    if "agent" in checked and checked["agent"] not in AGENTS:
        agents = ", ".join(AGENTS)
        raise ProtocolError(f"{op}: unknown agent {checked['agent']!r} (agents: {agents})")
    if op == "act" and checked["action"] not in ACTIONS:
        raise ProtocolError(f"act: unknown action {checked['action']!r} ({', '.join(ACTIONS)})")
    if op == "drive":
        checked.setdefault("w", 0.0)
    return checked


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def error(message: str, op: str | None = None) -> dict[str, Any]:
    """The `error` reply (to the op it refuses, if it had a known one)."""
    return {"op": "error", "message": message, "to": op}


# -- the JSON Schema of every message ------------------------------------
_NUMBER = {"type": "number"}
_POSE = {
    "type": "object",
    "required": ["x", "y", "a"],
    "properties": {"x": _NUMBER, "y": _NUMBER, "a": _NUMBER},
}
_NULLABLE_STR = {"type": ["string", "null"]}
_PARAMS = {"type": "object", "additionalProperties": {"type": ["integer", "string"]}}
_OFFER_BODY = {
    "node": {"type": "string"},
    "agent": {"enum": AGENTS},
    "skill": {"type": "string"},
    "params": _PARAMS,
    "reason": {"type": "string"},
    "may_decline": {"type": "boolean"},
    "id": {"type": "integer", "minimum": 1,
           "description": "this offer's number (a task offered again has a new one)"},
    "answer_within": {"oneOf": [{"type": "number", "exclusiveMinimum": 0}, {"type": "null"}],
                      "description": "s to answer an offer they may decline before it is "
                      "declined for them; null: no limit (or it may not be declined)"},
    "waited": {**_NUMBER, "minimum": 0, "description": "s it has been open (server's clock)"},
}
_OFFER = {"type": "object", "required": list(_OFFER_BODY), "properties": _OFFER_BODY,
          "additionalProperties": False}  # fmt: skip
_TASK = {
    "type": "object",
    "required": ["node", "agent", "skill", "params", "by", "running"],
    "properties": {
        "node": {"type": "string"},
        "agent": {"enum": AGENTS},
        "skill": {"type": "string"},
        "params": _PARAMS,
        "by": {"type": "string", "description": "'system' or the operator's name"},
        "running": {"type": "boolean", "description": "an attempt is under way"},
        "goal": {"oneOf": [_POSE, {"type": "null"}],
                 "description": "the pose the agent should reach (the person's own attempt)"},
        "acts": {"type": "array", "items": {"enum": ACTIONS}},
        "speed": {**_NUMBER, "description": "top speed of the driven agent, m/s"},
        "turn": {**_NUMBER, "description": "top turn rate, rad/s"},
        "spent": {**_NUMBER, "description": "the person's working time on the trial, s"},
        "deadline": {"type": ["number", "null"], "description": "take-back at c*N, s"},
        "repair": {"oneOf": [{
            "type": "object", "required": ["detail", "left"], "additionalProperties": False,
            "properties": {"detail": {"type": "string"},
                           "left": {**_NUMBER, "minimum": 0, "description": "simulated s"}},
        }, {"type": "null"}], "description": "what the world mends before the person's "
            "controls move anything (a stuck crane freed, a dropped beam recovered); null: "
            "they drive"},
    },
}  # fmt: skip


def _message(op: str, properties: dict[str, Any], required: list[str]) -> dict[str, Any]:
    return {
        "type": "object",
        "required": ["op", *required],
        "properties": {"op": {"const": op}, **properties},
        "additionalProperties": False,
    }


SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "executive console protocol",
    "description": "Every message on /ws, either way: a JSON object with an op.",
    "oneOf": [{"$ref": f"#/$defs/{op}"} for op in (
        "state", "offer", "closed", "result", "end", "error",
        "accept", "decline", "drive", "act", "take_over")],
    "$defs": {
        # server -> client
        "state": _message("state", {
            "t": {**_NUMBER, "description": "simulated seconds"},
            "role": {"enum": ["driver", "watcher"]},
            "operator": {"type": "string"},
            "speed": _NUMBER,
            "world": {"type": "object", "required": ["beams", "nodes", "agents"]},
            "active": {"oneOf": [_TASK, {"type": "null"}]},
            "tasks": {"type": "array", "items": _TASK},
            "offer": {"oneOf": [_OFFER, {"type": "null"}]},
            "tree": {"type": "array", "items": {"type": "object",
                     "required": ["id", "name", "parent", "status"]}},
            "decisions": {"type": "array", "items": {"type": "object"}},
            "curve": {"type": "object", "additionalProperties": {
                "type": "array", "items": _NUMBER}},
        }, ["t", "role", "operator", "speed", "world", "active", "tasks", "offer", "tree",
            "decisions", "curve"]),
        "offer": _message("offer", _OFFER_BODY, list(_OFFER_BODY)),
        "closed": _message("closed", {
            "node": {"type": "string"},
            "skill": {"type": "string"},
            "id": {"type": "integer", "minimum": 1, "description": "the offer's number"},
            "declined": {"type": "boolean", "description": "declined for the person (the "
                         "robots do it); false: withdrawn, the tree stopped the task"},
            "reason": {"type": "string"},
        }, ["node", "skill", "id", "declined", "reason"]),
        "result": _message("result", {
            "node": {"type": "string"},
            "outcome": {"enum": ["success", "failure", "catastrophic", "aborted"]},
            "detail": {"type": "string"},
            "duration": {**_NUMBER, "description": "working time, s (server's clock)"},
        }, ["node", "outcome", "detail", "duration"]),
        "end": _message("end", {
            "status": {"type": "string"},
            "sim_time": _NUMBER,
            "operator_time": _NUMBER,
        }, ["status", "sim_time", "operator_time"]),
        "error": _message("error", {
            "message": {"type": "string"},
            "to": _NULLABLE_STR,
        }, ["message", "to"]),
        # client -> server
        **{op: _message(op, {
            "node": {"type": "string", "description": "refused unless the open offer's"},
            "offer": {"type": "integer", "minimum": 1, "maximum": MAX_OFFER - 1,
                      "description": "the offer's id: refused unless the open offer's"},
        }, []) for op in ("accept", "decline")},
        "drive": _message("drive", {
            "agent": {"enum": AGENTS},
            "vx": {**_NUMBER, "maximum": MAX_VELOCITY, "minimum": -MAX_VELOCITY},
            "vy": {**_NUMBER, "maximum": MAX_VELOCITY, "minimum": -MAX_VELOCITY},
            "w": {**_NUMBER, "maximum": MAX_VELOCITY, "minimum": -MAX_VELOCITY},
        }, ["agent", "vx", "vy"]),
        "act": _message("act", {"action": {"enum": ACTIONS}}, ["action"]),
        "take_over": _message("take_over", {
            "agent": {"enum": AGENTS},
            "node": {"type": "string",
                     "description": "the robot task's node: refused unless that task runs now"},
        }, []),
    },
}  # fmt: skip


def schema_text() -> str:
    return json.dumps(SCHEMA, indent=2)

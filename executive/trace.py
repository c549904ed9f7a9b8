"""A run as a Chrome trace (the Trace Event Format that chrome://tracing,
Perfetto's UI and speedscope open): `executive report LOG --format trace
-o run.json`.

One process, the mission; one thread per agent (named by a metadata event).
Each attempt is a complete event ("X") on its agent's thread, from its
start to its end in simulated microseconds, named by its skill, its
category its outcome, its args the attempt's log line; each decision an
instant event ("i") on the agent's thread at its time; each repair a
complete event of its own. Read from the log alone, like `inspect`.
"""

from __future__ import annotations

import json
from typing import Any

from executive.log import LogContents
from trees.events import AttemptEvent, DecisionEvent, RepairEvent

MICROSECONDS = 1e6  # the format's unit; the log's times are simulated seconds
PID = 1


def trace_events(log: LogContents) -> dict[str, Any]:
    """The trace of `log` as the format's JSON object."""
    agents: dict[str, int] = {}

    def tid(agent: str) -> int:
        return agents.setdefault(agent, len(agents) + 1)

    events: list[dict[str, Any]] = []
    for event in log.events:
        if isinstance(event, AttemptEvent):
            line = event.to_json()
            events.append({
                "name": event.task.skill, "cat": event.outcome, "ph": "X",
                "ts": event.t_start * MICROSECONDS,
                "dur": (event.t_end - event.t_start) * MICROSECONDS,
                "pid": PID, "tid": tid(event.task.agent),
                "args": {k: v for k, v in line.items() if k != "event"},
            })  # fmt: skip
        elif isinstance(event, DecisionEvent):
            line = event.to_json()
            events.append({
                "name": f"{line['choice']} ({line['kind']})", "cat": "decision", "ph": "i",
                "s": "t", "ts": event.t * MICROSECONDS, "pid": PID,
                "tid": tid(event.task.agent),
                "args": {k: v for k, v in line.items() if k != "event"},
            })  # fmt: skip
        elif isinstance(event, RepairEvent):
            line = event.to_json()
            events.append({
                "name": "repair", "cat": "repair", "ph": "X",
                "ts": event.t_start * MICROSECONDS,
                "dur": (event.t_end - event.t_start) * MICROSECONDS,
                "pid": PID, "tid": tid(event.task.agent),
                "args": {k: v for k, v in line.items() if k != "event"},
            })  # fmt: skip
    header = log.header
    name = header.mission if header is not None else "mission"
    meta: list[dict[str, Any]] = [
        {"name": "process_name", "ph": "M", "pid": PID, "tid": 0, "args": {"name": name}}
    ]
    meta += [
        {"name": "thread_name", "ph": "M", "pid": PID, "tid": n, "args": {"name": agent}}
        for agent, n in agents.items()
    ]
    return {"traceEvents": meta + events, "displayTimeUnit": "ms",
            "otherData": {"time": "simulated", "log": log.path}}  # fmt: skip


def write_trace(log: LogContents, path: str) -> int:
    """Write the trace of `log` to `path`; returns its size in bytes. Raises
    ValueError if the file cannot be written."""
    from executive.outputs import write_text

    text = json.dumps(trace_events(log), separators=(",", ":"), allow_nan=False)
    return write_text(path, text, "trace")

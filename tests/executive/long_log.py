"""A long run log made from a real one: the body of a mission's log (every
event but the header and the end) repeated with its times shifted, as if
the same tree ran again and again, so that a reader, `inspect` and the HTML
report can be tried on 100,000+ events without simulating for an hour."""

from __future__ import annotations

import json
from pathlib import Path

TIME_KEYS = ("t", "t_start", "t_end")


def write_long_log(source: Path, target: Path, min_events: int) -> int:
    """Write to `target` the log `source` with its body repeated until it
    holds at least `min_events` events; each repeat starts where the last
    one ended. Returns the number of events written."""
    lines = source.read_text(encoding="utf-8").splitlines()
    header, body, end = lines[0], lines[1:-1], json.loads(lines[-1])
    assert end["event"] == "end", "the source log must be complete"
    events = [json.loads(line) for line in body]
    span = end["sim_time"]
    repeats = -(-(min_events - 2) // len(events))
    written = 2
    with target.open("w", encoding="utf-8") as out:
        out.write(header + "\n")
        for k in range(repeats):
            for event in events:
                shifted = dict(event)
                for key in TIME_KEYS:
                    if key in shifted:
                        shifted[key] = round(shifted[key] + k * span, 6)
                out.write(json.dumps(shifted, separators=(",", ":")) + "\n")
                written += 1
        end["sim_time"] = round(span * repeats, 6)
        out.write(json.dumps(end, separators=(",", ":")) + "\n")
    return written

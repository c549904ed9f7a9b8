"""The JSON-lines run log: one event a line, flushed as it happens, so a
crash or Ctrl-C leaves a valid prefix; and a reader that stops at damage
with a message naming the line.

JSON has no infinity, so non-finite numbers are written as the strings
"inf", "-inf" and "nan".
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field


def _plain(value: object) -> object:
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def encode(event: dict) -> str:
    return json.dumps(_plain(event), separators=(",", ":"), allow_nan=False)


class JsonlLog:
    """An observer that writes each event as one line and flushes it."""

    def __init__(self, path: str):
        self.path = path
        try:
            self._file = open(path, "w", encoding="utf-8")  # noqa: SIM115 (closed in close())
        except OSError as exc:
            raise ValueError(f"{path}: cannot write the log: {exc.strerror}") from None

    def callback(self, event: dict) -> None:
        self._file.write(encode(event) + "\n")
        self._file.flush()

    def flush(self) -> None:
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        if not self._file.closed:
            self.flush()
            self._file.close()


@dataclass
class LogContents:
    path: str
    events: list[dict] = field(default_factory=list)
    damage: str | None = None  # "path:N: what is wrong", where reading stopped

    @property
    def header(self) -> dict | None:
        return self.events[0] if self.events and self.events[0].get("event") == "header" else None

    def of(self, kind: str) -> list[dict]:
        return [e for e in self.events if e.get("event") == kind]


def read_log(path: str) -> LogContents:
    """Every event up to the first damaged line. Raises ValueError if the
    file cannot be read or does not start with a header."""
    contents = LogContents(path)
    try:
        handle = open(path, encoding="utf-8", errors="strict")  # noqa: SIM115
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the log: {exc.strerror}") from None
    with handle:
        try:
            for number, line in enumerate(handle, start=1):
                if not line.endswith("\n"):
                    contents.damage = f"{path}:{number}: the last line is cut off"
                    break
                try:
                    event = json.loads(line)
                except json.JSONDecodeError as exc:
                    contents.damage = f"{path}:{number}: damaged line ({exc.msg})"
                    break
                if not isinstance(event, dict) or "event" not in event:
                    contents.damage = f"{path}:{number}: not an event"
                    break
                contents.events.append(event)
        except UnicodeDecodeError:
            contents.damage = f"{path}:{len(contents.events) + 1}: not UTF-8 text"
    if contents.header is None:
        where = contents.damage or f"{path}:1: no header"
        raise ValueError(f"{where}: not a run log (the first line must be the header)")
    return contents

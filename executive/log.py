"""The JSON-lines run log: one event a line (its `to_json()`), flushed as
it happens, so a crash or Ctrl-C leaves a valid prefix; and a reader that
gives the typed events back and stops at damage with a message naming the
line."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import TypeVar

from trees.events import Event, HeaderEvent, from_json

E = TypeVar("E", bound=Event)


def encode(event: Event) -> str:
    return json.dumps(event.to_json(), separators=(",", ":"), allow_nan=False)


class JsonlLog:
    """An observer that writes each event as one line and flushes it."""

    def __init__(self, path: str):
        self.path = path
        try:
            self._file = open(path, "w", encoding="utf-8")  # noqa: SIM115 (closed in close())
        except OSError as exc:
            raise ValueError(f"{path}: cannot write the log: {exc.strerror}") from None

    def callback(self, event: Event) -> None:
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
    events: list[Event] = field(default_factory=list)
    damage: str | None = None  # "path:N: what is wrong", where reading stopped

    @property
    def header(self) -> HeaderEvent | None:
        first = self.events[0] if self.events else None
        return first if isinstance(first, HeaderEvent) else None

    def of(self, kind: type[E]) -> list[E]:
        return [e for e in self.events if isinstance(e, kind)]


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
                    obj = json.loads(line)
                except json.JSONDecodeError as exc:
                    contents.damage = f"{path}:{number}: damaged line ({exc.msg})"
                    break
                try:
                    contents.events.append(from_json(obj))
                except ValueError as exc:
                    contents.damage = f"{path}:{number}: {exc}"
                    break
        except UnicodeDecodeError:
            contents.damage = f"{path}:{len(contents.events) + 1}: not UTF-8 text"
    if contents.header is None:
        where = contents.damage or f"{path}:1: no header"
        raise ValueError(f"{where}: not a run log (the first line must be the header)")
    return contents

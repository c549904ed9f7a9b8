"""One event stream, many observers (after BehaviorTree.CPP's loggers).

Everything that happens in a run — status changes, decisions, attempts,
operator requests — is an event: a flat dict with an `event` key and the
fields DESIGN.md lists. Sinks (the JSON-lines log, the summary, test
recorders) are observers of the one stream; none of them is special.
"""

from __future__ import annotations

from typing import Protocol


class Observer(Protocol):
    def callback(self, event: dict) -> None: ...

    def flush(self) -> None: ...


class EventStream:
    """Delivers each event to every observer, in the order they subscribed."""

    def __init__(self, observers: list[Observer] | None = None):
        self.observers: list[Observer] = list(observers or [])

    def subscribe(self, observer: Observer) -> None:
        self.observers.append(observer)

    def emit(self, event: str, **fields: object) -> None:
        record = {"event": event, **fields}
        for observer in self.observers:
            observer.callback(record)

    def flush(self) -> None:
        for observer in self.observers:
            observer.flush()


class Recorder:
    """An observer that keeps every event (tests, and the summary)."""

    def __init__(self) -> None:
        self.events: list[dict] = []

    def callback(self, event: dict) -> None:
        self.events.append(event)

    def flush(self) -> None:
        pass

    def of(self, kind: str) -> list[dict]:
        return [e for e in self.events if e["event"] == kind]

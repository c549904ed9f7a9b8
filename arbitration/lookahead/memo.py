"""What a lookahead policy keeps of what its decisions derive.

A decision derives much from data that mostly stay the same from one
decision to the next (a history, a system model, the outlook's task tuples,
the fitted model's inputs). `Memo` keeps such values under a key of exact
values and the objects they were made of; `LookaheadCaches` is one policy
object's set of them, made with it and dropped with it, so nothing a
decision keeps outlives the policy (a fresh policy decides as a kept one:
tests/executive/test_outlook_kept.py).
"""

from __future__ import annotations

from collections.abc import Callable
from operator import is_
from typing import Any, Generic, TypeVar

_V = TypeVar("_V")


class Memo(Generic[_V]):
    """What a decision derives from data that mostly stays the same from
    one decision to the next (a history, a system model, the outlook's task
    tuples, the fitted model's inputs), kept for the next decisions: under
    a key of exact values and the objects an entry was made of, held so
    that no other object can take their ids while it lives (a hit is made
    of those very objects). Cleared whole at `size` entries, so a worker
    running many missions holds only the recent ones."""

    def __init__(self, size: int):
        self._size = size
        self._items: dict[object, tuple[tuple[object, ...], _V]] = {}

    def get(self, key: object, make: Callable[[], _V], held: tuple[object, ...] = ()) -> _V:
        hit = self._items.get(key)
        if hit is not None and len(hit[0]) == len(held) and all(map(is_, hit[0], held)):
            return hit[1]
        return self._made(key, make, held)

    def of(self, obj: object, make: Callable[[], _V]) -> _V:
        """What is made of this very object."""
        hit = self._items.get(id(obj))
        if hit is not None and len(hit[0]) == 1 and hit[0][0] is obj:
            return hit[1]
        return self._made(id(obj), make, (obj,))

    def _made(self, key: object, make: Callable[[], _V], held: tuple[object, ...]) -> _V:
        value = make()
        if len(self._items) >= self._size:
            self._items.clear()
        self._items[key] = (held, value)
        return value

    def clear(self) -> None:
        self._items.clear()


class LookaheadCaches:
    """The memos of one lookahead policy object (sizes: the entries kept
    before a memo is cleared whole)."""

    def __init__(self) -> None:
        self.envelopes: Memo[Any] = Memo(256)  # a system model's lines' lower envelope
        self.speeds: Memo[list[float]] = Memo(64)  # k**slope * fatigue tables
        self.records: Memo[Any] = Memo(1024)  # a history's record and retry figures
        self.models: Memo[Any] = Memo(64)  # a trial-time model of exact data
        self.fitted: Memo[Any] = Memo(64)  # an outlook's histories' model
        self.tallies: Memo[Any] = Memo(64)  # a task tuple's counts
        self.places: Memo[Any] = Memo(64)  # a task tuple's positions
        self.rollouts: Memo[Any] = Memo(4)  # a decision's rollout, with its plans
        self.residuals: Memo[Any] = Memo(16)  # the fatigue fit's residuals of a model and work

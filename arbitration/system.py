"""The autonomous system's model (MODEL.md, Eq 2-6).

The system does not learn, so each recorded attempt is a sample from a static
distribution. Attempts are grouped by how many failures preceded them in their
trial; each group gives a success rate, mean durations and a catastrophic
rate, and the expected time of a plan "try, and hand off after h failures" is
the recursion of Eq 2. The best plan over h is Eq 6.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from arbitration import checks


@dataclass(frozen=True)
class Attempt:
    """One attempt at a task: how many failures came before it in its trial,
    whether it succeeded, how long it took, and whether it did damage."""

    failures_before: int
    success: bool
    duration: float
    catastrophic: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "failures_before", checks.count(self.failures_before, "failures_before")
        )
        checks.flag(self.success, "success")
        checks.flag(self.catastrophic, "catastrophic")
        object.__setattr__(self, "duration", checks.duration(self.duration, "duration"))
        if self.success and self.catastrophic:
            raise ValueError("an attempt cannot be both a success and a catastrophic failure")

    @classmethod
    def from_outcome(cls, failures_before: int, outcome: str, duration: float) -> Attempt:
        """The attempt a recorded outcome names: `success`, `failure`, or
        `catastrophic` (a failure that did damage)."""
        if outcome == "success":
            return cls(failures_before, True, duration)
        if outcome == "failure":
            return cls(failures_before, False, duration)
        if outcome == "catastrophic":
            return cls(failures_before, False, duration, catastrophic=True)
        raise ValueError(f"outcome must be 'success', 'failure' or 'catastrophic', got {outcome!r}")


@dataclass(frozen=True)
class GroupStats:
    """Statistics of the attempts made after `i` failures (MODEL.md's p_i, s_i,
    f_i, k_i). `source` is the group whose data they are: `i` itself, or the
    group it borrows from (Eq 4)."""

    p: float
    s: float
    f: float
    k: float
    attempts: int
    source: int


@dataclass(frozen=True)
class Estimate:
    """E(t_r) with its planned hand-off point h*, and the expected number of
    catastrophic failures of that plan (C_h*(f), for Eq 1's repair cost).
    With no attempt left (f >= d + 2) the time is +inf and h* is None."""

    time: float
    handoff_at: int | None
    repair: float


@dataclass(frozen=True)
class _Tally:
    """The running sums of one failure count's attempts, from which its
    GroupStats follow; adding attempts in order gives the same floats as
    summing them afresh, so a model can grow without being rebuilt."""

    attempts: int = 0
    successes: int = 0
    catastrophic: int = 0
    success_time: float = 0.0
    other_time: float = 0.0

    def plus(self, attempt: Attempt) -> _Tally:
        if attempt.success:
            return _Tally(self.attempts + 1, self.successes + 1, self.catastrophic,
                          self.success_time + attempt.duration, self.other_time)  # fmt: skip
        return _Tally(self.attempts + 1, self.successes, self.catastrophic + attempt.catastrophic,
                      self.success_time, self.other_time + attempt.duration)  # fmt: skip

    def stats(self, source: int) -> GroupStats:
        n, wins = self.attempts, self.successes
        return GroupStats(
            p=wins / n,
            s=self.success_time / wins if wins else 0.0,
            f=self.other_time / (n - wins) if n > wins else 0.0,
            k=self.catastrophic / n,
            attempts=n,
            source=source,
        )


_EMPTY = _Tally()


class SystemModel:
    """Per-failure-count statistics of one (agent, skill), groups 0..d+1."""

    def __init__(self, groups: tuple[GroupStats, ...]):
        if len(groups) < 2:
            raise ValueError("a system model needs at least groups 0 and d+1")
        self.groups = groups
        self._tallies: dict[int, _Tally] = {}

    @property
    def d(self) -> int:
        """The largest failure count with recorded data."""
        return len(self.groups) - 2

    @classmethod
    def from_attempts(cls, attempts: Iterable[Attempt]) -> SystemModel:
        """Group recorded autonomous attempts by failures before them.

        A group without data borrows from the nearest lower group that has
        data (Eq 4 for group d+1). MODEL.md leaves open a missing group 0
        (possible only with hand-made data): it borrows from the nearest
        higher group.
        """
        return cls._from_tallies({}, attempts)

    def with_attempts(self, attempts: Iterable[Attempt]) -> SystemModel:
        """This model with more recorded attempts (as if they had been
        recorded after this model's): the same as building it from all of
        them, at the cost of the new ones only."""
        return self._from_tallies(self._tallies, attempts)

    @classmethod
    def _from_tallies(cls, tallies: dict[int, _Tally], attempts: Iterable[Attempt]) -> SystemModel:
        by_failures = dict(tallies)
        for n, attempt in enumerate(attempts):
            if not isinstance(attempt, Attempt):
                raise ValueError(f"attempts[{n}] must be an Attempt, got {attempt!r}")
            i = attempt.failures_before
            by_failures[i] = by_failures.get(i, _EMPTY).plus(attempt)
        if not by_failures:
            raise ValueError("no recorded attempts: the system model needs data")
        d = max(by_failures)
        groups = []
        for i in range(d + 2):
            source = i if i in by_failures else max((g for g in by_failures if g < i), default=None)
            if source is None:
                source = min(g for g in by_failures if g > i)
            groups.append(by_failures[source].stats(source))
        model = cls(tuple(groups))
        model._tallies = by_failures
        return model

    def plan_time(self, failures: int, human_time: float, handoff_at: int) -> float:
        """E_h(f) of Eq 2: the system attempts from `failures` on and hands
        off to the operator (expected time `human_time`) after `handoff_at`
        failures."""
        f = checks.count(failures, "failures")
        h = checks.count(handoff_at, "handoff_at")
        human = checks.non_negative(human_time, "human_time")
        if not f < h <= self.d + 2:
            raise ValueError(f"handoff_at must be in {f + 1}..{self.d + 2}, got {h}")
        return self._plan(f, h, human)

    def expected_time(
        self, failures: int, human_time: float, human_repair: float = 0.0
    ) -> Estimate:
        """E(t_r | F_r = failures), Eq 6: the best plan over h in f+1..d+2
        (ties to the smallest h), with that plan's repair exposure."""
        f = checks.count(failures, "failures")
        human = checks.non_negative(human_time, "human_time")
        human_repair = checks.non_negative(human_repair, "human_repair")
        if f >= self.d + 2:
            return Estimate(time=math.inf, handoff_at=None, repair=0.0)
        best_h = f + 1
        best_time = self._plan(f, best_h, human)
        for h in range(f + 2, self.d + 3):
            time = self._plan(f, h, human)
            if time < best_time:
                best_time, best_h = time, h
        repair = self._repair(f, best_h, human_repair)
        return Estimate(time=best_time, handoff_at=best_h, repair=repair)

    def _plan(self, f: int, h: int, human_time: float) -> float:
        # Eq 2 unrolled from the hand-off back to f. A certain success (p = 1)
        # ends the recursion, which also keeps 0 * inf out of the sum.
        value = human_time
        for i in range(h - 1, f - 1, -1):
            g = self.groups[i]
            value = g.s if g.p == 1.0 else g.p * g.s + (1.0 - g.p) * (g.f + value)
        return value

    def _repair(self, f: int, h: int, human_repair: float) -> float:
        # C_h(i) = k_i + (1 - p_i) * C_h(i+1), C_h(h) = C_H; the same shape
        # as Eq 2 with the catastrophic rate in place of the durations.
        value = human_repair
        for i in range(h - 1, f - 1, -1):
            g = self.groups[i]
            value = g.k + (1.0 - g.p) * value if g.p < 1.0 else g.k
        return value

"""The autonomous system's model (docs/model.md, Eq 2-6).

The system does not learn, so each recorded attempt is a sample from a static
distribution. Attempts are grouped by how many failures preceded them in their
trial; each group gives a success rate, mean durations and a catastrophic
rate, and the expected time of a plan "try, and hand off after h failures" is
the recursion of Eq 2. The best plan over h is Eq 6.

Beyond the paper, a model may be kept per task context (the task parameters
a mission names, e.g. a docking's `end`), borrowing from the skill's other
attempts where the context has few: `SystemModel.for_context`.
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


CONTEXT_PRIOR_ATTEMPTS = 10.0
"""n0 of `SystemModel.for_context`: how many attempts the skill-wide group
counts for in a context's group. Ten, because a rate estimated from n
attempts has a standard error of up to 0.5/sqrt(n), 0.16 at n = 10: the size
of the spread between contexts seen in the square (first-try docking
succeeds 0.40-0.66 by side and end). Below that a context's own rate tells
less than the skill's; well above it, the context speaks for itself."""


@dataclass(frozen=True)
class GroupStats:
    """Statistics of the attempts made after `i` failures (docs/model.md's p_i, s_i,
    f_i, k_i). `source` is the group whose data they are: `i` itself, or the
    group it borrows from (Eq 4). `attempts` is how many attempts they were
    computed from (a context's own, where it has some, for a model of a
    context)."""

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
    """Per-failure-count statistics of one (agent, skill), or of one task
    context of it, groups 0..d+1."""

    def __init__(self, groups: tuple[GroupStats, ...]):
        if len(groups) < 2:
            raise ValueError("a system model needs at least groups 0 and d+1")
        self.groups = groups
        # The sums a model built from attempts grows from; None otherwise.
        self._tallies: dict[int, _Tally] | None = None

    @property
    def d(self) -> int:
        """The largest failure count with recorded data."""
        return len(self.groups) - 2

    @classmethod
    def from_attempts(cls, attempts: Iterable[Attempt]) -> SystemModel:
        """Group recorded autonomous attempts by failures before them.

        A group without data borrows from the nearest lower group that has
        data (Eq 4 for group d+1). docs/model.md leaves open a missing group 0
        (possible only with hand-made data): it borrows from the nearest
        higher group.
        """
        return cls._from_tallies({}, attempts)

    def with_attempts(self, attempts: Iterable[Attempt]) -> SystemModel:
        """This model with more recorded attempts (as if they had been
        recorded after this model's): the same as building it from all of
        them, at the cost of the new ones only. Only a model built from
        attempts grows (a context's is built again from its grown parts)."""
        return self._from_tallies(self._own_tallies("with_attempts"), attempts)

    def _own_tallies(self, what: str) -> dict[int, _Tally]:
        if self._tallies is None:
            raise ValueError(
                f"{what} needs a model built from attempts (SystemModel.from_attempts)"
            )
        return self._tallies

    @classmethod
    def for_context(
        cls,
        context: SystemModel | None,
        skill: SystemModel,
        prior_attempts: float = CONTEXT_PRIOR_ATTEMPTS,
    ) -> SystemModel:
        """The model of a task context, borrowing from its skill: beyond
        the paper, which keeps one model per skill (docs/model.md).

        `context` is built from the attempts of the context's trials alone
        (None: it has none), `skill` from every attempt of the skill, the
        context's among them. Each group `i` of the skill's with data gets:

        - no context data: the skill's group, exactly;
        - n attempts of the context: the context's data plus `n0 =
          prior_attempts` virtual attempts that have the skill group's
          statistics (the skill's group as a prior worth n0 attempts):

              p = (wins + n0*p_skill) / (n + n0)
              k = (catastrophic + n0*k_skill) / (n + n0)
              s = (success time + n0*p_skill*s_skill) / (wins + n0*p_skill)
              f = (other time + n0*(1-p_skill)*f_skill) / (n - wins + n0*(1-p_skill))

          so each statistic is a weighted mean of the context's own and the
          skill's, weighted by precision (the count behind it): `p =
          w*p_context + (1-w)*p_skill` with `w = n/(n+n0)` (and `k` alike),
          `s` with `w = wins/(wins + n0*p_skill)`, `f` with the other
          attempts' count likewise (a mean of nothing is 0, as in Eq 2's
          groups).

        Groups the skill has no data for borrow as Eq 4 says, from the
        groups so made. So a context without attempts has the skill's model,
        and one with many attempts in every group tends to its own.
        """
        n0 = checks.non_negative(prior_attempts, "prior_attempts")
        if math.isinf(n0):
            raise ValueError("prior_attempts must be finite")
        wide = skill._own_tallies("for_context's skill model")
        if context is None:
            return skill
        own = context._own_tallies("for_context's context model")
        outside = sorted(set(own) - set(wide))
        if outside:
            raise ValueError(
                f"the context has attempts after {outside[0]} failures and the skill none: "
                "the skill's model must hold the context's attempts"
            )
        stats = {}
        for i, tally in wide.items():
            mine = own.get(i)
            stats[i] = tally.stats(i) if mine is None else _shrunk(mine, tally.stats(i), n0, i)
        return cls(_arranged(stats))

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
        _check_size(by_failures)
        model = cls(_arranged({i: tally.stats(i) for i, tally in by_failures.items()}))
        model._tallies = by_failures
        return model

    def time_lines(self, failures: int) -> tuple[tuple[float, float], ...]:
        """Eq 2's plans from `failures` as lines in the operator's time H:
        `E_h(f) = a_h + b_h * H` for h = f+1..d+2 (b_h the chance that all
        of the attempts before the hand-off fail), so that E(t_r | f) at any
        H is min over h of them: what a caller evaluating many H's (the
        lookahead's rollout) reads instead of Eq 6's loop."""
        f = checks.count(failures, "failures")
        lines, a, b = [], 0.0, 1.0
        for i in range(f, self.d + 2):
            g = self.groups[i]
            if g.p == 1.0:  # a certain success ends every later plan here
                a, b = a + b * g.s, 0.0
            else:
                a, b = a + b * (g.p * g.s + (1.0 - g.p) * g.f), b * (1.0 - g.p)
            lines.append((a, b))
        return tuple(lines)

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


MAX_FAILURES = 10_000
"""The most failures before an attempt that a model is built for. Recorded
data stays below a mission's attempt limit (1,000 at most); hand-made data
may leave gaps (a group borrows from its neighbour), so the bound is on the
count itself, not on how many attempts hold it."""


def _check_size(tallies: dict[int, _Tally]) -> None:
    """A model has groups 0..d+1 and Eq 6 weighs d+2 plans: refuse a
    failure count past MAX_FAILURES, so that a huge count from a damaged or
    hostile store (2^63-1) is refused, never a list and a loop of that size."""
    d = max(tallies)
    if d > MAX_FAILURES:
        raise ValueError(f"failures_before must be at most {MAX_FAILURES:,}, got {d}")


def _arranged(stats: dict[int, GroupStats]) -> tuple[GroupStats, ...]:
    """Groups 0..d+1 from the groups with data: a group without data borrows
    from the nearest lower group that has data (Eq 4 for group d+1).
    docs/model.md leaves open a missing group 0 (possible only with hand-made
    data): it borrows from the nearest higher group."""
    d = max(stats)
    groups = []
    for i in range(d + 2):
        source = i if i in stats else max((g for g in stats if g < i), default=None)
        if source is None:
            source = min(g for g in stats if g > i)
        groups.append(stats[source])
    return tuple(groups)


def _shrunk(own: _Tally, skill: GroupStats, n0: float, source: int) -> GroupStats:
    """A context's group `source`: its own attempts plus n0 virtual ones
    with the skill group's statistics (`SystemModel.for_context`)."""
    n, wins = own.attempts, own.successes
    virtual_wins = n0 * skill.p
    virtual_others = n0 * (1.0 - skill.p)
    wins_weight = wins + virtual_wins
    others_weight = (n - wins) + virtual_others
    return GroupStats(
        p=(wins + virtual_wins) / (n + n0),
        s=(own.success_time + virtual_wins * skill.s) / wins_weight if wins_weight else 0.0,
        f=(own.other_time + virtual_others * skill.f) / others_weight if others_weight else 0.0,
        k=(own.catastrophic + n0 * skill.k) / (n + n0),
        attempts=n,
        source=source,
    )

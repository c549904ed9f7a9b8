"""The operator's model (docs/model.md, Eq 7-9).

The implemented model (Section 4.2.2) predicts the next trial time from the
learning curve alone: E(t_h) = N(j). The full model adds the take-back
constant c (the system takes control back once the operator has taken longer
than c*N), the operator's rate of completing a trial after i failed trials of
the task, and the operator's catastrophic rate.

An operator's trial falls in one of Eq 9's three branches: it ran over c*N
(the P_to branch, whether or not the system took it back), or else it was
completed (S) or not (a failed trial: a dropped beam, or the attempt limit).
Misses the operator recovers from inside a trial are not failures here: the
trial's time already holds them (counting them again would be a double count).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

from arbitration import checks
from arbitration.learning import Prediction, continue_curve, predict_checked
from arbitration.system import Attempt

TaskKey = tuple[str, str]  # (run_id, node): which task a trial was of


def task_key(run_id: str, node: str | None) -> TaskKey | None:
    """Which task a recorded trial was of; None when the record does not
    say (then it is a task of its own)."""
    return (run_id, node) if node is not None else None


@dataclass(frozen=True)
class HumanTrial:
    """One of an operator's trials of a skill: how long they worked on it,
    the prediction N made before it (None if there was none), whether they
    completed it (False: it was taken back, or failed), the task it was of
    (None: unknown, a task of its own) and its catastrophic failures."""

    time: float
    prediction: float | None = None
    completed: bool = True
    task: TaskKey | None = None
    repairs: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "time", checks.duration(self.time, "trial time"))
        if self.prediction is not None:
            object.__setattr__(self, "prediction", checks.duration(self.prediction, "prediction"))
        checks.flag(self.completed, "completed")
        if self.task is not None:
            if not (isinstance(self.task, tuple) and len(self.task) == 2):
                raise ValueError(f"task must be a (run_id, node) pair, got {self.task!r}")
            checks.name(self.task[0], "task run_id")
            checks.name(self.task[1], "task node")
        object.__setattr__(self, "repairs", checks.count(self.repairs, "repairs"))

    def over(self, take_back: float) -> bool:
        """Did it run over c*N (Eq 8's t_h > c*N)? Never with c infinite or
        no prediction."""
        return self.prediction is not None and self.time > take_back * self.prediction


@dataclass(frozen=True)
class HumanHistory:
    """Everything recorded of one operator on one (agent, skill), oldest
    first: their trials and their individual attempts (failures_before is
    F_h, the operator's own failures in that trial; kept for inspection, the
    models read the trials)."""

    trials: tuple[HumanTrial, ...] = ()
    attempts: tuple[Attempt, ...] = field(default=())

    def __post_init__(self) -> None:
        object.__setattr__(self, "trials", _typed(self.trials, HumanTrial, "trials"))
        object.__setattr__(self, "attempts", _typed(self.attempts, Attempt, "attempts"))

    @classmethod
    def from_times(cls, times: Sequence[float]) -> HumanHistory:
        """A history of completed trials with no recorded failures."""
        return cls(trials=tuple(HumanTrial(t) for t in checks.durations(times, "times")))

    @cached_property
    def times(self) -> tuple[float, ...]:
        """Completed trial times x_1..x_j, the learning curve's data."""
        return tuple(t.time for t in self.trials if t.completed)

    @property
    def j(self) -> int:
        """R_h: trials of this skill the operator has completed."""
        return len(self.times)

    @cached_property
    def fastest(self) -> float | None:
        """The shortest completed trial time (the predictor's floor is half
        of it); None before the first."""
        return min(self.times) if self.times else None

    @cached_property
    def _rates_by_c(self) -> dict[float, tuple[tuple[float, float], ...]]:
        return {}

    def rates(self, take_back: float = math.inf) -> tuple[tuple[float, float], ...]:
        """(P(S_h | F_h = i), catastrophic rate) for i = 0.. (`trial_rates`),
        derived once per c: a history is a value."""
        cache = self._rates_by_c
        if take_back not in cache:
            cache[take_back] = trial_rates(self.trials, take_back)
        return cache[take_back]

    def prediction(self, prior: float | None = None) -> Prediction:
        """N(j) of the next trial (Eq 7). The times were checked when the
        trials were made, so this costs O(1) on a long history."""
        if prior is not None:
            prior = checks.duration(prior, "prior")
        return predict_checked(self.times, prior, self.fastest)

    def appended(
        self, trials: Sequence[HumanTrial], attempts: Sequence[Attempt] = ()
    ) -> HumanHistory:
        """This history with more trials (and their attempts) at the end;
        only the new ones are checked, so appending costs what it adds."""
        new = HumanHistory(tuple(trials), tuple(attempts))  # checks the new items
        longer = HumanHistory.__new__(HumanHistory)
        object.__setattr__(longer, "trials", self.trials + new.trials)
        object.__setattr__(longer, "attempts", self.attempts + new.attempts)
        return longer


def _typed(items: Iterable[object], kind: type, what: str) -> tuple:
    items = tuple(items)
    for n, item in enumerate(items):
        if not isinstance(item, kind):
            raise ValueError(f"{what}[{n}] must be a {kind.__name__}, got {item!r}")
    return items


@dataclass(frozen=True)
class HumanEstimate:
    """E(t_h | F_h, R_h = j, F_r = k) of Eq 9 and the matching repair
    exposure C_H (expected catastrophic failures)."""

    time: float
    repair: float


def trial_rates(
    trials: Iterable[HumanTrial], take_back: float = math.inf
) -> tuple[tuple[float, float], ...]:
    """(P(S_h | F_h = i), catastrophic rate) for i = 0..d+1 (docs/model.md, Eq 9).

    `i` is the number of failed trials of the same task before a trial (a
    task is a (run_id, node); a trial of unknown task is a task of its own).
    Trials over c*N are the P_to branch and are left out: they neither count
    here nor make the next trial's `i`. Of the others, P(S_h | i) is the share
    completed and the catastrophic rate the mean number of catastrophic
    failures per trial. A group without data borrows the nearest lower group
    that has data, group d+1 borrows group d (as for the system). No recorded
    failed trial means certain success: one group, P(S_h) = 1.
    """
    c = checks.positive_or_inf(take_back, "take-back constant c")
    failed_before: dict[TaskKey, int] = {}
    judged: dict[int, int] = {}
    completed: dict[int, int] = {}
    repairs: dict[int, int] = {}
    for trial in trials:
        if trial.over(c):
            continue
        i = failed_before.get(trial.task, 0) if trial.task is not None else 0
        judged[i] = judged.get(i, 0) + 1
        repairs[i] = repairs.get(i, 0) + trial.repairs
        if trial.completed:
            completed[i] = completed.get(i, 0) + 1
        elif trial.task is not None:
            failed_before[trial.task] = i + 1
    if not judged:
        return ((1.0, 0.0),)
    if all(completed.get(i, 0) == n for i, n in judged.items()):
        return ((1.0, repairs[0] / judged[0]),)
    d = max(judged)
    groups = []
    for i in range(d + 2):
        source = max(g for g in judged if g <= i)
        n = judged[source]
        groups.append((completed.get(source, 0) / n, repairs[source] / n))
    return tuple(groups)


def take_back_probability(history: HumanHistory, take_back: float) -> float:
    """P_to = P(t_h > c*N): the smoothed share of past trials (with a
    prediction) that ran over c times it; exactly 0 when c is infinite. A
    trial the system took back ran over by construction; a failed trial
    (not completed, within c*N) did not."""
    c = checks.positive_or_inf(take_back, "take-back constant c")
    if math.isinf(c):
        return 0.0
    judged = exceeded = 0
    for t in history.trials:
        if t.prediction is None:
            continue
        judged += 1
        if t.over(c):
            exceeded += 1
    return (exceeded + 1) / (judged + 2)


class HumanModel:
    """One operator on one skill: the implemented predictor N(j) and the
    full model of Eq 8-9.

    The full recursion needs N(j+1), N(j+2), ... before those trials happen;
    we continue the learning curve by appending each prediction as if it had
    been observed (for the logarithmic branch that is exactly the fitted
    curve's next value, since a point on the fit leaves the fit unchanged).
    Below depth d_h + 2 the recursion is explicit; at that depth the closed
    form of the same statistics repeating ends it.
    """

    def __init__(
        self, history: HumanHistory, prior: float | None = None, take_back: float = math.inf
    ):
        if not isinstance(history, HumanHistory):
            raise ValueError(f"history must be a HumanHistory, got {history!r}")
        self.history = history
        self.take_back = checks.positive_or_inf(take_back, "take-back constant c")
        self.prediction: Prediction = history.prediction(prior)
        self.p_take_back = take_back_probability(history, self.take_back)
        self._curve_cache: list[float] = []

    @cached_property
    def _rates(self) -> tuple[tuple[float, float], ...]:
        # Per-failed-trial completion and catastrophic rates (`trial_rates`),
        # read only by the full model.
        return self.history.rates(self.take_back)

    @property
    def depth(self) -> int:
        """Where the recursion is closed: d_h + 2 (groups 0..d_h+1 exist);
        1 with no recorded failed trial, where every level is the same."""
        return len(self._rates)

    def success_rate(self, failures: int) -> float:
        """P(S_h | F_h = failures): the rate of completing a trial after
        `failures` failed trials of the task."""
        return self._rate(checks.count(failures, "failures"))[0]

    def _rate(self, i: int) -> tuple[float, float]:
        return self._rates[min(i, len(self._rates) - 1)]

    def _curve(self, steps: int) -> list[float]:
        # N(j), N(j+1), ...: memoised, since one decision asks several times.
        if len(self._curve_cache) < steps:
            self._curve_cache = continue_curve(self.history.times, steps, self.prediction.value)
        return self._curve_cache[:steps]

    def implemented_time(self) -> float | None:
        """E(t_h) of the implemented model (Section 4.2.2): N(j)."""
        return self.prediction.value

    def expected_time(
        self, failures: int = 0, system_take_back: float = 0.0, system_repair: float = 0.0
    ) -> HumanEstimate:
        """Eq 9 from F_h = `failures`. `system_take_back` is E_r(k), the
        system's expected time if it takes control back (0 inside the system
        model, Eq 5); `system_repair` its repair exposure."""
        f = checks.count(failures, "failures")
        e_r = checks.non_negative(system_take_back, "system_take_back")
        c_r = checks.non_negative(system_repair, "system_repair")
        if self.prediction.value is None:
            raise ValueError("no prediction for this operator: no trials and no prior")
        p_to, c = self.p_take_back, self.take_back
        stop = max(self.depth, f)
        predictions = self._curve(stop - f + 1)

        def over_time(n: float) -> tuple[float, float]:
            # The P_to branch: c*N spent, then the system's remainder.
            if p_to == 0.0:
                return 0.0, 0.0
            return p_to * (c * n + e_r), p_to * c_r

        p, k = self._rate(stop)
        n = predictions[-1]
        keep = (1.0 - p_to) * (1.0 - p)  # M(notS, i): a failed trial, still the operator's
        t_over, c_over = over_time(n)
        if keep >= 1.0:
            time, repair = math.inf, math.inf if k > 0 else 0.0
        else:
            time = ((1.0 - p_to) * n + t_over) / (1.0 - keep)
            repair = (k + c_over) / (1.0 - keep)
        for i in range(stop - 1, f - 1, -1):
            p, k = self._rate(i)
            n = predictions[i - f]
            keep = (1.0 - p_to) * (1.0 - p)
            t_over, c_over = over_time(n)
            time = (1.0 - p_to) * n + (keep * time if keep > 0 else 0.0) + t_over
            repair = k + (keep * repair if keep > 0 else 0.0) + c_over
        return HumanEstimate(time=time, repair=repair)

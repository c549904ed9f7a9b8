"""Beyond the paper: the `lookahead` policy (docs/lookahead.md, term by term).

The paper's rule compares this trial only, and judges an operator with no
trial of a skill by one prior for everyone. `lookahead` adds five parts,
each of which a policy setting switches off (`lookahead:no-practice`, ...):

- `transfer`: a per-operator model of trial times, ln x = level_s + u_o +
  beta*ln k + e, whose operator factor u_o is learned from how the operator
  started on every skill they have done and whose skill levels come from
  the other operators in the store (the mission's `operator_prior`, less
  sure than data, only when there are none);
- `practice`: every task still ahead, this mission's and the scheduled
  missions', rolled out under "operator now" and "system now", each
  followed by the best of three plans (the myopic rule, training the
  operator at the skill, sparing them it), the operator's curve continued
  by the trials each branch gives them and each agent's hand-offs by its
  choices;
- `information`: the expected improvement that one more observed trial of
  this skill buys, beyond what the team finds out anyway: of the decisions
  on the other skills' tasks ahead one by one, and of this skill's read
  together, as the best plan for the speed the trial shows (an
  expectation over the rollout);
- `handoff`: the switch-in and re-engage times (as `principled` counts
  them) and the expected wait for a shared operator busy elsewhere;
- `fatigue`: a factor 1 + alpha*W on the operator's times, W their recent
  work (exponentially discounted), alpha fitted from the residuals of their
  trials in this run (0 until the data say otherwise).

Everything here is plain math on plain data: the tree's part (the tasks
ahead, the operator's recent work, the queue) reaches it as an `Outlook`.
"""

from __future__ import annotations

import bisect
import functools
import math
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Generic, Literal, NamedTuple, TypeVar

from arbitration import checks, exact
from arbitration.cost import Decision, ask_operator
from arbitration.human import HumanHistory
from arbitration.performer import Performer
from arbitration.system import SystemModel

SYSTEM, OPERATOR = Performer.SYSTEM, Performer.OPERATOR

PARTS = ("transfer", "practice", "information", "handoff", "fatigue", "takeback")

# Priors of the trial-time model; each is overruled by the store's data as
# it grows (docs/lookahead.md says how much data each needs).
SLOPE_PRIOR = -0.3  # beta: a power law of practice, t ~ k**-0.3
SLOPE_PRIOR_WEIGHT = 2.0  # worth sum((ln k - mean)^2) of this much data
NOISE_SD_PRIOR = 0.25  # sigma: trial-to-trial sd of ln x
NOISE_PRIOR_DF = 4.0  # worth this many residual degrees of freedom
OPERATOR_SD_PRIOR = 0.5  # tau: sd of operator factors u_o across operators
OPERATOR_PRIOR_COUNT = 2.0  # worth this many operators
SKILL_SD = 0.2  # omega: an operator's skill-specific deviation from u_o
# A mission's operator_prior is one hand-set number per skill: how far off it
# is, skill by skill, adds to omega wherever no other operator's data
# replaces it (a guess is good to about a third).
PRIOR_SD = 0.3
FIRST_TRIALS = 10  # the trials of a skill that say how fast an operator starts
FATIGUE_TIME = 300.0  # tau_f (s): the time constant of recent work W
FATIGUE_MIN_TRIALS = 8  # trials in this run before alpha is fitted (4 parameters)
FATIGUE_T = 2.0  # the slope's t statistic that says "fatigue"
FATIGUE_SLOPE_SD = 0.5  # prior sd of ln(1 + alpha): most operators barely tire


def agent_of(skill: str) -> str:
    """The agent of a skill key `agent.action`."""
    return skill.partition(".")[0]


_V = TypeVar("_V")


class _Memo(Generic[_V]):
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
        _MEMOS.append(self)

    def get(self, key: object, make: Callable[[], _V], held: tuple[object, ...] = ()) -> _V:
        hit = self._items.get(key)
        if (
            hit is not None
            and len(hit[0]) == len(held)
            and all(a is b for a, b in zip(hit[0], held, strict=True))
        ):
            return hit[1]
        value = make()
        if len(self._items) >= self._size:
            self._items.clear()
        self._items[key] = (held, value)
        return value

    def of(self, obj: object, make: Callable[[], _V]) -> _V:
        """What is made of this very object."""
        return self.get(id(obj), make, (obj,))

    def clear(self) -> None:
        self._items.clear()


_MEMOS: list[_Memo] = []  # every memo, for a test to empty them all


@dataclass(frozen=True)
class TaskAhead:
    """A task still ahead in the tree: its skill, the system model of its
    context (None: no autonomous data) and, for a pre-scripted task, the
    performer its mode fixes (None: an arbitrated task). Its agent is the
    skill's (`agent.action`)."""

    skill: str
    system: SystemModel | None
    mode: Performer | None = None

    @property
    def agent(self) -> str:
        return agent_of(self.skill)

    @property
    def arbitrated(self) -> bool:
        return self.mode is None


@dataclass(frozen=True)
class WorkSpan:
    """One of the operator's trials in this run: its skill, start (sim s),
    time worked, and the duration of its successful attempt (None: it was
    not completed)."""

    skill: str
    start: float
    duration: float
    success_time: float | None = None

    @property
    def completed(self) -> bool:
        return self.success_time is not None


@dataclass(frozen=True)
class Outlook:
    """What the lookahead reads beyond the paper's inputs, all plain data
    the tree and the store hand over: the decision's skill, the tasks still
    ahead (in tree order, pre-scripted ones with their mode), the
    operator's histories of every skill and the other operators' (per
    skill), the mission's operator priors, the sim time, the operator's
    trials in this run, the expected wait for the operator if another task
    has them, who made each agent's last attempt (an agent missing: the
    system, as the robot starts autonomous), and the missions the operator
    is scheduled for after this one (`missions_ahead`, each the tasks of
    `later`: the whole mission, in tree order)."""

    skill: str
    ahead: tuple[TaskAhead, ...] = ()
    histories: Mapping[str, HumanHistory] = field(default_factory=dict)
    others: Mapping[str, tuple[HumanHistory, ...]] = field(default_factory=dict)
    priors: Mapping[str, float] = field(default_factory=dict)
    now: float = 0.0
    work: tuple[WorkSpan, ...] = ()
    wait: float = 0.0
    lasts: Mapping[str, Performer] = field(default_factory=dict)
    later: tuple[TaskAhead, ...] = ()
    missions_ahead: int = 0

    def __post_init__(self) -> None:
        checks.name(self.skill, "skill")
        object.__setattr__(self, "now", checks.non_negative(self.now, "now"))
        object.__setattr__(self, "wait", checks.non_negative(self.wait, "wait"))
        ahead = checks.count(self.missions_ahead, "missions_ahead")
        object.__setattr__(self, "missions_ahead", ahead)
        # tuples (a tuple is kept as it is): the decision keeps what it
        # derives from them on the tuples themselves
        for name in ("ahead", "work", "later"):
            object.__setattr__(self, name, tuple(getattr(self, name)))


# -- the trial-time model ---------------------------------------------------

RETRY_PRIOR = (0.2, 1.8)  # failed / successful attempts a skill starts with


@dataclass(frozen=True)
class SkillRecord:
    """What the model reads of one operator on one skill: the duration of
    the successful attempt of each completed trial (the operator's speed;
    failed attempts, often the world's doing, are counted apart), the
    counts of failed and successful attempts and the trials they were made
    in (None: one per successful attempt)."""

    times: tuple[float, ...]
    failed: int = 0
    succeeded: int = 0
    trials: int | None = None

    @classmethod
    def of(cls, history: HumanHistory) -> SkillRecord:
        """From a history: the last attempt of each completed trial, where
        the attempts are known; a trial whose attempts are not (the live
        trials of the task at hand) gives its whole time."""
        successes = [a.duration for a in history.attempts if a.success]
        failed = sum(1 for a in history.attempts if not a.success)
        times = history.times
        trials = max(len(history.trials), 1)
        if len(successes) >= len(times):
            return cls(tuple(successes[: len(times)]), failed, len(times), trials)
        # a trial without its attempts counts as one successful attempt
        return cls(tuple(successes) + times[len(successes) :], failed, len(times), trials)

    def evidence(self) -> tuple[float, float]:
        """(failed, successful) attempts as evidence of the retry rate. The
        attempts of one trial share its context (the layout: an occluder
        fails every view near it), so they are not independent draws: each
        trial counts as one observation, the counts scaled by trials per
        attempt (their ratio, what the rate is, unchanged)."""
        attempts = self.failed + self.succeeded
        trials = self.succeeded if self.trials is None else self.trials
        if attempts <= trials:
            return float(self.failed), float(self.succeeded)
        scale = trials / attempts
        return self.failed * scale, self.succeeded * scale

    def attempts_per_trial(self) -> float:
        """Expected attempts of a trial, 1 / P(success), the evidence
        shrunk toward RETRY_PRIOR."""
        a, b = RETRY_PRIOR
        failed, succeeded = self.evidence()
        return (failed + a + succeeded + b) / (succeeded + b)

    def retry_uncertainty(self) -> tuple[float, float]:
        """The variance of ln(attempts per trial) now and after one more
        trial (the failure chance q ~ Beta(failed + a, succeeded + b) on the
        evidence, by the delta method: var q / (1 - q)^2; the trial, one
        more observation, adds q failed and 1 - q successful). A trial whose
        attempts failed, often the world's doing, says little, and the
        information value knows it."""
        a, b = RETRY_PRIOR
        failed, succeeded = self.evidence()
        fails, wins = failed + a, succeeded + b
        q = fails / (fails + wins)
        return _log_attempts_var(fails, wins), _log_attempts_var(fails + q, wins + 1.0 - q)


@dataclass(frozen=True)
class TimePrediction:
    """The model's expected time of trial `k` of a skill, and its
    uncertainty: `level_var` the variance of the operator's level on the
    skill (what more trials teach), `noise_var` the trial noise (what they
    do not)."""

    time: float
    level_var: float
    noise_var: float
    source: str  # "transfer" (no own trial), "own+transfer", "own", "prior"

    @property
    def sd(self) -> float:
        """The predictive sd of the trial time, in seconds (log-normal)."""
        return self.time * math.sqrt(math.expm1(self.level_var + self.noise_var))


class TrialTimeModel:
    """ln x_{o,s,k} = m_s + u_o + d_{o,s} + beta*ln k + e, fitted on the
    store: beta pooled over every (operator, skill) sequence, m_s the mean
    level of the other operators on s (the mission's prior when there are
    none), u_o ~ N(0, tau^2) the operator's factor learned from the skills
    they have done, d_{o,s} ~ N(0, omega^2) and e ~ N(-sigma^2/2, sigma^2)
    (trial noise of mean 1)."""

    def __init__(
        self,
        own: Mapping[str, Sequence[float]],
        others: Mapping[str, Sequence[Sequence[float]]] | Others,
        priors: Mapping[str, float],
        transfer: bool = True,
        retries: Mapping[str, float] | None = None,
        retry_uncertainty: Mapping[str, tuple[float, float]] | None = None,
    ):
        self.retries = dict(retries or {})
        self.retry_uncertainty = dict(retry_uncertainty or {})
        crowd = others if isinstance(others, Others) else Others.of(others)
        self.slope, self.noise_var = _pooled_slope(
            [ts for ts in own.values() if ts], crowd.slope_sums
        )
        beta, var = self.slope, self.noise_var
        # level of a sequence: its mean of ln x - beta*ln k (k = 1..n)
        self.own_levels = {s: (_level(ts, beta), len(ts)) for s, ts in own.items() if ts}
        # An operator's start on each skill, which is what the population
        # levels (and the mission's prior) describe and what transfers: a
        # power law fits the first trials of practice, and the plateau of a
        # long series would bias a level fitted on all of it upward.
        self.start_levels = {
            s: (_level(ts, beta, FIRST_TRIALS), min(len(ts), FIRST_TRIALS))
            for s, ts in own.items()
            if ts
        }
        self.population = crowd.levels(beta)
        self.operator_var = crowd.operator_var(beta)
        retry = sum(RETRY_PRIOR) / RETRY_PRIOR[1]
        self.skill_var = {skill: SKILL_SD**2 for skill in self.population}
        for skill, prior in priors.items():
            if skill not in self.population:
                # The prior is the expected first-trial time of an operator
                # nothing is known of: its level is the one whose log-normal
                # mean, over operators and trials, with the prior's retries,
                # is the prior.
                self.skill_var[skill] = SKILL_SD**2 + PRIOR_SD**2
                spread = var + self.operator_var + self.skill_var[skill]
                self.population[skill] = math.log(prior / retry) - spread / 2.0
        self.transfer = transfer
        self.factor, self.factor_var = self._operator_factor()
        # what the decisions ask of a model, kept: it does not change once made
        self._predictions: dict[tuple[str, int], TimePrediction | None] = {}
        self._learned: dict[tuple[str, str], float] = {}

    def _weight(self, skill: str, n: int) -> float:
        return 1.0 / (self.skill_var[skill] + self.noise_var / n)

    def _operator_factor(self, extra: str | None = None) -> tuple[float, float]:
        """u_o's posterior (mean, variance); `extra` adds one more trial of
        that skill (for the information value)."""
        if not self.transfer:
            return 0.0, self.operator_var
        precision, total = 1.0 / self.operator_var, 0.0
        for skill, (level, n) in self.start_levels.items():
            if skill not in self.population:
                continue
            w = self._weight(skill, min(n + (1 if skill == extra else 0), FIRST_TRIALS))
            precision += w
            total += w * (level - self.population[skill])
        if extra is not None and extra not in self.own_levels and extra in self.population:
            precision += self._weight(extra, 1)  # the mean does not move in expectation
        return total / precision, 1.0 / precision

    def _level(
        self, skill: str, factor: tuple[float, float], extra: int = 0
    ) -> tuple[float, float]:
        """(mean, variance) of the operator's level on `skill` given u_o's
        posterior `factor`, with `extra` more trials of it counted."""
        u, v_u = factor
        own = self.own_levels.get(skill)
        if skill in self.population:
            mean, var = self.population[skill] + u, v_u + self.skill_var[skill]
            if own is None and extra == 0:
                return mean, var
            level, n = own if own is not None else (mean, 0)
            precision = 1.0 / var + (n + extra) / self.noise_var
            return (mean / var + level * n / self.noise_var) / precision, 1.0 / precision
        if own is None:
            return math.nan, math.inf
        level, n = own
        return level, self.noise_var / (n + extra)

    def predict(self, skill: str, k: int) -> TimePrediction | None:
        """Trial `k` (1-based) of `skill`; None with no level to start from."""
        key = (skill, k)
        if key not in self._predictions:
            self._predictions[key] = self._predict(skill, k)
        return self._predictions[key]

    def _predict(self, skill: str, k: int) -> TimePrediction | None:
        mean, var = self._level(skill, (self.factor, self.factor_var))
        if math.isinf(var):
            return None
        own = skill in self.own_levels
        if skill not in self.population:
            source = "own"
        elif own:
            source = "own+transfer"
        else:
            source = "transfer" if self.transfer else "prior"
        median = mean + self.slope * math.log(k)
        attempts = self.retries.get(skill, sum(RETRY_PRIOR) / RETRY_PRIOR[1])
        time = attempts * math.exp(median + (var + self.noise_var) / 2.0)
        return TimePrediction(time, var + self._retry_var(skill)[0], self.noise_var, source)

    def _retry_var(self, skill: str) -> tuple[float, float]:
        """Var of ln(attempts per trial) of `skill`, now and after one more trial."""
        return self.retry_uncertainty.get(skill) or _NO_RETRY_DATA

    def learned_var(self, skill: str, about: str) -> float:
        """How much one more observed trial of `about` lowers the variance
        of the operator's log time on `skill` (the preposterior variance):
        of their level, and, of `about` itself, of its attempts per trial."""
        key = (skill, about)
        if key not in self._learned:
            self._learned[key] = self._learned_var(skill, about)
        return self._learned[key]

    def _learned_var(self, skill: str, about: str) -> float:
        now = self._level(skill, (self.factor, self.factor_var))[1]
        if math.isinf(now):
            return 0.0
        after_factor = self._operator_factor(extra=about)
        extra = 1 if skill == about else 0
        after = self._level(skill, after_factor, extra)[1]
        learned = max(0.0, now - after)
        if skill == about:
            retry_now, retry_after = self._retry_var(skill)
            learned += max(0.0, retry_now - retry_after)
        return learned


def _log_attempts_var(fails: float, wins: float) -> float:
    n = fails + wins
    q = fails / n
    return fails * wins / (n * n * (n + 1.0)) / (1.0 - q) ** 2


_NO_RETRY_DATA = SkillRecord(()).retry_uncertainty()


_LOG_K: list[float] = [math.log(k) for k in range(1, 65)]  # ln k, k = 1.., grown as needed


def _log_k(n: int) -> list[float]:
    """ln k for k = 1..n (at least; a table shared by every sequence)."""
    while len(_LOG_K) < n:
        _LOG_K.append(math.log(len(_LOG_K) + 1))
    return _LOG_K


@functools.lru_cache(maxsize=1024)
def _logs(times: tuple[float, ...]) -> tuple[float, ...]:
    """ln x of each time (cached on the exact times: the store's sequences
    change only when a trial is recorded, and every decision reads them)."""
    return tuple(math.log(t) for t in times)


def _level(times: Sequence[float], beta: float, first: int | None = None) -> float:
    """mean(ln x_k - beta*ln k) over the sequence, or its `first` trials."""
    logs = _logs(tuple(times))[:first]
    lk = _log_k(len(logs))
    return math.fsum(y - beta * a for y, a in zip(logs, lk, strict=False)) / len(logs)


@functools.lru_cache(maxsize=1024)
def _sequence_stats(times: tuple[float, ...]) -> tuple[int, float, float, float]:
    """A sequence's n and centred sums of squares and products of ln k and
    ln x (its part of the pooled slope; cached on the exact times)."""
    n = len(times)
    lk = _log_k(n)[:n]
    y = _logs(times)
    mk, my = math.fsum(lk) / n, math.fsum(y) / n
    gxx = math.fsum((a - mk) ** 2 for a in lk)
    gxy = math.fsum((a - mk) * (b - my) for a, b in zip(lk, y, strict=True))
    gyy = math.fsum((b - my) ** 2 for b in y)
    return n, gxx, gxy, gyy


def _pooled_slope(
    groups: Sequence[Sequence[float]], more: tuple[float, float, float, int] = (0.0, 0.0, 0.0, 0)
) -> tuple[float, float]:
    """beta (the within-sequence slope of ln x on ln k, pooled and shrunk
    toward SLOPE_PRIOR) and sigma^2 (the residual variance, shrunk toward
    NOISE_SD_PRIOR^2), over `groups` and the summed sequences `more`
    (sum gxx, sum gxy, sum gyy, sum n - 1: the other operators', `Others`)."""
    sxx = sxy = 0.0
    stats = []
    for ts in groups:
        if len(ts) < 2:
            continue
        n, gxx, gxy, gyy = _sequence_stats(tuple(ts))
        sxx, sxy = sxx + gxx, sxy + gxy
        stats.append((n, gxx, gxy, gyy))
    more_xx, more_xy, more_yy, more_df = more
    if more_df:
        sxx, sxy = sxx + more_xx, sxy + more_xy
        stats.append((more_df + 1, more_xx, more_xy, more_yy))
    beta = (sxy + SLOPE_PRIOR * SLOPE_PRIOR_WEIGHT) / (sxx + SLOPE_PRIOR_WEIGHT)
    beta = min(0.0, max(-1.0, beta))
    sse = math.fsum(gyy - 2 * beta * gxy + beta * beta * gxx for _, gxx, gxy, gyy in stats)
    df = sum(n - 1 for n, *_ in stats)
    var = (max(sse, 0.0) + NOISE_SD_PRIOR**2 * NOISE_PRIOR_DF) / (df + NOISE_PRIOR_DF)
    return beta, var


_Starts = tuple[int, float, float, float, float, float]  # n, sum a, b, aa, ab, bb


@dataclass(frozen=True)
class Others:
    """What the model reads of the other operators, summed so that a model
    costs the same however many there are (and one operator can be left
    out by subtracting theirs, as the study on real people does): per
    skill, the sums over their sequences of a start level's two parts,
    `level = a - beta*b` (a the mean ln x of the first FIRST_TRIALS trials,
    b that of ln k: linear in beta), their squares and product; and the
    sums of every sequence's part of the pooled slope."""

    starts: Mapping[str, _Starts] = field(default_factory=dict)
    slope_sums: tuple[float, float, float, int] = (0.0, 0.0, 0.0, 0)

    @classmethod
    def of(cls, others: Mapping[str, Sequence[Sequence[float]]]) -> Others:
        return cls().plus(others, 1)

    def plus(self, sequences: Mapping[str, Sequence[Sequence[float]]], sign: int) -> Others:
        """These sums with `sequences` added (sign 1) or taken out (-1)."""
        starts = dict(self.starts)
        xx, xy, yy, df = self.slope_sums
        for skill, seqs in sequences.items():
            n, sa, sb, saa, sab, sbb = starts.get(skill, (0, 0.0, 0.0, 0.0, 0.0, 0.0))
            for ts in seqs:
                if not ts:
                    continue
                a, b = _start_parts(tuple(ts))
                n += sign
                sa, sb = sa + sign * a, sb + sign * b
                saa, sab, sbb = saa + sign * a * a, sab + sign * a * b, sbb + sign * b * b
                if len(ts) >= 2:
                    m, gxx, gxy, gyy = _sequence_stats(tuple(ts))
                    xx, xy, yy, df = (
                        xx + sign * gxx, xy + sign * gxy, yy + sign * gyy, df + sign * (m - 1)
                    )  # fmt: skip
            if n:
                starts[skill] = (n, sa, sb, saa, sab, sbb)
            else:
                starts.pop(skill, None)
        return Others(starts, (xx, xy, yy, df))

    def levels(self, beta: float) -> dict[str, float]:
        """m_s: each skill's mean start level of the others, at slope beta."""
        return {skill: (sa - beta * sb) / n for skill, (n, sa, sb, *_) in self.starts.items()}

    def operator_var(self, beta: float) -> float:
        """tau^2: the spread of the other operators' start levels around
        the skills' means, shrunk toward OPERATOR_SD_PRIOR^2 (worth
        OPERATOR_PRIOR_COUNT operators); the prior alone with fewer than
        two others."""
        squares, count = 0.0, 0
        for n, sa, sb, saa, sab, sbb in self.starts.values():
            if n < 2:
                continue
            # sum (level - mean)^2 = sum level^2 - n mean^2, level = a - beta*b
            total = sa - beta * sb
            squares += max(0.0, saa - 2 * beta * sab + beta * beta * sbb - total * total / n)
            count += n - 1
        prior = OPERATOR_SD_PRIOR**2 * OPERATOR_PRIOR_COUNT
        return (squares + prior) / (count + OPERATOR_PRIOR_COUNT)


@functools.lru_cache(maxsize=4096)
def _start_parts(times: tuple[float, ...]) -> tuple[float, float]:
    """A sequence's start level's parts: its first trials' mean ln x and mean ln k."""
    logs = _logs(times)[:FIRST_TRIALS]
    n = len(logs)
    return math.fsum(logs) / n, math.fsum(_log_k(n)[:n]) / n


# -- fatigue ------------------------------------------------------------------


def recent_work(work: Sequence[WorkSpan], at: float, tau: float = FATIGUE_TIME) -> float:
    """W(at): the share of the recent past the operator spent working,
    exponentially discounted with time constant `tau` (0 rested, toward 1
    working without a break); spans are taken as worked without a gap."""
    return _work_at_starts(sorted(work, key=lambda s: s.start), at, tau)[-1]


def _work_at_starts(spans: Sequence[WorkSpan], at: float, tau: float) -> list[float]:
    """W at the start of each of `spans` (sorted by start) that began
    before `at`, then W(at): one pass."""
    w, t, out = 0.0, None, []
    for span in spans:
        if span.start >= at:
            break
        if t is not None:
            w *= math.exp(-max(0.0, span.start - t) / tau)
        out.append(w)
        busy = min(span.duration, at - span.start)
        decay = math.exp(-busy / tau)
        w = w * decay + (1.0 - decay)
        t = span.start + busy
    if t is not None:
        w *= math.exp(-max(0.0, at - t) / tau)
    out.append(w)
    return out


@dataclass(frozen=True)
class Fatigue:
    """alpha of the factor 1 + alpha*W, the W it is applied at and the fit's
    data (trials, slope's t statistic)."""

    alpha: float
    work: float
    trials: int
    t_stat: float

    @property
    def factor(self) -> float:
        return 1.0 + self.alpha * self.work


def fit_fatigue(model: TrialTimeModel, outlook: Outlook) -> Fatigue:
    """Regress the residuals ln x - (level + beta*ln k) of the operator's
    completed trials in this run on W at their start and on ln k and its
    square (so that a curve the model's power law misfits, whose residuals
    drift with practice as W rises through a run, is not taken for
    fatigue); alpha = e^slope - 1 (the factor at W = 1) from W's slope,
    shrunk toward 0 by its prior (FATIGUE_SLOPE_SD), when it is positive and
    its t statistic at least FATIGUE_T, with at least FATIGUE_MIN_TRIALS
    trials; else 0."""
    every = sorted(outlook.work, key=lambda s: s.start)
    at_starts = _work_at_starts(every, outlook.now, FATIGUE_TIME)
    now_w = at_starts[-1]
    spans = [(s, w) for s, w in zip(every, at_starts, strict=False) if s.completed]
    if len(spans) < FATIGUE_MIN_TRIALS:
        return Fatigue(0.0, now_w, len(spans), 0.0)
    seen: dict[str, int] = {}
    for span, _ in spans:
        seen[span.skill] = seen.get(span.skill, 0) + 1
    ws, lks, ys = [], [], []
    index: dict[str, int] = {}
    for span, work in spans:
        history = outlook.histories.get(span.skill)
        own = model.own_levels.get(span.skill)
        if history is None or own is None:
            continue
        j = history.j
        # this run's trials are the last ones of the skill's history
        k = j - seen[span.skill] + index.get(span.skill, 0) + 1
        index[span.skill] = index.get(span.skill, 0) + 1
        if k < 1:
            continue
        assert span.success_time is not None  # a completed trial's
        residual = math.log(span.success_time) - own[0] - model.slope * math.log(k)
        ws.append(work)
        lks.append(math.log(k))
        ys.append(residual)
    n = len(ws)
    if n < FATIGUE_MIN_TRIALS:
        return Fatigue(0.0, now_w, n, 0.0)
    slope, t_stat = _fatigue_slope(tuple(ws), tuple(lks), tuple(ys))
    if t_stat > 0.0:
        # the slope's posterior mean under its prior N(0, FATIGUE_SLOPE_SD^2):
        # one noisy fit in a run does not make a rested operator look tired
        data_precision = (t_stat / slope) ** 2
        slope *= data_precision / (data_precision + FATIGUE_SLOPE_SD**-2)
    alpha = math.expm1(slope) if slope > 0 and t_stat >= FATIGUE_T else 0.0
    return Fatigue(alpha, now_w, n, t_stat)


@functools.lru_cache(maxsize=256)
def _fatigue_slope(
    work: tuple[float, ...], log_k: tuple[float, ...], residuals: tuple[float, ...]
) -> tuple[float, float]:
    """Least squares of residual ~ 1 + W + ln k + (ln k)^2: W's slope and
    its t statistic (0, 0 when W does not vary apart from practice). The
    practice terms take up what a curve the model's power law misfits
    leaves in the residuals as practice goes on, which a W rising through a
    run would otherwise be credited with. (Cached: the decisions between two
    of the operator's trials fit the same data.)"""
    columns = (tuple(1.0 for _ in work), work, log_k, tuple(lk * lk for lk in log_k))
    gram = exact.gram(columns)
    if exact.condition_number(gram) > 1e12:
        return 0.0, 0.0
    gram_inverse = exact.inverse(gram)
    coef = exact.apply(gram_inverse, [exact.dot(column, residuals) for column in columns])
    rows = zip(*columns, strict=True)
    left = [y - exact.dot(coef, row) for y, row in zip(residuals, rows, strict=True)]
    dof = max(len(residuals) - len(columns), 1)
    var = max(exact.dot(left, left), 1e-12) / dof * gram_inverse[1][1]
    return coef[1], coef[1] / math.sqrt(var)


# -- the decision ---------------------------------------------------------------


def _phi(x: float) -> float:
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def improvement(threshold: float, expected: float, learned_var: float) -> float:
    """The expected gain of deciding "operator if X < threshold" on a
    better estimate of the operator's time X: E[(K - X)^+] - (K - E X)^+
    for a log-normal X of mean `expected` whose log's variance resolved by
    the observation is `learned_var` (the value of information of one
    decision; 0 when nothing is learned)."""
    if learned_var <= 0.0 or not math.isfinite(threshold):
        return 0.0
    s = math.sqrt(learned_var)
    d = (math.log(threshold / expected) + learned_var / 2.0) / s
    put = threshold * _phi(d) - expected * _phi(d - s)
    return max(0.0, put - max(0.0, threshold - expected))


def marginal_improvement(
    threshold: float, expected: float, learned_var: float, anyway_var: float
) -> float:
    """What this trial's information adds to a decision that trials made
    whatever is decided now would inform anyway (they resolve
    `anyway_var`): the improvement of the one less that of the other, 0 where
    the others teach as much. Counting the trial as the only way to learn
    (anyway_var = 0) overvalues finding out wherever the team would find
    out soon in any case (a scripted task of the operator's, a task the
    myopic rule gives them)."""
    if learned_var <= anyway_var:
        return 0.0
    gain = improvement(threshold, expected, learned_var)
    if anyway_var > 0.0:
        gain -= improvement(threshold, expected, anyway_var)
    return max(0.0, gain)


def take_back_after(mean: float, sd: float, threshold: float) -> float:
    """The operator's working time on a trial after which finishing it is
    expected to take longer than `threshold` (what handing it back costs,
    less the value of the trial completed): the least d with
    E[T - d | T > d] >= threshold, T log-normal of this mean and sd (the
    model's predictive distribution), found by scanning up from the mean
    and bisecting. A log-normal's mean residual life falls, then grows
    without bound, so a stuck or very slow trial is cut and a normal one is
    not. inf where no such d lies within eight sd of the log's mean (or
    there is no spread)."""
    if not (sd > 0.0 and mean > 0.0 and math.isfinite(threshold)) or threshold <= 0.0:
        return math.inf
    log_var = math.log1p((sd / mean) ** 2)
    s = math.sqrt(log_var)
    mu = math.log(mean) - log_var / 2.0
    root2 = math.sqrt(2.0)

    def residual_life(d: float) -> float:
        z = (math.log(d) - mu) / s
        tail = math.erfc(z / root2)
        return mean * math.erfc((z - s) / root2) / tail - d

    top = math.exp(mu + 8.0 * s)
    low, high = 0.0, mean
    while residual_life(high) < threshold:
        low, high = high, high * 1.25
        if high > top:
            return math.inf
    for _ in range(40):
        mid = 0.5 * (low + high) if low > 0.0 else 0.5 * high
        if residual_life(mid) < threshold:
            low = mid
        else:
            high = mid
    return high


@dataclass(frozen=True)
class LookaheadSettings:
    """Which parts are on (every one by default)."""

    transfer: bool = True
    practice: bool = True
    information: bool = True
    handoff: bool = True
    fatigue: bool = True
    takeback: bool = True

    @classmethod
    def parse(cls, name: str) -> LookaheadSettings:
        """`lookahead` or `lookahead:no-PART+no-PART...` (`+`, since a sweep's
        `--policies` list is comma-separated)."""
        head, _, tail = name.partition(":")
        if head != "lookahead":
            raise ValueError(f"not a lookahead policy: {name!r}")
        if not tail:
            return cls()
        off: dict[str, bool] = {}
        for item in tail.split("+"):
            part = item.removeprefix("no-")
            if not item.startswith("no-") or part not in PARTS:
                valid = ", ".join(f"no-{p}" for p in PARTS)
                raise ValueError(f"policy {name!r}: unknown setting {item!r}; settings: {valid}")
            if part in off:
                raise ValueError(f"policy {name!r}: {item!r} given twice")
            off[part] = False
        return cls(**off)


_Lines = tuple[tuple[float, float], ...]
_ENVELOPES: _Memo[_Lines] = _Memo(256)


class _SystemTimes:
    """E(t_r | 0) of each task's system model at any operator time H, from
    the lower envelope of its Eq 2 lines (SystemModel.time_lines), made
    once per model (a model is a value: a new trial makes a new one): the
    rollout and the information value evaluate it often."""

    def lines(self, system: SystemModel) -> _Lines:
        # keyed on the model's groups (a tuple of frozen statistics), all its lines read
        return _ENVELOPES.of(system.groups, lambda: _envelope(system.time_lines(0)))

    def __call__(self, system: SystemModel | None, human: float) -> float:
        if system is None:
            return math.inf
        return min(a + b * human for a, b in self.lines(system))


def _envelope(lines: Sequence[tuple[float, float]]) -> tuple[tuple[float, float], ...]:
    """The lines a + b*H that are the least at some H >= 0 (the lower
    envelope's), by growing H: the minimum over them is the minimum over
    all."""
    kept: list[tuple[float, float]] = []
    for a, b in sorted(lines):
        if kept and b >= kept[-1][1]:
            continue  # at or above the line before it for every H >= 0
        # drop lines the new one and the one before them undercut everywhere
        while len(kept) >= 2:
            (a1, b1), (a2, b2) = kept[-2], kept[-1]
            if (a - a1) * (b1 - b2) <= (a2 - a1) * (b1 - b):
                kept.pop()
            else:
                break
        kept.append((a, b))
    return tuple(kept)


@dataclass(frozen=True)
class _Costs:
    """What the rollout prices every task ahead with: the operator's
    expected first trial of each skill (None: no level), the learning
    slope, the fatigue factor, the hand-off waits and the system's times."""

    first: Mapping[str, float | None]
    slope: float
    factor: float
    switch_in: float
    re_engage: float
    system: _SystemTimes

    def human(self, skill: str, k: int) -> float:
        first = self.first.get(skill)
        return math.inf if first is None else first * k**self.slope * self.factor


# The plans that follow each branch of a decision, for the tasks of its skill
# ahead (every other task by the myopic rule): the myopic rule, every one to
# the operator, every one the system can do to the system.
PlanName = Literal["myopic", "train", "spare"]
MYOPIC: PlanName = "myopic"
TRAIN: PlanName = "train"
SPARE: PlanName = "spare"


class Plan(NamedTuple):
    """A plan's rollout: the expected time of the tasks ahead, and whether
    it kept a task of the decision's skill with the system and whether it
    gave one to the operator."""

    total: float
    kept: bool
    gave: bool


def best_total(plans: Mapping[PlanName, Plan]) -> float:
    """The expected time of the tasks ahead under the best of `plans`: each
    is one a team could follow."""
    return min(p.total for p in plans.values())


# Gauss-Hermite nodes and weights for E f(Z), Z ~ N(0, 1): exact for
# polynomials of degree 5 (and for E exp(sZ) to the fourth order in s).
NODES = ((-math.sqrt(3.0), 1.0 / 6.0), (0.0, 2.0 / 3.0), (math.sqrt(3.0), 1.0 / 6.0))


def found_out(
    rollout: _Rollout, skill: str, performer: Performer, learned_var: float, point: float
) -> float:
    """What the tasks ahead gain, after `performer` does this trial of
    `skill`, from finding out how fast the operator is at it: the best plan
    at the mean speed takes `point`; a trial that resolves `learned_var` of
    the log speed's variance lets the team take the best plan for the speed
    it shows, E[min over plans] (by NODES: the speed scaled by exp(sd*z)
    over their weighted mean, so that the scales' mean is 1 exactly) <= min
    over plans of E. One parameter drives
    every task of the skill, and practice makes the later ones faster, so
    this reads the tasks of the skill together: a trial that changes no one
    task's decision can change whether training the operator pays."""
    if learned_var <= 0.0:
        return 0.0
    sd = math.sqrt(learned_var)
    scales = [math.exp(sd * z) for z, _ in NODES]
    mean = math.fsum(w * x for (_, w), x in zip(NODES, scales, strict=True))
    expected = math.fsum(
        w * best_total(rollout.plans(skill, performer, x / mean))
        for (_, w), x in zip(NODES, scales, strict=True)
    )
    return max(0.0, point - expected)


# A task ahead as the rollout reads it, one of three kinds (a task nobody
# can price, with no level and a plan that hands off, is the same in every
# branch and left out):
_FIXED = 0  # pre-scripted: (_FIXED, agent, skill, its performer, None)
_PRICED = 1  # (_PRICED, agent, skill, first trial's time, envelope lines)
_SYSTEM_ONLY = 2  # no level, never hands off: (_SYSTEM_ONLY, agent, skill, E(t_r), None)
_Step = tuple[int, int, int, Any, Any]  # (kind, agent, skill, value, lines)


class _Rollout:
    """The tasks ahead (this mission's rest, then `missions_ahead` whole
    missions), each arbitrated one decided by the myopic rule on the model
    (the tasks of the decision's skill by each of its plans, `plans`), the
    operator's trials and each agent's last performer following the
    rollout's own choices; each later mission starts with the robot
    autonomous. A pre-scripted task adds only its hand-off wait (its own
    time is the same whatever is decided now). Built once per decision: its
    `_walk` is the lookahead's hot loop, on plain lists, each task priced as
    far as the decision allows before it starts (its kind, its first
    trial's time and its system model's envelope), the other agents' tasks
    once for every branch (`_merged`)."""

    def __init__(self, costs: _Costs, outlook: Outlook, trials: Mapping[str, int]):
        """`trials`: the operator's trials so far of every skill the
        decision's and the tasks ahead have."""
        self.costs = costs
        self.skills = sorted(trials)
        self.agents = sorted({agent_of(s) for s in self.skills} | set(outlook.lasts))
        skill_no = {s: i for i, s in enumerate(self.skills)}
        agent_no = {a: i for i, a in enumerate(self.agents)}
        first = costs.first

        def step(t: TaskAhead) -> _Step | None:
            agent, skill = agent_no[agent_of(t.skill)], skill_no[t.skill]
            if t.mode is not None:
                return (_FIXED, agent, skill, t.mode, None)
            lines = None if t.system is None else costs.system.lines(t.system)
            base = first.get(t.skill)
            if base is not None:
                return (_PRICED, agent, skill, base, lines or ())
            if lines is not None and lines[-1][1] == 0.0:
                return (_SYSTEM_ONLY, agent, skill, lines[-1][0], None)  # never hands off
            return None  # nobody can be priced: the same in every branch

        # The tree hands the same TaskAhead for the tasks of one skill and
        # context, so each is priced once.
        distinct = {id(t): t for t in (*outlook.ahead, *outlook.later)}
        steps = {i: step(t) for i, t in distinct.items()}

        def plan(mission: Sequence[TaskAhead]) -> tuple[_Step, ...]:
            return tuple(s for s in map(steps.__getitem__, map(id, mission)) if s is not None)

        later = plan(outlook.later)
        self.plan = (plan(outlook.ahead), *(later,) * outlook.missions_ahead)
        self.trials = [trials[s] for s in self.skills]
        self.lasts = [outlook.lasts.get(a, SYSTEM) for a in self.agents]
        most = max(self.trials, default=0) + sum(len(m) for m in self.plan) + 2
        # k**slope * fatigue for every trial number k the rollout can reach
        self.speed = _speeds(costs.slope, costs.factor, most)
        self.skill_no, self.agent_no = skill_no, agent_no
        self._merged_for: dict[int, tuple[tuple[_Step | float, ...], ...]] = {}

    def plans(
        self, skill: str, performer: Performer, scale: float = 1.0
    ) -> dict[PlanName, Plan]:
        """The plans after `performer` does this trial of `skill` (the
        operator's times at it multiplied by `scale`): the
        myopic rule's, and, where it differs from that, the plan that trains
        the operator at `skill` (every task of it ahead theirs: an
        investment the myopic rule, one trial at a time, never makes) and
        the plan that spares them it (every one the system can do, the
        system's: one release instead of a chain of tasks the myopic rule
        leaves with the operator only to save a re-engage each time)."""
        myopic = self.run(skill, performer, MYOPIC, scale)
        plans: dict[PlanName, Plan] = {MYOPIC: myopic}
        for name, differs in ((TRAIN, myopic.kept), (SPARE, myopic.gave)):
            plan = self.run(skill, performer, name, scale) if differs else myopic
            if plan != myopic:  # e.g. no task of theirs the system can do: nothing to spare
                plans[name] = plan
        return plans

    def run(
        self, skill: str, performer: Performer, plan: PlanName = MYOPIC, scale: float = 1.0
    ) -> Plan:
        """The rollout of the tasks ahead after `performer` does this trial
        of `skill`, the tasks of `skill` by `plan` (MYOPIC, TRAIN, SPARE)."""
        agent = self.agent_no[agent_of(skill)]
        trials, lasts = list(self.trials), list(self.lasts)
        me = self.skill_no[skill]
        lasts[agent] = performer
        if performer is OPERATOR:
            trials[me] += 1
        trained = me if plan == TRAIN else -1
        spared = me if plan == SPARE else -1
        return self._walk(self._merged(agent), trials, lasts, me, trained, spared, None, scale)

    def _merged(self, agent: int) -> tuple[tuple[_Step | float, ...], ...]:
        """The plan with each task of the other agents replaced by what it
        costs: a skill is one agent's, so their choices, trials and
        hand-offs follow their own tasks only, the same in every branch of
        the decision, and are priced once (the sums still add every task's
        cost in tree order)."""
        merged = self._merged_for.get(agent)
        if merged is None:
            theirs = [tuple(s for s in mission if s[1] != agent) for mission in self.plan]
            costs: list[float] = []
            self._walk(theirs, list(self.trials), list(self.lasts), -1, -1, -1, costs)
            cost = iter(costs)
            merged = tuple(
                tuple(s if s[1] == agent else next(cost) for s in mission) for mission in self.plan
            )
            self._merged_for[agent] = merged
        return merged

    def _walk(
        self,
        plan: Sequence[Sequence[_Step | float]],
        trials: list[int],
        lasts: list[Performer],
        me: int,
        trained: int,
        spared: int,
        record: list[float] | None = None,
        scale: float = 1.0,
    ) -> Plan:
        """The rollout's hot loop: each mission's tasks in order (a number
        is a task already priced), each arbitrated one by the myopic rule
        (the operator's, for skill `trained`; the system's where it can, for
        skill `spared`); the plan's total and what it did with the tasks of
        skill `me`. `record` gets each task's cost."""
        speed, inf = self.speed, math.inf
        switch_in, re_engage = self.costs.switch_in, self.costs.re_engage
        total, kept, gave = 0.0, False, False
        for n, mission in enumerate(plan):
            if n:
                lasts = [SYSTEM] * len(lasts)
            # one mission's sum, then added to the run's (as the logs were made)
            subtotal = 0.0
            for step in mission:
                if step.__class__ is not tuple:
                    subtotal += step  # type: ignore[operator]
                    continue
                kind, agent, task_skill, value, lines = step
                last = lasts[agent]
                if kind == _PRICED:
                    human = value * speed[trials[task_skill] + 1]
                    if task_skill == me and scale != 1.0:
                        human *= scale
                    h, system = human + switch_in, inf
                    for a, b in lines:
                        at = a + b * h
                        if at < system:
                            system = at
                    if last is SYSTEM:
                        operator = human + switch_in
                    else:
                        operator = human + 0.0
                        system += re_engage
                elif kind == _FIXED:
                    # adding 0.0 (no hand-off) leaves the sum as it is
                    cost = 0.0 if value is last else switch_in if value is OPERATOR else re_engage
                    subtotal += cost
                    if value is OPERATOR:
                        trials[task_skill] += 1
                    lasts[agent] = value
                    if record is not None:
                        record.append(cost)
                    continue
                else:  # _SYSTEM_ONLY
                    operator = human = inf
                    system = value + re_engage if last is OPERATOR else value
                if task_skill == spared:
                    to_operator = system == inf  # only if the system cannot
                else:
                    to_operator = task_skill == trained or operator < system
                if to_operator:
                    cost = operator
                    trials[task_skill] += 1
                    lasts[agent] = OPERATOR
                    if task_skill == me:
                        gave = True
                else:
                    cost = system
                    lasts[agent] = SYSTEM
                    if task_skill == me:
                        kept = True
                subtotal += cost
                if record is not None:
                    record.append(cost)
            total += subtotal
        return Plan(total, kept, gave)


_SPEEDS: _Memo[list[float]] = _Memo(64)


def _speeds(slope: float, factor: float, most: int) -> list[float]:
    """[0, k**slope * factor for k = 1..most (at least)]: one table per
    (slope, factor), grown as needed (a decision whose model and fatigue
    are the previous one's reads the same)."""
    table = _SPEEDS.get((slope, factor), lambda: [0.0])
    for k in range(len(table), most + 1):
        table.append(k**slope * factor)
    return table


_RECORDS: _Memo[tuple[SkillRecord, float, tuple[float, float]]] = _Memo(1024)


def _read(history: HumanHistory) -> tuple[SkillRecord, float, tuple[float, float]]:
    """A history's SkillRecord, attempts per trial and retry uncertainty,
    derived once per history (a value: the store makes a new one when a
    trial is recorded)."""

    def read() -> tuple[SkillRecord, float, tuple[float, float]]:
        record = SkillRecord.of(history)
        return record, record.attempts_per_trial(), record.retry_uncertainty()

    return _RECORDS.of(history, read)


_MODELS: _Memo[TrialTimeModel] = _Memo(64)


def _model(
    own: Mapping[str, tuple[float, ...]],
    others: Mapping[str, tuple[tuple[float, ...], ...]],
    priors: Mapping[str, float],
    transfer: bool,
    retries: Mapping[str, float],
    retry_uncertainty: Mapping[str, tuple[float, float]],
) -> TrialTimeModel:
    """The TrialTimeModel of these data, kept on their exact values (in
    order: the fits sum in it), as the decisions until the operator's next
    trial read the same."""
    key = (
        transfer,
        tuple(own.items()),
        tuple(others.items()),
        tuple(priors.items()),
        tuple(retries.items()),
        tuple(retry_uncertainty.items()),
    )
    return _MODELS.get(
        key, lambda: TrialTimeModel(own, others, priors, transfer, retries, retry_uncertainty)
    )


_Tally = tuple[Counter[int], dict[int, TaskAhead], int]
_TALLIES: _Memo[_Tally] = _Memo(64)


def _tally(tasks: tuple[TaskAhead, ...]) -> _Tally:
    """How often each TaskAhead is in `tasks` (by id, in order of first),
    each by id, and the arbitrated tasks' count: kept per tuple (the tree
    hands the same `later` to every decision of a run)."""

    def tally() -> _Tally:
        counts = Counter(map(id, tasks))
        by_id = {id(t): t for t in tasks}
        return counts, by_id, sum(c for i, c in counts.items() if by_id[i].mode is None)

    return _TALLIES.of(tasks, tally)


_FITTED: _Memo[tuple[Mapping[str, tuple[float, ...]], TrialTimeModel]] = _Memo(64)


def _fitted(
    outlook: Outlook, transfer: bool
) -> tuple[Mapping[str, tuple[float, ...]], TrialTimeModel]:
    """The operator's trial times by skill and the trial-time model of the
    outlook's histories and priors: kept on the histories themselves (the
    store hands the same ones until a trial of theirs is recorded; held, so
    their ids stay theirs) and the priors' values, then on the data's
    exact values (`_model`)."""
    histories, others = outlook.histories, outlook.others
    held = (*histories.values(), *(h for hs in others.values() for h in hs))
    key = (
        transfer,
        tuple(histories),
        tuple((s, len(hs)) for s, hs in others.items()),
        tuple(map(id, held)),
        tuple(outlook.priors.items()),
    )

    def fit() -> tuple[Mapping[str, tuple[float, ...]], TrialTimeModel]:
        records = {s: _read(h) for s, h in histories.items()}
        own = {s: r.times for s, (r, _, _) in records.items()}
        retries = {s: a for s, (_, a, _) in records.items()}
        retry_uncertainty = {s: u for s, (_, _, u) in records.items()}
        times_of_others = {s: tuple(_read(h)[0].times for h in hs) for s, hs in others.items()}
        model = _model(own, times_of_others, outlook.priors, transfer, retries, retry_uncertainty)
        return own, model

    return _FITTED.get(key, fit, held)


class _Places(NamedTuple):
    """Where the tasks of a tuple of tasks ahead are: each arbitrated
    task's positions (by id, in order of first), its task, and the first
    position of a scripted task of the operator's of each skill."""

    positions: dict[int, list[int]]
    tasks: dict[int, TaskAhead]
    scripted: dict[str, int]


_PLACES: _Memo[_Places] = _Memo(64)


def _places(tasks: tuple[TaskAhead, ...]) -> _Places:
    """Kept per tuple (the tree hands the same `later` to every decision of
    a run)."""

    def place() -> _Places:
        positions: dict[int, list[int]] = {}
        by_id: dict[int, TaskAhead] = {}
        scripted: dict[str, int] = {}
        for at, task in enumerate(tasks):
            if task.mode is None:
                positions.setdefault(id(task), []).append(at)
                by_id[id(task)] = task
            elif task.mode is OPERATOR:
                scripted.setdefault(task.skill, at)
        return _Places(positions, by_id, scripted)

    return _PLACES.of(tasks, place)


def _information(
    model: TrialTimeModel,
    costs: _Costs,
    outlook: Outlook,
    own: Mapping[str, tuple[float, ...]],
    switch_in: float,
    excess: float,
) -> tuple[float, float, float]:
    """The value of one more observed trial of the decision's skill to the
    decisions on the tasks ahead, task by task: the tasks of the skill's and
    the other skills' apart, and what is learned anyway before the skill's
    next task ahead (for the plans' reading, `found_out`).

    For each arbitrated task, the trial resolves `learned_var(task's skill,
    this skill)` of its uncertainty (the preposterior variance) and improves
    its decision (operator if X < K, K its E(t_r)) by the put of
    `improvement`. But the team learns anyway from the operator's trials
    ahead of that task in the branch that does not observe this one
    ("system now"): a scripted task of theirs, a task the myopic rule gives
    them on the model as it is, or a task that asks less of them than this
    one for finding out (its E(t_h) over its E(t_r) below this decision's
    `excess`: if finding out is worth this trial's price, it is worth that
    one's, so the rule would find out there); so each task counts only what
    this trial adds to those (`marginal_improvement`). The scheduled
    missions after the first are alike: every skill the operator does in
    one has been done before them."""
    skill = outlook.skill
    skills = sorted({skill, *(t.skill for t in (*outlook.ahead, *outlook.later))})
    learned = {s: model.learned_var(s, skill) for s in skills}
    anyway = dict.fromkeys(skills, 0.0)
    seen: set[str] = set()
    gains: dict[tuple[int, float], float] = {}
    cheaper = max(0.0, excess)
    expected: dict[int, float] = {}
    system: dict[int, float] = {}

    def gain(i: int, task: TaskAhead) -> float:
        key = (i, anyway[task.skill])
        if key not in gains:
            x = expected[i]
            if math.isinf(x) or learned[task.skill] <= 0.0:
                gains[key] = 0.0
            else:
                gains[key] = marginal_improvement(
                    system[i], x, learned[task.skill], anyway[task.skill]
                )
        return gains[key]

    def learn(about: str) -> None:
        seen.add(about)
        for s in skills:
            anyway[s] = max(anyway[s], model.learned_var(s, about))

    mine = theirs = 0.0
    anyway_first: float | None = None

    def add(i: int, task: TaskAhead, count: int) -> None:
        nonlocal mine, theirs
        if task.skill == skill:
            mine += count * gain(i, task)
        else:
            theirs += count * gain(i, task)

    def walk(places: _Places, times: int, learning: bool) -> None:
        """Every task of one tuple, in segments between the places where
        the operator's trials teach of a skill not yet learnt of."""
        nonlocal anyway_first
        for i, task in places.tasks.items():
            if i not in expected:
                x = costs.human(task.skill, len(own.get(task.skill, ())) + 1)
                expected[i] = x
                system[i] = costs.system(task.system, x + switch_in)
        events: dict[str, int] = {}
        if learning:
            for about, at in places.scripted.items():
                if about not in seen:
                    events[about] = at
            for i, task in places.tasks.items():
                if task.skill not in seen and expected[i] + switch_in - system[i] < cheaper:
                    at = places.positions[i][0]
                    if at < events.get(task.skill, at + 1):
                        events[task.skill] = at
        start = -1  # the tasks after `start`, up to and with `end`, gain alike
        firsts = [p[0] for i, p in places.positions.items() if places.tasks[i].skill == skill]
        own_first = min(firsts, default=None)
        for end, about in [*sorted((at, about) for about, at in events.items()), (2**62, "")]:
            if anyway_first is None and own_first is not None and own_first <= end:
                anyway_first = anyway[skill]
            for i, task in places.tasks.items():
                spots = places.positions[i]
                count = bisect.bisect_right(spots, end) - bisect.bisect_right(spots, start)
                if count:
                    add(i, task, count * times)
            if about:
                learn(about)
            start = end

    walk(_places(outlook.ahead), 1, True)
    if outlook.missions_ahead:
        walk(_places(outlook.later), 1, True)
    if outlook.missions_ahead > 1:
        walk(_places(outlook.later), outlook.missions_ahead - 1, False)
    return mine, theirs, 0.0 if anyway_first is None else anyway_first



def decide_lookahead(
    settings: LookaheadSettings,
    decision: Decision,
    *,
    failures: int,
    system: SystemModel,
    outlook: Outlook,
    last: Performer,
    switch_in: float,
    re_engage: float,
) -> Decision:
    """The lookahead's choice, filled into `decision` (the paper's estimates
    already blank): every term in `decision.lookahead`."""
    skill = outlook.skill
    own, model = _fitted(outlook, settings.transfer)
    j = len(own.get(skill, ()))
    pred = model.predict(skill, j + 1)
    if pred is None:
        return replace(decision, reason="lookahead: no level for this skill: system acts")
    fatigue = fit_fatigue(model, outlook) if settings.fatigue else Fatigue(0.0, 0.0, 0, 0.0)
    factor = fatigue.factor
    if not settings.handoff:
        switch_in = re_engage = 0.0
    wait = outlook.wait if settings.handoff else 0.0
    human = pred.time * factor
    estimate = system.expected_time(failures, human + switch_in)
    system_now, handoff_at = estimate.time, estimate.handoff_at
    now_switch_in = switch_in if last is SYSTEM else 0.0
    now_re_engage = re_engage if last is OPERATOR else 0.0
    e_t_h = human + now_switch_in + wait
    e_t_r = system_now + now_re_engage
    # the scheduled missions are `later` again and again: counted, not walked;
    # the tree hands one TaskAhead for the tasks of a skill and context, so
    # the tasks are read by how often each one is there (in order of first)
    repeats = ((outlook.ahead, 1), (outlook.later, outlook.missions_ahead))
    counted = [(*_tally(tasks), n) for tasks, n in repeats]
    arbitrated = sum(n * arbitrated for _, _, arbitrated, n in counted)
    skills = {skill} | {t.skill for _, tasks, _, _ in counted for t in tasks.values()}
    first = {}
    for s in sorted(skills):
        p = model.predict(s, 1)
        first[s] = None if p is None else p.time
    costs = _Costs(first, model.slope, factor, switch_in, re_engage, _SystemTimes())
    practice = future_op = future_sys = 0.0
    rollout: _Rollout | None = None
    if settings.practice and any(tasks for tasks, n in repeats if n):
        rollout = _Rollout(costs, outlook, {s: len(own.get(s, ())) for s in skills})
        # each branch is followed by the best of its plans
        after_op, after_sys = (rollout.plans(skill, p) for p in (OPERATOR, SYSTEM))
        future_op, future_sys = best_total(after_op), best_total(after_sys)
        practice = future_sys - future_op
    information = 0.0
    if settings.information:
        this_skill, others, anyway_first = _information(
            model, costs, outlook, own, switch_in, e_t_h - e_t_r
        )
        if rollout is None:
            information = others + this_skill  # this skill's tasks one by one
        else:
            # this skill's tasks together: what this trial shows of the
            # operator's speed at it, less what the system-now branch finds
            # out anyway before the skill's next task ahead
            learned = max(model.learned_var(skill, skill), anyway_first)
            now = found_out(rollout, skill, OPERATOR, learned, future_op)
            anyway = found_out(rollout, skill, SYSTEM, anyway_first, future_sys)
            information = others + now - anyway
    cost = e_t_h + future_op - information
    benefit = e_t_r + future_sys
    terms = {
        "model_time": pred.time,
        "predictive_sd": pred.sd,
        "operator_factor": math.exp(model.factor),
        "learning_slope": model.slope,
        "practice_value": practice,
        "information_value": information,
        "fatigue_factor": factor,
        "recent_work": fatigue.work,
        "expected_wait": wait,
        "tasks_ahead": float(arbitrated),
    }
    if math.isinf(e_t_r):
        choice, reason = OPERATOR, "lookahead: the system has no attempt left"
    elif ask_operator(cost, benefit):
        choice, reason = OPERATOR, f"lookahead: benefit {benefit:.2f} > cost {cost:.2f}"
    else:
        choice, reason = SYSTEM, f"lookahead: benefit {benefit:.2f} <= cost {cost:.2f}"
    # What the choice is expected to save over the myopic one on this model
    # (this trial's times alone): the evaluation sets it against what was saved.
    myopic = OPERATOR if math.isinf(e_t_r) or ask_operator(e_t_h, e_t_r) else SYSTEM
    terms["expected_saving"] = 0.0 if choice is myopic else abs(benefit - cost)
    deadline = math.inf
    if settings.takeback and choice is OPERATOR and not math.isinf(e_t_r):
        # Cut the trial once finishing it is expected to cost more than
        # handing it back (the system goes on with its failures, after a
        # re-engage) and losing what the trial was worth beyond its time.
        worth = system_now + re_engage + practice + information
        deadline = take_back_after(human, pred.sd * factor, worth)
    terms["take_back_after"] = deadline
    return replace(
        decision,
        choice=choice,
        reason=reason,
        e_t_r=e_t_r,
        handoff_at=handoff_at,
        e_t_h=e_t_h,
        predictor=pred.source,
        cost=cost,
        benefit=benefit,
        system_repair=None,
        human_repair=0.0,
        switch_in=now_switch_in,
        re_engage=now_re_engage,
        prediction=pred.time,
        take_back_after=None if math.isinf(deadline) else deadline,
        lookahead=terms,
    )

"""Beyond the paper: the `lookahead` policy (MODEL.md's last section,
docs/lookahead.md term by term).

The paper's rule compares this trial only, and judges an operator with no
trial of a skill by one prior for everyone. `lookahead` adds five parts,
each of which a policy setting switches off (`lookahead:no-practice`, ...):

- `transfer`: a per-operator model of trial times, ln x = level_s + u_o +
  beta*ln k + e, whose operator factor u_o is learned from every skill the
  operator has done and whose skill levels come from the other operators in
  the store (the mission's `operator_prior` only when there are none);
- `practice`: the tasks of the same skill still ahead in the tree, rolled
  out under "operator now" and "system now" with the myopic rule after, the
  operator's curve continued by the trials each branch gives them;
- `information`: the expected improvement of the decisions on every task
  ahead that one more observed trial of this skill buys;
- `handoff`: the switch-in and re-engage times (as `principled` counts
  them) and the expected wait for a shared operator busy elsewhere;
- `fatigue`: a factor 1 + alpha*W on the operator's times, W their recent
  work (exponentially discounted), alpha fitted from the residuals of their
  trials in this run (0 until the data say otherwise).

Everything here is plain math on plain data: the tree's part (the tasks
ahead, the operator's recent work, the queue) reaches it as an `Outlook`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

from arbitration import checks
from arbitration.cost import Decision, ask_operator
from arbitration.human import HumanHistory
from arbitration.performer import Performer
from arbitration.system import SystemModel

SYSTEM, OPERATOR = Performer.SYSTEM, Performer.OPERATOR

PARTS = ("transfer", "practice", "information", "handoff", "fatigue")

# Priors of the trial-time model; each is overruled by the store's data as
# it grows (docs/lookahead.md says how much data each needs).
SLOPE_PRIOR = -0.3  # beta: a power law of practice, t ~ k**-0.3
SLOPE_PRIOR_WEIGHT = 2.0  # worth sum((ln k - mean)^2) of this much data
NOISE_SD_PRIOR = 0.25  # sigma: trial-to-trial sd of ln x
NOISE_PRIOR_DF = 4.0  # worth this many residual degrees of freedom
OPERATOR_SD_PRIOR = 0.5  # tau: sd of operator factors u_o across operators
OPERATOR_PRIOR_COUNT = 2.0  # worth this many operators
SKILL_SD = 0.2  # omega: an operator's skill-specific deviation from u_o
FATIGUE_TIME = 300.0  # tau_f (s): the time constant of recent work W
FATIGUE_MIN_TRIALS = 6  # trials in this run before alpha is fitted
FATIGUE_T = 2.0  # the slope's t statistic that says "fatigue"


@dataclass(frozen=True)
class TaskAhead:
    """A task still ahead in the tree: its skill and the system model of its
    context (None: no autonomous data)."""

    skill: str
    system: SystemModel | None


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
    the tree and the store hand over: the decision's skill, the arbitrated
    tasks still ahead (in tree order), the operator's histories of every
    skill and the other operators' (per skill), the mission's operator
    priors, the sim time, the operator's trials in this run and the
    expected wait for the operator if another task has them."""

    skill: str
    ahead: tuple[TaskAhead, ...] = ()
    histories: Mapping[str, HumanHistory] = field(default_factory=dict)
    others: Mapping[str, tuple[HumanHistory, ...]] = field(default_factory=dict)
    priors: Mapping[str, float] = field(default_factory=dict)
    now: float = 0.0
    work: tuple[WorkSpan, ...] = ()
    wait: float = 0.0

    def __post_init__(self) -> None:
        checks.name(self.skill, "skill")
        object.__setattr__(self, "now", checks.non_negative(self.now, "now"))
        object.__setattr__(self, "wait", checks.non_negative(self.wait, "wait"))


# -- the trial-time model ---------------------------------------------------

RETRY_PRIOR = (0.2, 1.8)  # failed / successful attempts a skill starts with


@dataclass(frozen=True)
class SkillRecord:
    """What the model reads of one operator on one skill: the duration of
    the successful attempt of each completed trial (the operator's speed;
    failed attempts, often the world's doing, are counted apart) and the
    counts of failed and successful attempts."""

    times: tuple[float, ...]
    failed: int = 0
    succeeded: int = 0

    @classmethod
    def of(cls, history: HumanHistory) -> SkillRecord:
        """From a history: the last attempt of each completed trial, where
        the attempts are known; a trial whose attempts are not (the live
        trials of the task at hand) gives its whole time."""
        successes = [a.duration for a in history.attempts if a.success]
        failed = sum(1 for a in history.attempts if not a.success)
        times = history.times
        if len(successes) >= len(times):
            return cls(tuple(successes[: len(times)]), failed, len(times))
        # a trial without its attempts counts as one successful attempt
        return cls(tuple(successes) + times[len(successes) :], failed, len(times))

    def attempts_per_trial(self) -> float:
        """Expected attempts of a trial, 1 / P(success), the counts shrunk
        toward RETRY_PRIOR."""
        a, b = RETRY_PRIOR
        return (self.failed + a + self.succeeded + b) / (self.succeeded + b)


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
        others: Mapping[str, Sequence[Sequence[float]]],
        priors: Mapping[str, float],
        transfer: bool = True,
        retries: Mapping[str, float] | None = None,
    ):
        self.retries = dict(retries or {})
        groups = [ts for ts in own.values() if ts]
        for seqs in others.values():
            groups.extend(ts for ts in seqs if ts)
        self.slope, self.noise_var = _pooled_slope(groups)
        beta, var = self.slope, self.noise_var
        # level of a sequence: its mean of ln x - beta*ln k (k = 1..n)
        self.own_levels = {s: (_level(ts, beta), len(ts)) for s, ts in own.items() if ts}
        self.population: dict[str, float] = {}
        for skill in others:
            levels = [_level(ts, beta) for ts in others[skill] if ts]
            if levels:
                self.population[skill] = math.fsum(levels) / len(levels)
        self.operator_var = _operator_var(others, self.population, beta)
        retry = sum(RETRY_PRIOR) / RETRY_PRIOR[1]
        spread = var + self.operator_var + SKILL_SD**2
        for skill, prior in priors.items():
            if skill not in self.population:
                # The prior is the expected first-trial time of an operator
                # nothing is known of: its level is the one whose log-normal
                # mean, over operators and trials, with the prior's retries,
                # is the prior.
                self.population[skill] = math.log(prior / retry) - spread / 2.0
        self.transfer = transfer
        self.factor, self.factor_var = self._operator_factor()

    def _weight(self, n: int) -> float:
        return 1.0 / (SKILL_SD**2 + self.noise_var / n)

    def _operator_factor(self, extra: str | None = None) -> tuple[float, float]:
        """u_o's posterior (mean, variance); `extra` adds one more trial of
        that skill (for the information value)."""
        if not self.transfer:
            return 0.0, self.operator_var
        precision, total = 1.0 / self.operator_var, 0.0
        for skill, (level, n) in self.own_levels.items():
            if skill not in self.population:
                continue
            w = self._weight(n + (1 if skill == extra else 0))
            precision += w
            total += w * (level - self.population[skill])
        if extra is not None and extra not in self.own_levels and extra in self.population:
            precision += self._weight(1)  # the mean does not move in expectation
        return total / precision, 1.0 / precision

    def _level(
        self, skill: str, factor: tuple[float, float], extra: int = 0
    ) -> tuple[float, float]:
        """(mean, variance) of the operator's level on `skill` given u_o's
        posterior `factor`, with `extra` more trials of it counted."""
        u, v_u = factor
        own = self.own_levels.get(skill)
        if skill in self.population:
            mean, var = self.population[skill] + u, v_u + SKILL_SD**2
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
        return TimePrediction(time, var, self.noise_var, source)

    def learned_var(self, skill: str, about: str) -> float:
        """How much one more observed trial of `about` lowers the variance
        of the operator's level on `skill` (the preposterior variance)."""
        now = self._level(skill, (self.factor, self.factor_var))[1]
        if math.isinf(now):
            return 0.0
        after_factor = self._operator_factor(extra=about)
        extra = 1 if skill == about else 0
        after = self._level(skill, after_factor, extra)[1]
        return max(0.0, now - after)


def _level(times: Sequence[float], beta: float) -> float:
    return math.fsum(math.log(t) - beta * math.log(k) for k, t in enumerate(times, 1)) / len(times)


def _pooled_slope(groups: Sequence[Sequence[float]]) -> tuple[float, float]:
    """beta (the within-sequence slope of ln x on ln k, pooled and shrunk
    toward SLOPE_PRIOR) and sigma^2 (the residual variance, shrunk toward
    NOISE_SD_PRIOR^2)."""
    sxx = sxy = 0.0
    stats = []
    for ts in groups:
        n = len(ts)
        if n < 2:
            continue
        lk = [math.log(k) for k in range(1, n + 1)]
        y = [math.log(t) for t in ts]
        mk, my = math.fsum(lk) / n, math.fsum(y) / n
        gxx = math.fsum((a - mk) ** 2 for a in lk)
        gxy = math.fsum((a - mk) * (b - my) for a, b in zip(lk, y, strict=True))
        gyy = math.fsum((b - my) ** 2 for b in y)
        sxx, sxy = sxx + gxx, sxy + gxy
        stats.append((n, gxx, gxy, gyy))
    beta = (sxy + SLOPE_PRIOR * SLOPE_PRIOR_WEIGHT) / (sxx + SLOPE_PRIOR_WEIGHT)
    beta = min(0.0, max(-1.0, beta))
    sse = math.fsum(gyy - 2 * beta * gxy + beta * beta * gxx for _, gxx, gxy, gyy in stats)
    df = sum(n - 1 for n, *_ in stats)
    var = (max(sse, 0.0) + NOISE_SD_PRIOR**2 * NOISE_PRIOR_DF) / (df + NOISE_PRIOR_DF)
    return beta, var


def _operator_var(
    others: Mapping[str, Sequence[Sequence[float]]], population: Mapping[str, float], beta: float
) -> float:
    """tau^2: the spread of the other operators' levels around the skills'
    means, shrunk toward OPERATOR_SD_PRIOR^2 (worth OPERATOR_PRIOR_COUNT
    operators); the prior alone with fewer than two others."""
    squares, count = 0.0, 0
    for skill, seqs in others.items():
        levels = [_level(ts, beta) for ts in seqs if ts]
        if len(levels) < 2 or skill not in population:
            continue
        squares += math.fsum((v - population[skill]) ** 2 for v in levels)
        count += len(levels) - 1
    prior = OPERATOR_SD_PRIOR**2 * OPERATOR_PRIOR_COUNT
    return (squares + prior) / (count + OPERATOR_PRIOR_COUNT)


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
    completed trials in this run on W at their start; alpha = e^slope - 1
    (the factor at W = 1) when the slope is positive and its t statistic at
    least FATIGUE_T, with at least FATIGUE_MIN_TRIALS trials; else 0."""
    every = sorted(outlook.work, key=lambda s: s.start)
    at_starts = _work_at_starts(every, outlook.now, FATIGUE_TIME)
    now_w = at_starts[-1]
    spans = [(s, w) for s, w in zip(every, at_starts, strict=False) if s.completed]
    if len(spans) < FATIGUE_MIN_TRIALS:
        return Fatigue(0.0, now_w, len(spans), 0.0)
    seen: dict[str, int] = {}
    for span, _ in spans:
        seen[span.skill] = seen.get(span.skill, 0) + 1
    xs, ys = [], []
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
        xs.append(work)
        ys.append(residual)
    n = len(xs)
    if n < FATIGUE_MIN_TRIALS:
        return Fatigue(0.0, now_w, n, 0.0)
    mx, my = math.fsum(xs) / n, math.fsum(ys) / n
    sxx = math.fsum((x - mx) ** 2 for x in xs)
    if sxx <= 1e-12:
        return Fatigue(0.0, now_w, n, 0.0)
    slope = math.fsum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / sxx
    sse = math.fsum((y - my - slope * (x - mx)) ** 2 for x, y in zip(xs, ys, strict=True))
    se = math.sqrt(max(sse, 1e-12) / max(n - 2, 1) / sxx)
    t_stat = slope / se
    alpha = math.expm1(slope) if slope > 0 and t_stat >= FATIGUE_T else 0.0
    return Fatigue(alpha, now_w, n, t_stat)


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


@dataclass(frozen=True)
class LookaheadSettings:
    """Which parts are on (every one by default)."""

    transfer: bool = True
    practice: bool = True
    information: bool = True
    handoff: bool = True
    fatigue: bool = True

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


def _system_time(system: SystemModel | None, failures: int, human: float) -> float:
    if system is None:
        return math.inf
    return system.expected_time(failures, human).time


def _rollout(
    model: TrialTimeModel,
    skill: str,
    ahead: Sequence[TaskAhead],
    k: int,
    last: Performer,
    factor: float,
    switch_in: float,
    re_engage: float,
) -> float:
    """Expected time of the tasks of `skill` ahead, each decided by the
    myopic rule on the model, the operator's next trial being their k-th;
    the agent's last performer follows the rollout's own choices."""
    total = 0.0
    for task in ahead:
        pred = model.predict(skill, k)
        if pred is None:
            return math.nan
        human = pred.time * factor
        system = _system_time(task.system, 0, human + switch_in)
        operator = human + (switch_in if last is SYSTEM else 0.0)
        system += re_engage if last is OPERATOR else 0.0
        if ask_operator(operator, system):
            total, last, k = total + operator, OPERATOR, k + 1
        else:
            total, last = total + system, SYSTEM
    return total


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
    records = {s: SkillRecord.of(h) for s, h in outlook.histories.items()}
    own = {s: r.times for s, r in records.items()}
    retries = {s: r.attempts_per_trial() for s, r in records.items()}
    others = {s: tuple(SkillRecord.of(h).times for h in hs) for s, hs in outlook.others.items()}
    model = TrialTimeModel(own, others, outlook.priors, settings.transfer, retries)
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
    same = [t for t in outlook.ahead if t.skill == skill]
    practice = future_op = future_sys = 0.0
    if settings.practice and same:
        future_op = _rollout(model, skill, same, j + 2, OPERATOR, factor, switch_in, re_engage)
        future_sys = _rollout(model, skill, same, j + 1, SYSTEM, factor, switch_in, re_engage)
        if math.isnan(future_op) or math.isnan(future_sys):
            future_op = future_sys = 0.0
        practice = future_sys - future_op
    information = 0.0
    if settings.information:
        # Tasks of one skill and system model gain alike: each is done once.
        alike: dict[tuple[str, int], tuple[TaskAhead, int]] = {}
        for task in outlook.ahead:
            key = (task.skill, id(task.system))
            alike[key] = (task, alike[key][1] + 1 if key in alike else 1)
        learned_of: dict[str, float] = {}
        for task, count in alike.values():
            if task.skill not in learned_of:
                learned_of[task.skill] = model.learned_var(task.skill, skill)
            learned = learned_of[task.skill]
            if learned <= 0.0:
                continue
            later = model.predict(task.skill, len(own.get(task.skill, ())) + 1)
            if later is None:
                continue
            expected = later.time * factor
            threshold = _system_time(task.system, 0, expected + switch_in)
            information += count * improvement(threshold, expected, learned)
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
        "tasks_ahead": float(len(same)),
    }
    decided = replace(
        decision,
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
        lookahead=terms,
    )
    if math.isinf(e_t_r):
        return replace(decided, choice=OPERATOR, reason="lookahead: the system has no attempt left")
    if ask_operator(cost, benefit):
        return replace(
            decided, choice=OPERATOR, reason=f"lookahead: benefit {benefit:.2f} > cost {cost:.2f}"
        )
    return replace(
        decided, choice=SYSTEM, reason=f"lookahead: benefit {benefit:.2f} <= cost {cost:.2f}"
    )

"""The lookahead's trial-time model (docs/lookahead.md, "transfer"):
ln x = level_s + u_o + beta*ln k + e per operator, its skill levels from the
other operators in the store (`Others`, summed) or the mission's prior,
the operator factor u_o from how they started on every skill they have
done; its priors below, each overruled by the store's data as it grows;
and the model of an outlook's histories (`fitted_model`), kept by the
policy's caches."""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from arbitration.human import HumanHistory
from arbitration.lookahead.memo import LookaheadCaches
from arbitration.lookahead.outlook import Outlook
from arbitration.lookahead.settings import DEFAULTS, ModelSettings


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

    def attempts_per_trial(self, prior: tuple[float, float] = DEFAULTS.retry_prior) -> float:
        """Expected attempts of a trial, 1 / P(success), the evidence
        shrunk toward `prior` (failed, successful attempts)."""
        a, b = prior
        failed, succeeded = self.evidence()
        return (failed + a + succeeded + b) / (succeeded + b)

    def retry_uncertainty(
        self, prior: tuple[float, float] = DEFAULTS.retry_prior
    ) -> tuple[float, float]:
        """The variance of ln(attempts per trial) now and after one more
        trial (the failure chance q ~ Beta(failed + a, succeeded + b) on the
        evidence, by the delta method: var q / (1 - q)^2; the trial, one
        more observation, adds q failed and 1 - q successful). A trial whose
        attempts failed, often the world's doing, says little, and the
        information value knows it."""
        a, b = prior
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
        settings: ModelSettings = DEFAULTS,
    ):
        """`settings`: the priors and constants (docs/lookahead.md)."""
        self.settings = settings
        self.retries = dict(retries or {})
        self.retry_uncertainty = dict(retry_uncertainty or {})
        first = settings.first_trials
        crowd = others if isinstance(others, Others) else Others.of(others, first)
        if crowd.first_trials != first:
            raise ValueError(f"the others' start levels read {crowd.first_trials} trials, "
                             f"the model's {first}")  # fmt: skip
        self.slope, self.noise_var = _pooled_slope(
            [ts for ts in own.values() if ts], crowd.slope_sums, settings
        )
        beta, var = self.slope, self.noise_var
        # level of a sequence: its mean of ln x - beta*ln k (k = 1..n)
        self.own_levels = {s: (_level(ts, beta), len(ts)) for s, ts in own.items() if ts}
        # An operator's start on each skill, which is what the population
        # levels (and the mission's prior) describe and what transfers: a
        # power law fits the first trials of practice, and the plateau of a
        # long series would bias a level fitted on all of it upward.
        self.start_levels = {
            s: (_level(ts, beta, first), min(len(ts), first))
            for s, ts in own.items()
            if ts
        }
        self.population = crowd.levels(beta)
        self.operator_var = crowd.operator_var(beta, settings)
        retry = settings.retry
        self.skill_var = {skill: settings.skill_sd**2 for skill in self.population}
        for skill, prior in priors.items():
            if skill not in self.population:
                # The prior is the expected first-trial time of an operator
                # nothing is known of: its level is the one whose log-normal
                # mean, over operators and trials, with the prior's retries,
                # is the prior.
                self.skill_var[skill] = settings.skill_sd**2 + settings.prior_sd**2
                spread = var + self.operator_var + self.skill_var[skill]
                self.population[skill] = math.log(prior / retry) - spread / 2.0
        self.transfer = transfer
        self.factor, self.factor_var = self._operator_factor()
        # what the decisions ask of a model, kept: it does not change once made
        self._predictions: dict[tuple[str, int], TimePrediction | None] = {}
        self._learned: dict[tuple[str, str], float] = {}
        self._after: dict[str, tuple[float, float]] = {}  # u_o after one more trial of a skill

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
            more = 1 if skill == extra else 0
            w = self._weight(skill, min(n + more, self.settings.first_trials))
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
        attempts = self.retries.get(skill, self.settings.retry)
        time = attempts * math.exp(median + (var + self.noise_var) / 2.0)
        return TimePrediction(time, var + self._retry_var(skill)[0], self.noise_var, source)

    def _retry_var(self, skill: str) -> tuple[float, float]:
        """Var of ln(attempts per trial) of `skill`, now and after one more trial."""
        return self.retry_uncertainty.get(skill) or _no_retry_data(self.settings.retry_prior)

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
        after_factor = self._after.get(about)
        if after_factor is None:  # the same for every skill it is asked of
            after_factor = self._after[about] = self._operator_factor(extra=about)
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


@functools.lru_cache(maxsize=8)
def _no_retry_data(prior: tuple[float, float]) -> tuple[float, float]:
    """The retry uncertainty of a skill with no attempts (by value)."""
    return SkillRecord(()).retry_uncertainty(prior)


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
    groups: Sequence[Sequence[float]],
    more: tuple[float, float, float, int] = (0.0, 0.0, 0.0, 0),
    settings: ModelSettings = DEFAULTS,
) -> tuple[float, float]:
    """beta (the within-sequence slope of ln x on ln k, pooled and shrunk
    toward the settings' slope prior) and sigma^2 (the residual variance,
    shrunk toward their noise prior), over `groups` and the summed sequences `more`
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
    prior, weight = settings.slope_prior, settings.slope_prior_weight
    beta = (sxy + prior * weight) / (sxx + weight)
    beta = min(0.0, max(-1.0, beta))
    sse = math.fsum(gyy - 2 * beta * gxy + beta * beta * gxx for _, gxx, gxy, gyy in stats)
    df = sum(n - 1 for n, *_ in stats)
    noise, noise_df = settings.noise_sd_prior, settings.noise_prior_df
    var = (max(sse, 0.0) + noise**2 * noise_df) / (df + noise_df)
    return beta, var


_Starts = tuple[int, float, float, float, float, float]  # n, sum a, b, aa, ab, bb


@dataclass(frozen=True)
class Others:
    """What the model reads of the other operators, summed so that a model
    costs the same however many there are (and one operator can be left
    out by subtracting theirs, as the study on real people does): per
    skill, the sums over their sequences of a start level's two parts,
    `level = a - beta*b` (a the mean ln x of the first `first_trials`
    trials, b that of ln k: linear in beta), their squares and product; and
    the sums of every sequence's part of the pooled slope."""

    starts: Mapping[str, _Starts] = field(default_factory=dict)
    slope_sums: tuple[float, float, float, int] = (0.0, 0.0, 0.0, 0)
    first_trials: int = DEFAULTS.first_trials

    @classmethod
    def of(
        cls, others: Mapping[str, Sequence[Sequence[float]]],
        first_trials: int = DEFAULTS.first_trials,
    ) -> Others:  # fmt: skip
        return cls(first_trials=first_trials).plus(others, 1)

    def plus(self, sequences: Mapping[str, Sequence[Sequence[float]]], sign: int) -> Others:
        """These sums with `sequences` added (sign 1) or taken out (-1)."""
        starts = dict(self.starts)
        xx, xy, yy, df = self.slope_sums
        for skill, seqs in sequences.items():
            n, sa, sb, saa, sab, sbb = starts.get(skill, (0, 0.0, 0.0, 0.0, 0.0, 0.0))
            for ts in seqs:
                if not ts:
                    continue
                a, b = _start_parts(tuple(ts), self.first_trials)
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
        return Others(starts, (xx, xy, yy, df), self.first_trials)

    def levels(self, beta: float) -> dict[str, float]:
        """m_s: each skill's mean start level of the others, at slope beta."""
        return {skill: (sa - beta * sb) / n for skill, (n, sa, sb, *_) in self.starts.items()}

    def operator_var(self, beta: float, settings: ModelSettings = DEFAULTS) -> float:
        """tau^2: the spread of the other operators' start levels around
        the skills' means, shrunk toward the settings' operator_sd_prior^2
        (worth operator_prior_count operators); the prior alone with fewer
        than two others."""
        squares, count = 0.0, 0
        for n, sa, sb, saa, sab, sbb in self.starts.values():
            if n < 2:
                continue
            # sum (level - mean)^2 = sum level^2 - n mean^2, level = a - beta*b
            total = sa - beta * sb
            squares += max(0.0, saa - 2 * beta * sab + beta * beta * sbb - total * total / n)
            count += n - 1
        prior = settings.operator_sd_prior**2 * settings.operator_prior_count
        return (squares + prior) / (count + settings.operator_prior_count)


@functools.lru_cache(maxsize=4096)
def _start_parts(times: tuple[float, ...], first: int) -> tuple[float, float]:
    """A sequence's start level's parts: its `first` trials' mean ln x and mean ln k."""
    logs = _logs(times)[:first]
    n = len(logs)
    return math.fsum(logs) / n, math.fsum(_log_k(n)[:n]) / n


# -- the model of an outlook, kept by the policy's caches --------------------


def _read(
    history: HumanHistory, caches: LookaheadCaches, prior: tuple[float, float]
) -> tuple[SkillRecord, float, tuple[float, float]]:
    """A history's SkillRecord, attempts per trial and retry uncertainty
    (the retry `prior`), derived once per history (a value: the store makes
    a new one when a trial is recorded)."""

    def read() -> tuple[SkillRecord, float, tuple[float, float]]:
        record = SkillRecord.of(history)
        return record, record.attempts_per_trial(prior), record.retry_uncertainty(prior)

    return caches.records.get((id(history), prior), read, (history,))


def _model(
    own: Mapping[str, tuple[float, ...]],
    others: Mapping[str, tuple[tuple[float, ...], ...]],
    priors: Mapping[str, float],
    transfer: bool,
    retries: Mapping[str, float],
    retry_uncertainty: Mapping[str, tuple[float, float]],
    caches: LookaheadCaches,
    settings: ModelSettings,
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
        settings,
    )
    return caches.models.get(key, lambda: TrialTimeModel(
        own, others, priors, transfer, retries, retry_uncertainty, settings))  # fmt: skip


def fitted_model(
    outlook: Outlook, transfer: bool, caches: LookaheadCaches, settings: ModelSettings = DEFAULTS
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
        settings,
    )

    def fit() -> tuple[Mapping[str, tuple[float, ...]], TrialTimeModel]:
        prior = settings.retry_prior
        records = {s: _read(h, caches, prior) for s, h in histories.items()}
        own = {s: r.times for s, (r, _, _) in records.items()}
        retries = {s: a for s, (_, a, _) in records.items()}
        retry_uncertainty = {s: u for s, (_, _, u) in records.items()}
        times_of_others = {
            s: tuple(_read(h, caches, prior)[0].times for h in hs) for s, hs in others.items()
        }
        model = _model(own, times_of_others, outlook.priors, transfer, retries,
                       retry_uncertainty, caches, settings)  # fmt: skip
        return own, model

    return caches.fitted.get(key, fit, held)

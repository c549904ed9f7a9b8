"""The lookahead's fatigue (docs/lookahead.md, "fatigue"): a factor
1 + alpha*W on the operator's times, W their recent work (exponentially
discounted), alpha fitted from the residuals of their trials in this run
(0 until the data say otherwise)."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from operator import attrgetter

from arbitration import exact
from arbitration.lookahead.memo import Memo
from arbitration.lookahead.model import TrialTimeModel
from arbitration.lookahead.outlook import Outlook, WorkSpan
from arbitration.lookahead.settings import DEFAULTS, ModelSettings


def recent_work(
    work: Sequence[WorkSpan], at: float, tau: float = DEFAULTS.fatigue_time
) -> float:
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


def fit_fatigue(
    model: TrialTimeModel,
    outlook: Outlook,
    settings: ModelSettings = DEFAULTS,
    kept: Memo[_Residuals] | None = None,
) -> Fatigue:
    """Regress the residuals ln x - (level + beta*ln k) of the operator's
    completed trials in this run on W at their start and on ln k and its
    square (so that a curve the model's power law misfits, whose residuals
    drift with practice as W rises through a run, is not taken for
    fatigue); alpha = e^slope - 1 (the factor at W = 1) from W's slope,
    shrunk toward 0 by its prior (`fatigue_slope_sd`), when it is positive and
    its t statistic at least `fatigue_t`, with at least `fatigue_min_trials`
    trials; else 0. `kept` keeps the residuals for the next decisions on the
    same model and work (the policy's, or none)."""
    every = sorted(outlook.work, key=attrgetter("start"))
    at_starts = _work_at_starts(every, outlook.now, settings.fatigue_time)
    now_w = at_starts[-1]
    # each span begun before now with W at its start (and the first one not
    # begun, if any, with W now: as zip pairs them)
    started = every[: len(at_starts)]
    completed = sum(1 for s in started if s.completed)
    if completed < settings.fatigue_min_trials:
        return Fatigue(0.0, now_w, completed, 0.0)
    trials = tuple((s, h.j) for s, h in outlook.histories.items())
    key = (id(model), id(outlook.work), len(at_starts), trials)

    def read() -> _Residuals:
        return _residuals(model, outlook, started)

    used, lks, ys = read() if kept is None else kept.get(key, read, (model, outlook.work))
    n = len(used)
    if n < settings.fatigue_min_trials:
        return Fatigue(0.0, now_w, n, 0.0)
    ws = tuple(at_starts[i] for i in used)
    slope, t_stat = _fatigue_slope(ws, lks, ys)
    if t_stat > 0.0:
        # the slope's posterior mean under its prior N(0, fatigue_slope_sd^2):
        # one noisy fit in a run does not make a rested operator look tired
        data_precision = (t_stat / slope) ** 2
        slope *= data_precision / (data_precision + settings.fatigue_slope_sd**-2)
    alpha = math.expm1(slope) if slope > 0 and t_stat >= settings.fatigue_t else 0.0
    return Fatigue(alpha, now_w, n, t_stat)


# the completed trials a fit reads (their places among the spans), ln k and
# their residuals
_Residuals = tuple[tuple[int, ...], tuple[float, ...], tuple[float, ...]]


def _residuals(model: TrialTimeModel, outlook: Outlook, started: Sequence[WorkSpan]) -> _Residuals:
    """The residuals of the operator's completed trials among `started` (in
    order of start) that the model has a level for, with ln k: this run's
    trials are the last ones of each skill's history."""
    spans = [(at, s) for at, s in enumerate(started) if s.completed]
    seen: dict[str, int] = {}
    for _, span in spans:
        seen[span.skill] = seen.get(span.skill, 0) + 1
    used, lks, ys = [], [], []
    index: dict[str, int] = {}
    for at, span in spans:
        history = outlook.histories.get(span.skill)
        own = model.own_levels.get(span.skill)
        if history is None or own is None:
            continue
        j = history.j
        k = j - seen[span.skill] + index.get(span.skill, 0) + 1
        index[span.skill] = index.get(span.skill, 0) + 1
        if k < 1:
            continue
        assert span.success_time is not None  # a completed trial's
        used.append(at)
        lks.append(math.log(k))
        ys.append(math.log(span.success_time) - own[0] - model.slope * math.log(k))
    return tuple(used), tuple(lks), tuple(ys)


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


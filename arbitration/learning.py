"""Learning curves: the paper's predictor of an operator's next trial time
(docs/model.md, Eq 7 and Section 4.3). The other curve families it was compared
with are in `arbitration.families`.

Trial times are given oldest first; trial k (1-based) took `times[k-1]`.
The fit is plain Python (`arbitration.exact`): its bytes are the same on
every machine.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass

from arbitration import checks, exact

MEAN_BELOW = 3  # fewer trials than this: the mean of what was seen
LOG_FIT_UP_TO = 14  # up to this many trials: the logarithmic fit
OUTLIER_FRACTION = 0.5  # plateau: drop times further than this from the median
FLOOR_FRACTION = 0.5  # never predict below this share of the fastest trial


@dataclass(frozen=True)
class Prediction:
    """N(j) and which rule produced it: `prior`, `mean`, `log_fit`,
    `plateau`, or `none` (no data and no prior: value is None). `floored`
    says the floor of half the fastest trial replaced the rule's value."""

    value: float | None
    branch: str
    trials: int
    floored: bool = False

    @property
    def label(self) -> str:
        return f"{self.branch}+floor" if self.floored else self.branch


def fit_log_curve(times: Sequence[float]) -> tuple[float, float]:
    """Least-squares (a, b) of t = a*ln(k) + b over k = 1..n (n >= 2)."""
    ts = checks.durations(times, "times")
    if len(ts) < 2:
        raise ValueError(f"a logarithmic fit needs at least 2 trial times, got {len(ts)}")
    return _log_fit(ts)


def _log_fit(ts: Sequence[float]) -> tuple[float, float]:
    return exact.line_fit([math.log(k) for k in range(1, len(ts) + 1)], [float(t) for t in ts])


def _plateau(ts: Sequence[float]) -> float:
    last = ts[-3:]
    median = statistics.median(last)
    kept = [t for t in last if abs(t - median) <= OUTLIER_FRACTION * median]
    return sum(kept) / len(kept)


def predict(times: Sequence[float], prior: float | None = None) -> Prediction:
    """N(j) for the next trial after `times`, with the rule that made it."""
    ts = checks.durations(times, "times")
    if prior is not None:
        prior = checks.duration(prior, "prior")
    return _predict(ts, prior)


def continue_curve(times: Sequence[float], steps: int, prior: float | None = None) -> list[float]:
    """N(j), N(j+1), ..., `steps` values: each prediction is appended as if
    it had been observed before the next is made. On the logarithmic branch
    that is the fitted curve's own next values (a point on the fit leaves the
    fit unchanged). The full human model needs these for trials ahead."""
    ts = list(checks.durations(times, "times"))
    if prior is not None:
        prior = checks.duration(prior, "prior")
    values = []
    for _ in range(checks.count(steps, "steps")):
        value = _predict(tuple(ts), prior).value
        if value is None:
            raise ValueError("no prediction to continue: no trials and no prior")
        values.append(value)
        ts.append(value)
    return values


def predict_checked(
    ts: Sequence[float], prior: float | None, fastest: float | None = None
) -> Prediction:
    """`predict` on times and a prior already checked (a HumanHistory's);
    `fastest`, if known, is min(ts), which then costs nothing."""
    return _predict(ts, prior, fastest)


def _predict(ts: Sequence[float], prior: float | None, fastest: float | None = None) -> Prediction:
    j = len(ts)
    if j == 0:
        return Prediction(prior, "prior" if prior is not None else "none", 0)
    if j < MEAN_BELOW:
        value, branch = sum(ts) / j, "mean"
    elif j <= LOG_FIT_UP_TO:
        a, b = _log_fit(ts)
        value, branch = a * math.log(j + 1) + b, "log_fit"
    else:
        value, branch = _plateau(ts), "plateau"
    floor = FLOOR_FRACTION * (min(ts) if fastest is None else fastest)
    if value < floor:
        return Prediction(floor, branch, j, floored=True)
    return Prediction(value, branch, j)


def predict_next(times: Sequence[float], prior: float | None = None) -> float | None:
    """N(j) of docs/model.md; None when there is no data and no prior."""
    return predict(times, prior).value

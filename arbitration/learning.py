"""Learning curves: the paper's predictor of an operator's next trial time
(MODEL.md, Eq 7 and Section 4.3), and the other curve families it was
compared with, each with a fit and a one-step-ahead prediction.

Trial times are given oldest first; trial k (1-based) took `times[k-1]`.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from arbitration import checks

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


def _log_fit(ts: Sequence[float] | np.ndarray) -> tuple[float, float]:
    x = np.log(np.arange(1, len(ts) + 1, dtype=float))
    y = np.asarray(ts, dtype=float)
    xc = x - x.mean()
    a = float(xc @ (y - y.mean()) / (xc @ xc))
    return a, float(y.mean() - a * x.mean())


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
    """N(j) of MODEL.md; None when there is no data and no prior."""
    return predict(times, prior).value


# --- The comparison families -------------------------------------------------
#
# Each family fits its parameters to times 1..n and predicts any trial k.
# Families with an asymptote and a rate (exponential, power law) are fitted by
# profiling: for a fixed rate the model is linear in (asymptote, scale), so a
# bounded 1-D search over the rate finds the least-squares fit reliably.


@dataclass(frozen=True)
class CurveFamily:
    name: str
    formula: str
    min_points: int
    fit: Callable[[np.ndarray, np.ndarray], tuple[float, ...]]
    value: Callable[[tuple[float, ...], float], float]

    def predict_next(self, times: Sequence[float]) -> float:
        """The fitted curve's value at trial n + 1."""
        ts = checks.durations(times, "times")
        if len(ts) < self.min_points:
            raise ValueError(
                f"the {self.name} family needs at least {self.min_points} trial times,"
                f" got {len(ts)}"
            )
        k = np.arange(1, len(ts) + 1, dtype=float)
        return float(self.value(self.fit(k, np.asarray(ts)), len(ts) + 1.0))


def _linear_fit(basis: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    residual = y - basis @ coef
    return coef, float(residual @ residual)


def _polynomial(degree: int):
    def fit(k, y):
        coef, _ = _linear_fit(np.vander(k, degree + 1), y)
        return tuple(float(c) for c in coef)

    return fit, lambda p, k: float(np.polyval(p, k))


def _rate_family(shape: Callable[[np.ndarray, float], np.ndarray], max_rate: float):
    """t = A + B * shape(k, r), least squares over A, B and r in [0, max_rate]."""

    def solve(k, y, r):
        basis = np.column_stack([np.ones_like(k), shape(k, r)])
        return _linear_fit(basis, y)

    def fit(k, y):
        best = minimize_scalar(
            lambda r: solve(k, y, r)[1], bounds=(1e-6, max_rate), method="bounded"
        )
        r = float(best.x)
        (a, b), _ = solve(k, y, r)
        return float(a), float(b), r

    return fit, lambda p, k: float(p[0] + p[1] * shape(np.asarray(k, dtype=float), p[2]))


FAMILIES: dict[str, CurveFamily] = {
    "logarithmic": CurveFamily(
        "logarithmic",
        "a*ln(k) + b",
        2,
        lambda k, y: _log_fit(y),
        lambda p, k: p[0] * math.log(k) + p[1],
    ),
    "linear": CurveFamily("linear", "a*k + b", 2, *_polynomial(1)),
    "quadratic": CurveFamily("quadratic", "a*k^2 + b*k + c", 3, *_polynomial(2)),
    "exponential": CurveFamily(
        "exponential", "A + B*exp(-r*k)", 3, *_rate_family(lambda k, r: np.exp(-r * k), 5.0)
    ),
    "power": CurveFamily(
        "power", "A + B*k^(-r)", 3, *_rate_family(lambda k, r: np.power(k, -r), 5.0)
    ),
}


@dataclass(frozen=True)
class FamilyScore:
    """One-step-ahead errors of one family on one series."""

    family: str
    errors: tuple[float, ...]  # prediction - actual, for trials start+1..n

    @property
    def mean_absolute_error(self) -> float:
        return sum(abs(e) for e in self.errors) / len(self.errors)

    @property
    def rms_error(self) -> float:
        return math.sqrt(sum(e * e for e in self.errors) / len(self.errors))


def _paper_next(times: Sequence[float]) -> float:
    """The paper's N(j) as a family's `predict_next` (at least one time)."""
    value = predict(times).value
    if value is None:
        raise ValueError("the paper's predictor needs at least one trial time")
    return value


def score_families(times: Sequence[float], start: int = 3) -> dict[str, FamilyScore]:
    """Score every family, and the paper's piecewise predictor (`paper`), by
    one-step-ahead error: fit trials 1..j, predict j+1, for j = start..n-1."""
    ts = checks.durations(times, "times")
    start = checks.count(start, "start")
    if start < 3:
        raise ValueError(
            f"start must be at least 3 (every family must be able to fit), got {start}"
        )
    if len(ts) <= start:
        raise ValueError(f"scoring from trial {start} needs more than {start} times, got {len(ts)}")
    predictors: dict[str, Callable[[Sequence[float]], float]] = {
        name: family.predict_next for name, family in FAMILIES.items()
    }
    predictors["paper"] = _paper_next
    return {
        name: FamilyScore(name, tuple(p(ts[:j]) - ts[j] for j in range(start, len(ts))))
        for name, p in predictors.items()
    }

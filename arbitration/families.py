"""The curve families the paper's predictor is compared with (the learning-
curve study): logarithmic, linear, quadratic, exponential and power law with
an asymptote, each with a fit and a one-step-ahead prediction, and
`score_families` for one-step-ahead errors against the paper's predictor.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from arbitration import checks
from arbitration.learning import _log_fit, predict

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


def _line_fit(x: np.ndarray, y: np.ndarray) -> tuple[tuple[float, float], float]:
    """Least squares of y = a + b*x, in closed form with exact sums
    (math.fsum: the same bits on every machine, no BLAS) ((a, b), residual
    sum of squares): the rate families' inner fit, run for every rate the
    search tries, where a general solver's overhead on a few points
    dominated. A flat x (no spread) gets b = 0."""
    xs, ys = x.tolist(), y.tolist()
    n = len(xs)
    mx, my = math.fsum(xs) / n, math.fsum(ys) / n
    dx = [v - mx for v in xs]
    dy = [v - my for v in ys]
    sxx = math.fsum(v * v for v in dx)
    b = math.fsum(u * v for u, v in zip(dx, dy, strict=True)) / sxx if sxx > 0.0 else 0.0
    return (my - b * mx, b), math.fsum((v - b * u) ** 2 for u, v in zip(dx, dy, strict=True))


def _polynomial(degree: int):
    def fit(k, y):
        coef, _ = _linear_fit(np.vander(k, degree + 1), y)
        return tuple(float(c) for c in coef)

    return fit, lambda p, k: float(np.polyval(p, k))


def _rate_family(shape: Callable[[np.ndarray, float], np.ndarray], max_rate: float):
    """t = A + B * shape(k, r), least squares over A, B and r in [0, max_rate]."""

    def solve(k, y, r):
        return _line_fit(shape(k, r), y)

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
        lambda k, y: _log_fit(y.tolist()),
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

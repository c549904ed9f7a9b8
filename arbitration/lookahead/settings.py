"""The lookahead's settings: which of its parts are on (every one by
default), as a policy name writes them (`lookahead:no-practice+no-fatigue`),
and the model's priors and constants (`ModelSettings`), each with its
reason: the one place they are set."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class ModelSettings:
    """The trial-time model's priors and the fatigue fit's constants. Each
    prior is overruled by the store's data as it grows (docs/lookahead.md
    says how much data each needs); none is fitted to an evaluation."""

    slope_prior: float = -0.3  # beta: a power law of practice, t ~ k**-0.3
    slope_prior_weight: float = 2.0  # worth sum((ln k - mean)^2) of this much data
    noise_sd_prior: float = 0.25  # sigma: trial-to-trial sd of ln x
    noise_prior_df: float = 4.0  # worth this many residual degrees of freedom
    operator_sd_prior: float = 0.5  # tau: sd of operator factors u_o across operators
    operator_prior_count: float = 2.0  # worth this many operators
    skill_sd: float = 0.2  # omega: an operator's skill-specific deviation from u_o
    # A mission's operator_prior is one hand-set number per skill: how far
    # off it is, skill by skill, adds to omega wherever no other operator's
    # data replaces it (a guess is good to about a third).
    prior_sd: float = 0.3
    # the trials of a skill that say how fast an operator starts: a power
    # law fits the first trials of practice, the plateau of a long series
    # would bias a start level upward
    first_trials: int = 10
    # failed / successful attempts a skill starts with: one attempt in ten
    # fails, worth two attempts of evidence
    retry_prior: tuple[float, float] = (0.2, 1.8)
    fatigue_time: float = 300.0  # tau_f (s): the time constant of recent work W
    fatigue_min_trials: int = 8  # trials in this run before alpha is fitted (4 parameters)
    fatigue_t: float = 2.0  # the slope's t statistic that says "fatigue"
    fatigue_slope_sd: float = 0.5  # prior sd of ln(1 + alpha): most operators barely tire

    @property
    def retry(self) -> float:
        """Expected attempts of a trial at the prior failure rate."""
        return sum(self.retry_prior) / self.retry_prior[1]


DEFAULTS = ModelSettings()

PARTS = ("transfer", "practice", "information", "handoff", "fatigue", "takeback")


@dataclass(frozen=True)
class LookaheadSettings:
    """Which parts are on (every one by default)."""

    transfer: bool = True
    practice: bool = True
    information: bool = True
    handoff: bool = True
    fatigue: bool = True
    takeback: bool = True
    model: ModelSettings = DEFAULTS  # the priors and constants: not in a policy's name

    @classmethod
    def parse(cls, name: str) -> LookaheadSettings:
        """`lookahead` or `lookahead:no-PART+no-PART...` (`+`, since a sweep's
        `--policies` list is comma-separated)."""
        head, colon, tail = name.partition(":")
        if head != "lookahead":
            raise ValueError(f"not a lookahead policy: {name!r}")
        if not colon:
            return cls()
        if not tail:  # `lookahead:` would be labelled as if it were another policy
            valid = ", ".join(f"no-{p}" for p in PARTS)
            raise ValueError(f"policy {name!r}: no setting after ':' (write 'lookahead' for "
                             f"every part, or lookahead:no-PART+...; settings: {valid})")
        off: dict[str, Any] = {}  # the parts' flags
        for item in tail.split("+"):
            part = item.removeprefix("no-")
            if not item.startswith("no-") or part not in PARTS:
                valid = ", ".join(f"no-{p}" for p in PARTS)
                raise ValueError(f"policy {name!r}: unknown setting {item!r}; settings: {valid}")
            if part in off:
                raise ValueError(f"policy {name!r}: {item!r} given twice")
            off[part] = False
        return cls(**off)

"""The cost-benefit decision of Eq 1, and the value object that carries every
input of a decision so that the log can show why it went the way it did."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from arbitration import checks

AUTONOMOUS = "autonomous"
OPERATOR = "operator"
CHOICES = (AUTONOMOUS, OPERATOR)


@dataclass(frozen=True)
class Prices:
    """Eq 1's prices, in currency units per second (`repair` per repair)."""

    operator: float = 1.0  # price(h)
    teleoperated: float = 0.0  # price(r_t)
    autonomous: float = 1.0  # price(r_a)
    repair: float = 0.0  # price(rep)

    def __post_init__(self) -> None:
        for name in ("operator", "teleoperated", "autonomous", "repair"):
            object.__setattr__(self, name, checks.duration(getattr(self, name), f"price {name}"))


UNIT_PRICES = Prices()  # the implemented model: h = r_a = 1, r_t = rep = 0


def _times(price: float, quantity: float) -> float:
    # A zero price makes an unbounded quantity free rather than undefined.
    return 0.0 if price == 0.0 else price * quantity


def cost_benefit(
    prices: Prices, human_time: float, human_repair: float, system_time: float, system_repair: float
) -> tuple[float, float]:
    """Eq 1: the cost of asking the operator and its benefit (what the
    system's own attempt would have cost)."""
    cost = _times(prices.operator + prices.teleoperated, human_time) + _times(
        prices.repair, human_repair
    )
    benefit = _times(prices.autonomous, system_time) + _times(prices.repair, system_repair)
    return cost, benefit


def ask_operator(cost: float, benefit: float) -> bool:
    """Ask when benefit - cost > 0; ties (and undefined differences) stay
    with the system."""
    difference = benefit - cost
    return not math.isnan(difference) and difference > 0


@dataclass(frozen=True)
class Decision:
    """One decision with all its inputs (MODEL.md, "Every decision is logged
    with its inputs"). Estimates are None where there was none to make."""

    policy: str
    choice: str
    reason: str
    failures: int  # f = F_r, the system's failures so far in this trial
    trials: int  # j = R_h, the operator's completed trials of this skill
    e_t_r: float | None
    handoff_at: int | None
    e_t_h: float | None
    predictor: str  # which branch of the learning-curve predictor made N
    cost: float | None
    benefit: float | None
    system_repair: float | None = None
    human_repair: float | None = None

    def __post_init__(self) -> None:
        if self.choice not in CHOICES:
            raise ValueError(f"choice must be one of {', '.join(CHOICES)}, got {self.choice!r}")

    @property
    def to_operator(self) -> bool:
        return self.choice == OPERATOR

    def fields(self) -> dict[str, object]:
        """The decision's fields, as the log writes them."""
        return asdict(self)

"""The cost-benefit decision of Eq 1, and the value object that carries every
input of a decision so that the log can show why it went the way it did."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum

from arbitration import checks
from arbitration.performer import Performer


@dataclass(frozen=True)
class Prices:
    """Eq 1's prices, in currency units per second (`repair` per repair),
    and the price of a failed mission (`failure`, per failed mission: the
    reset and the redo a failure costs on top of what the mission spent).

    Eq 1 prices one decision and never reads `failure`; a run's cost adds
    it when the mission failed, so that a mission that gave up early does
    not look cheap."""

    operator: float = 1.0  # price(h)
    teleoperated: float = 0.0  # price(r_t)
    autonomous: float = 1.0  # price(r_a)
    repair: float = 0.0  # price(rep)
    failure: float = 0.0  # per failed mission; a mission file sets its own

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            price = checks.duration(getattr(self, f.name), f"price {f.name}")
            object.__setattr__(self, f.name, price)

    def of_operator(self, time: float, repairs: float) -> float:
        """What `time` seconds of teleoperation and `repairs` repairs cost."""
        return _times(self.operator + self.teleoperated, time) + _times(self.repair, repairs)

    def of_system(self, time: float, repairs: float) -> float:
        """What `time` seconds of autonomy and `repairs` repairs cost."""
        return _times(self.autonomous, time) + _times(self.repair, repairs)

    def of_outcome(self, failed: bool) -> float:
        """What a mission's outcome adds to its cost: `failure` if it failed."""
        return self.failure if failed else 0.0


UNIT_PRICES = Prices()  # the implemented model: h = r_a = 1, r_t = rep = 0 (failure unpriced)


def _times(price: float, quantity: float) -> float:
    # A zero price makes an unbounded quantity free rather than undefined.
    return 0.0 if price == 0.0 else price * quantity


def cost_benefit(
    prices: Prices, human_time: float, human_repair: float, system_time: float, system_repair: float
) -> tuple[float, float]:
    """Eq 1: the cost of asking the operator and its benefit (what the
    system's own attempt would have cost)."""
    return prices.of_operator(human_time, human_repair), prices.of_system(
        system_time, system_repair
    )


def ask_operator(cost: float, benefit: float) -> bool:
    """Ask when benefit - cost > 0; ties (and undefined differences) stay
    with the system."""
    difference = benefit - cost
    return not math.isnan(difference) and difference > 0


class DecisionKind(StrEnum):
    """What made a decision (docs/model.md, "When decisions are made")."""

    POLICY = "policy"  # the policy at a decision point
    SCRIPT = "script"  # a pre-scripted task's fixed mode
    TAKEOVER = "takeover"  # the operator took control on their own
    TAKE_BACK = "take_back"  # the system took control back after c*N
    DECLINE = "decline"  # the operator declined the task they were offered

    @property
    def initiator(self) -> str:
        """Who initiated the change, in the log's words: `script`, `system`
        (the models' choice or a take-back) or `operator`."""
        return _INITIATORS[self]


_INITIATORS = {
    DecisionKind.POLICY: "system",
    DecisionKind.SCRIPT: "script",
    DecisionKind.TAKEOVER: "operator",
    DecisionKind.TAKE_BACK: "system",
    DecisionKind.DECLINE: "operator",
}


@dataclass(frozen=True)
class Decision:
    """One decision with all its inputs, as the log has it (docs/design.md,
    "The log"). Estimates are None where there was none to make.

    `prediction` is N(j), the learning curve's prediction for the operator's
    next trial, whenever the decision hands the task to the operator: the
    hand-off keeps it (the take-back deadline c*N, the trial's record). It is
    not logged: for a policy it is `e_t_h` of the implemented model, and for a
    pre-scripted task or a takeover it was no input of the choice.
    """

    policy: str
    kind: DecisionKind
    choice: Performer
    reason: str
    failures: int  # f = F_r, the system's failures so far in this trial
    trials: int | None  # j = R_h, the operator's completed trials of this skill
    e_t_r: float | None
    handoff_at: int | None
    e_t_h: float | None
    predictor: str | None  # which branch of the learning-curve predictor made E(t_h)
    cost: float | None
    benefit: float | None
    system_repair: float | None = None
    human_repair: float | None = None
    # The hand-off costs inside e_t_h and e_t_r: the operator's switch-in if
    # this decision asks the operator after the system, the robot's
    # re-engage if it keeps (or gives back) the task to the system after the
    # operator. Logged after `initiator`, the last of the fixed keys.
    switch_in: float | None = field(default=None, metadata={"after_initiator": True})
    re_engage: float | None = field(default=None, metadata={"after_initiator": True})
    prediction: float | None = field(default=None, metadata={"logged": False})
    # A policy's own take-back deadline for the trial this decision opens, in
    # s of the operator's working time (None: the c*N of Eq 8, if c is set).
    # Not logged here: the lookahead logs it among its terms.
    take_back_after: float | None = field(default=None, metadata={"logged": False})
    # The lookahead policy's terms (arbitration.lookahead), by name; None (a
    # null in the log, so every decision line has the same keys) for every
    # other policy's decision.
    lookahead: Mapping[str, float] | None = field(
        default=None, metadata={"after_initiator": True}
    )

    def __post_init__(self) -> None:
        if not isinstance(self.choice, Performer):
            raise ValueError(f"choice must be a Performer, got {self.choice!r}")
        if not isinstance(self.kind, DecisionKind):
            raise ValueError(f"kind must be a DecisionKind, got {self.kind!r}")

    @property
    def initiator(self) -> str:
        return self.kind.initiator

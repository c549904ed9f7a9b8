"""Who acts next: the policies of docs/design.md behind one interface.

A policy looks at a `Situation` (the system's failures so far in this trial,
the system model, the operator's history and prior) and returns a
`Decision`. `principled` is the paper's implemented model; `full` is Eq 1
with prices, the take-back constant and operator failures; the rest are the
baselines it is measured against. `oracle` decides like `principled` on the
simulator's ground truth (`GroundTruth`, which the executive fills in only
for a policy whose `needs_truth` is True): a reference, not a policy a robot
could have. Every policy fills in the same estimates, so logs of different
policies can be compared line by line. `unarbitrated` makes the decisions no
policy makes (a fixed mode, a takeover, a take-back), with the same fields.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, replace

from arbitration import checks
from arbitration.cost import (
    UNIT_PRICES,
    Decision,
    DecisionKind,
    Prices,
    ask_operator,
    cost_benefit,
)
from arbitration.handoff import FREE, SwitchCosts
from arbitration.human import HumanHistory, HumanModel
from arbitration.learning import Prediction
from arbitration.lookahead import (
    PARTS,
    LookaheadCaches,
    LookaheadSettings,
    Outlook,
    decide_lookahead,
)
from arbitration.performer import Performer
from arbitration.system import SystemModel

SYSTEM, OPERATOR = Performer.SYSTEM, Performer.OPERATOR


@dataclass(frozen=True)
class GroundTruth:
    """What only the simulator knows: the operator's true expected time for
    their next trial of the skill, and the system model built from the
    world's true per-failure statistics (None: no autonomous data)."""

    human_time: float
    system: SystemModel | None

    def __post_init__(self) -> None:
        object.__setattr__(self, "human_time", checks.duration(self.human_time, "human_time"))
        if self.system is not None and not isinstance(self.system, SystemModel):
            raise ValueError(f"truth.system must be a SystemModel or None, got {self.system!r}")


@dataclass(frozen=True)
class Situation:
    """What a decision point knows (and, for the oracle only, the truth):
    besides the models' inputs, what a change of performer costs (`switch`)
    and who made the agent's last attempt in this mission (`last`; the
    system if none), so that asking the operator can cost the switch-in and
    staying with, or going back to, the system the re-engage. `outlook` is
    what only `lookahead` reads (the tasks ahead, every skill's history,
    the operator's recent work, the queue); the executive builds it only
    for a policy whose `needs_outlook` is True."""

    failures: int
    system: SystemModel | None
    human: HumanHistory
    prior: float | None = None
    truth: GroundTruth | None = None
    switch: SwitchCosts = FREE
    last: Performer = SYSTEM
    outlook: Outlook | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "failures", checks.count(self.failures, "failures"))
        if self.system is not None and not isinstance(self.system, SystemModel):
            raise ValueError(f"system must be a SystemModel or None, got {self.system!r}")
        if not isinstance(self.human, HumanHistory):
            raise ValueError(f"human must be a HumanHistory, got {self.human!r}")
        if self.prior is not None:
            object.__setattr__(self, "prior", checks.duration(self.prior, "prior"))
        if self.truth is not None and not isinstance(self.truth, GroundTruth):
            raise ValueError(f"truth must be a GroundTruth or None, got {self.truth!r}")
        if not isinstance(self.switch, SwitchCosts):
            raise ValueError(f"switch must be SwitchCosts, got {self.switch!r}")
        if not isinstance(self.last, Performer):
            raise ValueError(f"last must be a Performer, got {self.last!r}")
        if self.outlook is not None and not isinstance(self.outlook, Outlook):
            raise ValueError(f"outlook must be an Outlook or None, got {self.outlook!r}")

    def prediction(self) -> Prediction:
        """N(j) of the operator's next trial (Eq 7), with its branch."""
        return self.human.prediction(self.prior)

    def switch_to(self, performer: Performer) -> float:
        """The wait before `performer`'s attempt if it makes the next one."""
        return self.switch.wait(performer, self.last)


def _undecided(
    policy: str,
    situation: Situation,
    human_time: float | None,
    predictor: str,
    prediction: float | None,
) -> Decision:
    """A decision with its human estimate and nothing else yet: the system
    acts unless the policy finds otherwise."""
    return Decision(
        policy=policy,
        kind=DecisionKind.POLICY,
        choice=SYSTEM,
        reason="",
        failures=situation.failures,
        trials=situation.human.j,
        e_t_r=None,
        handoff_at=None,
        e_t_h=human_time,
        predictor=predictor,
        cost=None,
        benefit=None,
        prediction=prediction,
    )


def unarbitrated(
    kind: DecisionKind,
    choice: Performer,
    *,
    policy: str,
    failures: int,
    reason: str,
    situation: Situation | None = None,
) -> Decision:
    """A decision no policy made: a pre-scripted task's fixed mode, an
    operator's takeover or a take-back. It logs no estimates (none decided
    it), but a hand-off to the operator carries N(j) from `situation`, as a
    policy's decision does."""
    if kind is DecisionKind.POLICY:
        raise ValueError("a policy's decision comes from Policy.decide")
    prediction = None
    if choice is OPERATOR:
        if situation is None:
            raise ValueError("a hand-off to the operator needs the situation for N(j)")
        prediction = situation.prediction().value
    return Decision(
        policy=policy,
        kind=kind,
        choice=choice,
        reason=reason,
        failures=checks.count(failures, "failures"),
        trials=None,
        e_t_r=None,
        handoff_at=None,
        e_t_h=None,
        predictor=None,
        cost=None,
        benefit=None,
        prediction=prediction,
    )


class Policy(ABC):
    name: str
    # c: the executive takes control back from an operator who has worked
    # longer than c*N. Only `full` sets it; the implemented model has c = inf.
    take_back: float = math.inf
    # Only the oracle reads Situation.truth; the executive computes it (at a
    # price in simulation) only for a policy that says it needs it.
    needs_truth: bool = False
    # Does an operator watch the system's attempts (and may take over)? Not
    # under pure autonomy: no human at all, the rules `calibrate` runs by.
    operator_watches: bool = True
    # Only lookahead reads Situation.outlook (the tasks ahead and the rest).
    needs_outlook: bool = False

    @abstractmethod
    def decide(self, situation: Situation) -> Decision: ...


class ModelPolicy(Policy):
    """Decides by Eq 1 on the models. With prices h = r_a = 1, r_t = rep = 0
    and c = infinity (the defaults) and free hand-offs it is the paper's
    implemented model.

    Hand-offs cost time (`Situation.switch`): asking the operator now adds
    the switch-in to E(t_h) if the system made the agent's last attempt;
    the system acting now adds the re-engage to E(t_r) if the operator made
    it. A later hand-off inside the system model (Eq 2's H, after the
    system's own attempts) always pays the switch-in, and under `full` a
    take-back (Eq 9's E_r) the re-engage."""

    def __init__(
        self,
        name: str,
        prices: Prices = UNIT_PRICES,
        take_back: float = math.inf,
        full: bool = False,
    ):
        self.name = name
        self.prices = prices
        self.take_back = checks.positive_or_inf(take_back, "take-back constant c")
        self.full = full

    def decide(self, situation: Situation) -> Decision:
        f = situation.failures
        model = HumanModel(
            situation.human, situation.prior, self.take_back if self.full else math.inf
        )
        prediction = model.prediction
        blank = _undecided(
            self.name, situation, prediction.value, prediction.label, prediction.value
        )
        system = situation.system
        if system is None:
            return replace(blank, reason="no system data: its own attempts calibrate it")
        if prediction.value is None:
            if f >= system.d + 2:
                return replace(
                    blank,
                    choice=OPERATOR,
                    reason="system has no attempt left and no human estimate",
                )
            return replace(blank, reason="no human estimate (no trials, no prior): system acts")
        # A hand-off after the system's attempts is a change of performer:
        # the operator then pays the switch-in, and a system taking control
        # back from the operator the re-engage.
        switch = situation.switch
        if self.full:
            # Inside the system model the hand-off is final (Eq 5: E_r = 0).
            handoff = model.expected_time(0, system_take_back=0.0)
            estimate = system.expected_time(
                f, handoff.time + switch.switch_in, handoff.repair
            )
            # Asked now, the operator may be taken back from, and the system
            # then goes on with the failures it had.
            now = model.expected_time(
                0,
                system_take_back=estimate.time + switch.re_engage,
                system_repair=estimate.repair,
            )
            human_time, human_repair = now.time, now.repair
        else:
            estimate = system.expected_time(f, prediction.value + switch.switch_in)
            human_time, human_repair = prediction.value, 0.0
        # This decision's own change of performer, if it makes one.
        switch_in, re_engage = situation.switch_to(OPERATOR), situation.switch_to(SYSTEM)
        human_time += switch_in
        system_time = estimate.time + re_engage
        decision = replace(
            blank,
            e_t_r=system_time,
            handoff_at=estimate.handoff_at,
            e_t_h=human_time,
            system_repair=estimate.repair,
            human_repair=human_repair,
            switch_in=switch_in,
            re_engage=re_engage,
        )
        if math.isinf(estimate.time) and estimate.handoff_at is None:
            return replace(
                decision,
                choice=OPERATOR,
                reason=f"system has no attempt left after {f} failures (d = {system.d})",
            )
        cost, benefit = cost_benefit(
            self.prices, human_time, human_repair, system_time, estimate.repair
        )
        decision = replace(decision, cost=cost, benefit=benefit)
        if ask_operator(cost, benefit):
            return replace(
                decision, choice=OPERATOR, reason=f"benefit {benefit:.2f} > cost {cost:.2f}"
            )
        return replace(decision, reason=f"benefit {benefit:.2f} <= cost {cost:.2f}")


class FixedPolicy(Policy):
    """A baseline: the estimates are computed and logged as `principled`
    would, but the choice is a rule: operator from `operator_after`
    autonomous failures on (0 = always the operator, None = never)."""

    def __init__(self, name: str, operator_after: int | None):
        self.name = name
        self.operator_after = operator_after
        self.operator_watches = operator_after is not None
        self._estimates = ModelPolicy(name)

    def decide(self, situation: Situation) -> Decision:
        informed = self._estimates.decide(situation)
        k = self.operator_after
        if k is not None and situation.failures >= k:
            rule = "rule: always the operator" if k == 0 else f"rule: operator after {k} failures"
            return replace(informed, choice=OPERATOR, reason=rule)
        rule = "rule: always autonomous" if k is None else f"rule: autonomous below {k} failures"
        return replace(informed, choice=SYSTEM, reason=rule)


class OraclePolicy(Policy):
    """The implemented model's rule on the truth: E(t_r) from the system's
    true statistics (Eq 2-6, handing off at the operator's true time)
    against the operator's true expected trial time; operator when that is
    smaller (ties to the system). A reference for the sweeps, not a bound: it
    knows what no robot knows, but it is myopic (it does not value practice)
    and its truth is sampled, so a policy can beat it on a mission."""

    name = "oracle"
    needs_truth = True

    def decide(self, situation: Situation) -> Decision:
        truth = situation.truth
        if truth is None:
            raise ValueError("the oracle policy needs ground truth (Situation.truth)")
        f = situation.failures
        human_time = truth.human_time
        blank = _undecided(
            self.name, situation, human_time, "truth", situation.prediction().value
        )
        if truth.system is None:
            return replace(blank, choice=OPERATOR, reason="truth: the system cannot do it")
        # The hand-off costs are no estimates: the oracle adds them as the
        # models do.
        estimate = truth.system.expected_time(f, human_time + situation.switch.switch_in)
        switch_in, re_engage = situation.switch_to(OPERATOR), situation.switch_to(SYSTEM)
        human_time += switch_in
        system_time = estimate.time + re_engage
        decision = replace(
            blank,
            e_t_r=system_time,
            handoff_at=estimate.handoff_at,
            e_t_h=human_time,
            system_repair=estimate.repair,
            human_repair=0.0,
            cost=human_time,
            benefit=system_time,
            switch_in=switch_in,
            re_engage=re_engage,
        )
        if ask_operator(human_time, system_time):
            return replace(
                decision,
                choice=OPERATOR,
                reason=f"truth: E(t_r) {system_time:.2f} > operator {human_time:.2f}",
            )
        return replace(
            decision, reason=f"truth: E(t_r) {system_time:.2f} <= operator {human_time:.2f}"
        )


class LookaheadPolicy(Policy):
    """Beyond the paper (`arbitration.lookahead`, docs/lookahead.md): the
    paper's estimates of the system (Eq 2-6) against a per-operator model
    of the operator's time, with the value of practice for the tasks of
    the skill ahead, the value of information for every task ahead,
    hand-off costs with the queue's wait, and fatigue. The settings in
    the name say which parts are on (`lookahead:no-practice+no-fatigue`).
    What its decisions derive and keep for the next ones is its own
    (`caches`), dropped with it."""

    needs_outlook = True

    def __init__(self, name: str = "lookahead"):
        self.name = name
        self.settings = LookaheadSettings.parse(name)
        self.caches = LookaheadCaches()

    def forget(self) -> None:
        """Drop what earlier decisions kept (the next decides as the first)."""
        self.caches = LookaheadCaches()

    def decide(self, situation: Situation) -> Decision:
        paper = situation.prediction()
        blank = _undecided(self.name, situation, paper.value, paper.label, paper.value)
        system = situation.system
        if system is None:
            return replace(blank, reason="no system data: its own attempts calibrate it")
        if situation.outlook is None:
            raise ValueError("the lookahead policy needs the outlook (Situation.outlook)")
        if situation.failures >= system.d + 2:
            return replace(blank, choice=OPERATOR, reason="system has no attempt left")
        return decide_lookahead(
            self.settings,
            blank,
            failures=situation.failures,
            system=system,
            outlook=situation.outlook,
            last=situation.last,
            switch_in=situation.switch.switch_in,
            re_engage=situation.switch.re_engage,
            caches=self.caches,
        )


@dataclass(frozen=True)
class PolicyFamily:
    """One kind of policy: how its names are written (`form`, for help and
    errors), whether a name takes a variant after a colon (`variant`:
    "no", "may" or "must"), whether it decides on the models (so the system
    model needs calibration data before it ever hands a task over), and how
    one is made from its name and the mission's prices and take-back c.
    `fixed`: a baseline whose choice is a rule (the evaluation's fixed
    policies); `swept`: the names a sweep runs by default (none: its form);
    `pattern`: its names as a regular expression, for the JSON Schema (None:
    its form is its one name); `variant_help`: what its variant is, for the
    error of a name without the variant it must have."""

    form: str
    variant: str
    reads_models: bool
    make: Callable[[str, Prices | None, float], Policy]
    fixed: bool = False
    swept: tuple[str, ...] = ()
    pattern: str | None = None
    variant_help: str = ""


def _threshold(name: str) -> Policy:
    k = name.removeprefix("threshold:")
    if not (k.isascii() and k.isdigit()):
        raise ValueError(f"policy {name!r}: K in threshold:K must be a whole number >= 0")
    return FixedPolicy(name, int(k))


_PART = "no-(" + "|".join(PARTS) + ")"  # a lookahead setting, `no-practice` ...


# The one registry: every policy's name, its variants and what it needs
# follow from its family (the part of the name before any colon). The
# command line's help, the errors and their did-you-mean, the JSON Schema,
# the calibration warnings (`reads_models`), a sweep's default policies and
# the evaluation's fixed baselines read it; tests/arbitration/test_policies.py
# holds the docs to it.
FAMILIES: dict[str, PolicyFamily] = {
    "principled": PolicyFamily("principled", "no", True,
                               lambda n, p, c: ModelPolicy("principled")),
    "lookahead": PolicyFamily("lookahead[:no-PART+...]", "may", True,
                              lambda n, p, c: LookaheadPolicy(n), swept=("lookahead",),
                              pattern=f"^lookahead(:{_PART}(\\+{_PART})*)?$"),
    "full": PolicyFamily("full", "no", True,
                         lambda n, p, c: ModelPolicy("full", p or UNIT_PRICES, c, full=True)),
    "autonomous": PolicyFamily("autonomous", "no", False,
                               lambda n, p, c: FixedPolicy("autonomous", None), fixed=True),
    "operator": PolicyFamily("operator", "no", False, lambda n, p, c: FixedPolicy("operator", 0),
                             fixed=True),
    "threshold": PolicyFamily("threshold:K", "must", False, lambda n, p, c: _threshold(n),
                              fixed=True, swept=("threshold:1", "threshold:2", "threshold:3"),
                              pattern="^threshold:[0-9]+$",
                              variant_help="K a whole number (the operator is asked after "
                                           "K autonomous failures)"),
    "oracle": PolicyFamily("oracle", "no", False, lambda n, p, c: OraclePolicy()),
}  # fmt: skip


def policy_names() -> tuple[str, ...]:
    """Every family's form, in the registry's order (help and errors)."""
    return tuple(family.form for family in FAMILIES.values())


def swept_policies() -> tuple[str, ...]:
    """The policies a sweep runs unless told otherwise."""
    return tuple(n for family in FAMILIES.values() for n in family.swept or (family.form,))


def _family(name: str) -> PolicyFamily | None:
    base, colon, _ = name.partition(":")
    family = FAMILIES.get(base)
    if family is None or (colon and family.variant == "no") or (
            not colon and family.variant == "must"):
        return None
    return family


def get_policy(name: str, prices: Prices | None = None, take_back: float = math.inf) -> Policy:
    """The policy called `name`. `prices` and `take_back` (c) are the
    mission's settings; only `full` uses them (`principled` is the paper's
    implemented model, whose prices and c are fixed)."""
    if not isinstance(name, str):
        raise ValueError(f"policy name must be a string, got {name!r}")
    if not name.strip():  # `--policy ""` ran the mission's own policy
        raise ValueError(f"the policy name is empty; valid policies: {', '.join(policy_names())}")
    family = _family(name)
    if family is None:
        raise ValueError(_not_a_policy(name))
    return family.make(name, prices, take_back)


def _not_a_policy(name: str) -> str:
    """Why `name` is no policy: a family's name without the variant it must
    have (`threshold`) or with one it takes none of (`full:2`) is said so,
    not suggested back; else it is unknown, with the nearest name."""
    base, colon, _ = name.partition(":")
    family = FAMILIES.get(base)
    if family is not None and not colon:
        placeholder = family.form.partition(":")[2]
        help_ = f", {family.variant_help}" if family.variant_help else ""
        return f"policy {name!r} needs its {placeholder}: write {family.form}{help_}"
    if family is not None:
        return f"policy {base!r} takes no variant: write {base}"
    return (f"unknown policy {name!r}; valid policies: {', '.join(policy_names())}"
            f"{checks.did_you_mean(name, FAMILIES)}")


def reads_models(name: str) -> bool:
    """Does the policy called `name` (any variant) decide on the models?
    False for a name that is no policy (validation reports it)."""
    family = _family(name)
    return family is not None and family.reads_models


def is_fixed(name: str) -> bool:
    """Is the policy called `name` a fixed baseline, a rule that does not
    weigh the models? False for a name that is no policy."""
    family = _family(name)
    return family is not None and family.fixed

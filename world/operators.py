"""Simulated operators: ground-truth learning curves, noise, slips, attention.

A profile (``OperatorProfile``; ``parse_operator_profiles`` validates the
plain data of a profile file, such as the bundled ``missions/operators.yaml``
that ``trees.profiles`` reads) gives, per skill, a learning curve from one of
three families, so the paper's log predictor is tested against curves it does
not share:

- ``log``:         t(k) = max(floor, a*ln(k) + b)
- ``power``:       t(k) = asymptote + (first - asymptote) * k**(-rate)
- ``exponential``: t(k) = asymptote + (first - asymptote) * exp(-rate*(k-1))

with ``k`` = 1, 2, ... the operator's trial index of that skill. A
``SimulatedOperator`` draws (from the attempt's own generator) each
teleoperated attempt's target duration as
curve(k) times lognormal noise of mean 1, and with the profile's small
``failure_rate`` a slip: a gross error of placement that the physics then
turns into a failure. Its learning advances when a trial is completed: the
world calls ``complete_trial(skill)`` when a teleoperated attempt succeeds.

An optional ``fatigue`` setting makes times inflate with recent work and
recover with rest: every target duration is multiplied by 1 + alpha*W, with W
the share of the recent past spent teleoperating, exponentially discounted
with the setting's time constant (0 rested, toward 1 after working without a
break). The operator reads the simulated time from a clock the run attaches
(``attach_clock``); without one, or without the setting, times are as before.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from world.actions import ACTIONS, AGENTS, SYSTEM, TIME_EPS
from world.interface import ACCEPT

if TYPE_CHECKING:  # pragma: no cover
    from world.interface import OutcomeLike, RunLike, TaskOffer, WorldLike


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class LogCurve(_Model):
    family: Literal["log"]
    a: float = Field(le=0, description="slope per ln(trial); <= 0, operators learn", ge=-1e5)
    b: float = Field(gt=0, description="first-trial time, s", le=1e5)
    floor: float = Field(gt=0, description="the curve never goes below this, s", le=1e5)

    def __call__(self, k: int) -> float:
        return max(self.floor, self.a * math.log(k) + self.b)

    @property
    def infimum(self) -> float:
        return self.floor if self.a < 0 else max(self.floor, self.b)


class _AsymptoticCurve(_Model):
    """A curve that falls from `first` at trial 1 towards `asymptote`."""

    first: float = Field(gt=0, le=1e5)
    asymptote: float = Field(gt=0, le=1e5)
    rate: float = Field(gt=0, le=100)

    @model_validator(mode="after")
    def _order(self):
        if self.asymptote > self.first:
            raise ValueError("asymptote must not exceed first")
        return self

    def __call__(self, k: int) -> float:
        return self.asymptote + (self.first - self.asymptote) * self._decay(k)

    @property
    def infimum(self) -> float:
        return self.asymptote

    def _decay(self, k: int) -> float:
        """The share of (first - asymptote) left at trial ``k``: 1 at k = 1, falling."""
        raise NotImplementedError


class PowerCurve(_AsymptoticCurve):
    family: Literal["power"]

    def _decay(self, k: int) -> float:
        return k ** (-self.rate)


class ExponentialCurve(_AsymptoticCurve):
    family: Literal["exponential"]

    def _decay(self, k: int) -> float:
        return math.exp(-self.rate * (k - 1))


Curve = Annotated[LogCurve | PowerCurve | ExponentialCurve, Field(discriminator="family")]
CURVES: dict[str, type[_Model]] = {  # by family
    "log": LogCurve,
    "power": PowerCurve,
    "exponential": ExponentialCurve,
}


class SkillProfile(_Model):
    curve: Curve
    noise: float | None = Field(None, ge=0, le=2, description="lognormal sd; None: profile's")
    failure_rate: float | None = Field(None, ge=0, lt=1)


class FatigueProfile(_Model):
    """Ground-truth fatigue: times times 1 + alpha*W (W: recent work)."""

    alpha: float = Field(gt=0, le=100, description="slowdown at W = 1 (working without a break)")
    time_constant: float = Field(
        300.0, gt=0, le=1e5, description="s over which work is forgotten: rest recovers"
    )


class OperatorProfile(_Model):
    """One simulated operator. ``skills`` is keyed by agent, then action."""

    description: str = ""
    noise: float = Field(0.2, ge=0, le=2, description="trial-to-trial lognormal sd")
    failure_rate: float = Field(0.03, ge=0, lt=1, description="chance of a slip per attempt")
    drop_rate: float = Field(
        0.0, ge=0, lt=1, description="chance a teleoperated dock drops the beam (a repair)"
    )
    precision: float = Field(0.003, gt=0, description="placement sd when teleoperating, m", le=1)
    hand_mass: float = Field(
        5.0, ge=0.01, description="effective mass of the arm under teleoperation, kg", le=1000
    )
    notice_delay: float | None = Field(
        10.0,
        ge=0,
        le=3600,
        description="s until a watching operator notices a stuck crane; null: never",
    )
    takeover_rate: float = Field(
        0.0, ge=0, description="human-initiated takeovers per minute of watching", le=60
    )
    switch_in_time: float = Field(
        5.0, ge=0, description="s to take over an agent the system had: situational "
        "awareness, grabbing the interface", le=3600
    )
    fatigue: FatigueProfile | None = Field(None, description="null: never tires")
    skills: dict[str, dict[str, SkillProfile]]

    def skill(self, skill: str) -> SkillProfile:
        """The profile of ``skill`` ('agent.action'); KeyError naming it if absent."""
        agent, _, action = skill.partition(".")
        try:
            return self.skills[agent][action]
        except KeyError:
            raise KeyError(f"operator profile has no skill {skill!r}") from None


@dataclass(frozen=True)
class ProfileIssue:
    """One problem of profile data, where it stands in the data: ``at_key``
    when the key at ``path`` is what is wrong (an unknown one), not its value.
    ``choices``, when a word is not one of them (an unknown key, a curve's
    family): what it may be, ``given`` the word, for a reader to say so."""

    path: tuple[str | int, ...]
    message: str
    at_key: bool = False
    choices: tuple[str, ...] = ()
    given: str = ""

    def __str__(self) -> str:
        return f"{dotted(self.path)}: {self.message}"


def shown(part: object) -> str:
    """A key as written, or escaped if printing it would not show it."""
    return str(part) if str(part).isprintable() and str(part) else ascii(part)


def dotted(path: tuple[str | int, ...]) -> str:
    """`novice.skills.crane` for a path in profile data."""
    return ".".join(map(shown, path)) or "(top level)"


OPERATOR_NAME_CHARS = 64


def operator_name_problem(name: str) -> str | None:
    """Why `name` cannot name an operator, or None. The logs write an
    attempt's `by` as the operator's name or `system` (the robot), so
    `system` would read as the robot's attempt; an empty name names no one;
    a control character (a terminal escape) would be printed raw by every
    command that shows the name. One rule for profiles and the console."""
    if not name.strip():
        return "an operator's name must not be empty"
    if len(name) > OPERATOR_NAME_CHARS:
        return f"an operator's name is at most {OPERATOR_NAME_CHARS} characters"
    if not name.isprintable():
        return "an operator's name must not hold control characters"
    if name.strip() == SYSTEM:
        return f"'{SYSTEM}' names the robot in the logs: give the operator another name"
    return None


class ProfileError(ValueError):
    """Profile data that is refused: every ``issues``, and ``errors`` the same
    as 'dotted.path: message' strings."""

    def __init__(self, issues: list[ProfileIssue], source: str = "") -> None:
        self.issues = issues
        self.errors = [str(issue) for issue in issues]
        head = f"{source}: " if source else ""
        super().__init__(head + "; ".join(self.errors))


_MESSAGES = {
    "greater_than": "must be > {gt}",
    "greater_than_equal": "must be >= {ge}",
    "less_than": "must be < {lt}",
    "less_than_equal": "must be <= {le}",
    "missing": "field required",
    "extra_forbidden": "unknown field",
    "union_tag_not_found": f"field required (one of {', '.join(CURVES)})",
    "model_type": "must be a mapping",
    "model_attributes_type": "must be a mapping",
    "dict_type": "must be a mapping",
}


def _issues(prefix: str, exc: ValidationError) -> list[ProfileIssue]:
    out = []
    for err in exc.errors():
        loc = tuple(err["loc"])
        path = (prefix, *_data_path(loc))
        if err["type"] == "extra_forbidden":
            keys = _keys_at(loc[:-1])
            out.append(ProfileIssue(path, "unknown field", True, keys, str(loc[-1])))
        elif err["type"] == "union_tag_invalid":  # a curve's family
            family = err["input"]["family"]
            message = f"{family!r} is not one of {', '.join(CURVES)}"
            out.append(ProfileIssue((*path, "family"), message, False, tuple(CURVES), str(family)))
        elif err["type"] == "union_tag_not_found":
            out.append(ProfileIssue((*path, "family"), _message(err)))
        else:
            out.append(ProfileIssue(path, _message(err)))
    return out


def _message(err: Mapping[str, Any]) -> str:
    template = _MESSAGES.get(err["type"])
    ctx = {k: (f"{v:g}" if isinstance(v, float) else v) for k, v in (err.get("ctx") or {}).items()}
    if template is not None:
        try:
            return template.format(**ctx)
        except (KeyError, IndexError):
            pass
    return err["msg"].removeprefix("Value error, ")


def _data_path(loc: tuple[str | int, ...]) -> tuple[str | int, ...]:
    """A pydantic location as a path in the data: without the family tag
    it puts after a skill's curve."""
    match loc:
        case ("skills", agent, action, "curve", family, *rest) if family in CURVES:
            return ("skills", agent, action, "curve", *rest)
    return loc


def _keys_at(loc: tuple[str | int, ...]) -> tuple[str, ...]:
    """The keys the mapping at pydantic location `loc` of a profile may have."""
    match loc:
        case ():
            model: type[BaseModel] = OperatorProfile
        case ("fatigue",):
            model = FatigueProfile
        case ("skills", _, _):
            model = SkillProfile
        case ("skills", _, _, "curve", str(family)) if family in CURVES:
            model = CURVES[family]
        case _:
            return ()
    return tuple(model.model_fields)


def _skill_issues(name: str, skills: dict[Any, Any]) -> list[ProfileIssue]:
    """The agents and actions of a profile's `skills` the world has not."""
    issues = []
    for agent, actions in skills.items():
        where = (name, "skills", agent)
        if agent not in AGENTS:
            message = f"unknown agent (known: {', '.join(AGENTS)})"
            issues.append(ProfileIssue(where, message, True, AGENTS, str(agent)))
        elif not isinstance(actions, dict):
            issues.append(ProfileIssue(where, "must be a mapping of action -> skill"))
        else:
            known = tuple(spec.action for spec in ACTIONS.values() if spec.agent == agent)
            message = f"unknown skill (known: {', '.join(ACTIONS)})"
            issues.extend(ProfileIssue((*where, action), message, True, known, str(action))
                          for action in actions if action not in known)  # fmt: skip
    return issues


def parse_operator_profiles(data: Any, source: str = "") -> dict[str, OperatorProfile]:
    """Validate already-parsed YAML data: a mapping name -> profile."""
    if not isinstance(data, dict) or not data:
        raise ProfileError([ProfileIssue((), "must be a mapping of operator name -> profile")],
                           source)
    issues: list[ProfileIssue] = []
    profiles: dict[str, OperatorProfile] = {}
    for name, raw in data.items():
        if not isinstance(name, str):
            issues.append(ProfileIssue((name,), "operator names must be strings", at_key=True))
            continue
        problem = operator_name_problem(name)
        if problem:
            issues.append(ProfileIssue((name,), problem, at_key=True))
            continue
        if isinstance(raw, dict) and isinstance(raw.get("skills"), dict):
            issues.extend(_skill_issues(name, raw["skills"]))
        try:
            profiles[name] = OperatorProfile.model_validate(raw)
        except ValidationError as exc:
            issues.extend(_issues(name, exc))
    if issues:
        raise ProfileError(issues, source)
    return profiles


class SimulatedOperator:
    """An operator who learns: per-skill trial counts; noise and slips drawn from
    the generator of each attempt (the world's substreams), so the same attempt
    of the same task draws the same, whichever policy led there."""

    def __init__(self, profile: OperatorProfile, name: str) -> None:
        self.profile = profile
        self.name = name
        self._trials: dict[str, int] = {}
        self._whim_at: dict[int, float] = {}
        self._clock: Callable[[], float] | None = None
        self._work = 0.0  # W at self._work_at
        self._work_at = 0.0

    def __repr__(self) -> str:
        return f"<SimulatedOperator {self.name} trials={self._trials}>"

    # -- the operator interface (world.interface.OperatorLike) ---------------
    def offer(self, offer: TaskOffer) -> None:
        """A simulated operator takes every task they are handed, at once."""

    def reply(self, node: str) -> str | None:
        return ACCEPT

    def withdraw(self, node: str) -> None:
        pass

    def decline_reason(self, node: str) -> str | None:
        return None  # a simulated operator's decline is always their own

    def start(self, world: WorldLike[Any], skill: str, params: dict[str, Any]) -> RunLike:
        """A teleoperated attempt: the skill's controller at this operator's
        pace and precision (world.skills)."""
        return world.start(skill, params, operator=self)

    def ended(self, node: str, outcome: OutcomeLike, result: str, detail: str) -> None:
        pass

    # -- learning ----------------------------------------------------------
    def trials_done(self, skill: str) -> int:
        """Trials of ``skill`` this operator has completed (R_h = j)."""
        return self._trials.get(skill, 0)

    def complete_trial(self, skill: str) -> None:
        """One more completed trial of ``skill`` (the world calls this on success)."""
        self.profile.skill(skill)  # refuses a skill the profile lacks
        self._trials[skill] = self._trials.get(skill, 0) + 1

    def set_trials_done(self, skill: str, n: int) -> None:
        """Restore past practice (e.g. from the model store): ``n`` completed trials."""
        self.profile.skill(skill)
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ValueError(f"trials done must be a non-negative int, got {n!r}")
        self._trials[skill] = n

    def curve_time(self, skill: str, k: int) -> float:
        """The ground-truth curve value for trial index ``k`` (1-based)."""
        if k < 1:
            raise ValueError("trial index k starts at 1")
        return float(self.profile.skill(skill).curve(k))

    def true_expected_time(self, skill: str) -> float:
        """Ground truth: the expected duration of this operator's next trial of ``skill``.

        The noise has mean 1, so this is the curve at the next trial index. It is
        the time of a successful attempt (the oracle's truth of a whole trial
        is simulated: ``World.true_operator_trial_time``). Fatigue, if the
        profile has it, inflates it.
        """
        time = self.curve_time(skill, self.trials_done(skill) + 1)
        return time if self.profile.fatigue is None else time * self.fatigue_factor()

    def noise(self, skill: str) -> float:
        s = self.profile.skill(skill).noise
        return self.profile.noise if s is None else s

    def failure_rate(self, skill: str) -> float:
        s = self.profile.skill(skill).failure_rate
        return self.profile.failure_rate if s is None else s

    # -- fatigue ---------------------------------------------------------
    def attach_clock(self, clock: Callable[[], float]) -> None:
        """The simulated clock fatigue reads (the run's world's ``now``)."""
        self._clock = clock

    @property
    def clocked(self) -> bool:
        return self._clock is not None

    def __getstate__(self) -> dict[str, Any]:
        """A copy (the oracle's truth simulations pickle the operator) reads
        no clock until its world attaches one: the clock is the run's."""
        state = dict(self.__dict__)
        state["_clock"] = None
        return state

    def recent_work(self) -> float:
        """W now: the discounted share of the recent past spent working."""
        fatigue = self.profile.fatigue
        if fatigue is None or self._clock is None:
            return 0.0
        rest = max(0.0, self._clock() - self._work_at)
        return self._work * math.exp(-rest / fatigue.time_constant)

    def fatigue_factor(self) -> float:
        """1 + alpha*W: what fatigue multiplies the next attempt's time by."""
        fatigue = self.profile.fatigue
        return 1.0 if fatigue is None else 1.0 + fatigue.alpha * self.recent_work()

    def _worked(self, seconds: float) -> None:
        fatigue = self.profile.fatigue
        if fatigue is None or self._clock is None:
            return
        keep = math.exp(-seconds / fatigue.time_constant)
        self._work = self.recent_work() * keep + (1.0 - keep)
        self._work_at = self._clock() + seconds

    # -- one attempt -------------------------------------------------------
    def draw_attempt(self, skill: str, rng: np.random.Generator) -> tuple[float, bool]:
        """(target duration in s, slip?) for the next teleoperated attempt, drawn
        from ``rng`` (the attempt's own generator)."""
        base = self.true_expected_time(skill)
        factor = self.pace_factor(skill, rng)
        slip = bool(rng.random() < self.failure_rate(skill))
        self._worked(base * factor)
        return base * factor, slip

    def pace_factor(self, skill: str, rng: np.random.Generator) -> float:
        """The noise of one attempt's pace (lognormal, mean 1): the first
        draw of the attempt's generator (``world.floors`` relies on that)."""
        sd = self.noise(skill)
        return math.exp(rng.normal(-0.5 * sd * sd, sd)) if sd > 0 else 1.0

    def fastest_curve_time(self, skill: str) -> float:
        """The curve's infimum over all trials: no practice goes below it."""
        return self.profile.skill(skill).curve.infimum

    def placement_error(self, rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
        """A 2-D placement error (m) at the operator's precision times ``scale``."""
        return rng.normal(0.0, self.profile.precision * scale, size=2)

    # -- attention -----------------------------------------------------------
    def notices(
        self,
        world: WorldLike[Any],
        skill: str | None = None,
        params: Mapping[str, Any] | None = None,
    ) -> bool:
        """Has this operator, watching, noticed an anomaly by now (one that concerns
        an attempt of ``skill`` with ``params``, when given)?"""
        delay = self.profile.notice_delay
        if delay is None:
            return False
        for anomaly in world.observable_anomalies():
            if skill is not None and not anomaly.concerns(skill, params or {}):
                continue
            if world.now - anomaly.since >= delay - TIME_EPS:
                return True
        return False

    def wants_control(self, run: RunLike, world: WorldLike[Any]) -> bool:
        """Human-initiated change: True once the operator watching autonomous ``run``
        has noticed a problem that concerns it (a stuck crane, after the notice
        delay) or on their own whim (a seeded time per run from ``takeover_rate``)."""
        if run.operator is not None or run.done:
            return False
        if self.notices(world, run.skill, run.params):
            return True
        rate = self.profile.takeover_rate
        if rate <= 0:
            return False
        if run.run_id not in self._whim_at:
            whim = float(run.watch_rng.exponential(60.0 / rate))
            self._whim_at[run.run_id] = run.t_start + whim
        return world.now >= self._whim_at[run.run_id]


def make_operator(name: str, profiles: dict[str, OperatorProfile]) -> SimulatedOperator:
    """Convenience: the named profile's operator (the world draws for them)."""
    if name not in profiles:
        raise KeyError(f"no operator profile {name!r} (have: {', '.join(profiles)})")
    return SimulatedOperator(profiles[name], name)

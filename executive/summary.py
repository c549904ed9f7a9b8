"""The run's summary: an observer of the event stream that counts what
happened, and prints it for a person."""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any

from arbitration.cost import DecisionKind, Prices
from arbitration.performer import Performer
from executive.text_table import Column, text_table
from trees.events import (
    AttemptEvent,
    DecisionEvent,
    EndEvent,
    Event,
    GiveUpEvent,
    HeaderEvent,
    RepairEvent,
    StalledEvent,
    StatusEvent,
)

# the summary's table of skills: (title, least width, right-aligned)
SKILL_COLUMNS: tuple[Column, ...] = (
    ("skill", 22, False), ("by system", 9, True), ("by operator", 11, True),
    ("failures", 8, True), ("aborted", 7, True), ("catastrophic", 12, True),
)  # fmt: skip

# the status of a log without its end event (cut off, or still being written)
NO_END = "not ended (the log stops early)"

@dataclass
class SkillCounts:
    completed_by: dict[Performer, int] = field(default_factory=lambda: defaultdict(int))
    failures: int = 0  # attempts that ran to their end and failed, catastrophic ones too
    aborted: int = 0  # attempts cut short: a takeover, a take-back, a lost console
    catastrophic: int = 0


class Summary:
    """Counts decisions, attempts and who completed each task."""

    def __init__(self, prices: Prices | None = None):
        self.prices = prices
        self.skills: dict[str, SkillCounts] = defaultdict(SkillCounts)
        self.requests = 0  # the system asked the operator
        self.takeovers = 0  # the operator took control
        self.take_backs = 0  # the system took control back after c*N
        self.attempts = 0
        self.time: dict[Performer, float] = {p: 0.0 for p in Performer}
        # catastrophic failures by performer: what the prices' `repair` is paid for
        self.repairs: dict[Performer, int] = {p: 0 for p in Performer}
        self.mended: list[RepairEvent] = []  # every repair the log holds, priced or not
        self.end: EndEvent | None = None
        self.header: HeaderEvent | None = None
        self.gave_up: GiveUpEvent | None = None  # the first task that reached the attempt limit
        self.stalled: StalledEvent | None = None
        self._last_failure: dict[str, AttemptEvent] = {}  # node -> its last failed attempt
        self._failed_at: dict[str, float] = {}  # node -> when it last turned FAILURE
        self.last_t = 0.0  # the simulated time of the latest event seen

    def callback(self, event: Event) -> None:
        t = getattr(event, "t_end", getattr(event, "t", None))
        if isinstance(t, float | int):
            self.last_t = max(self.last_t, float(t))
        if isinstance(event, AttemptEvent):
            self._attempt(event)
        elif isinstance(event, DecisionEvent):
            decision = event.decision
            if decision.kind is DecisionKind.POLICY and decision.choice is Performer.OPERATOR:
                self.requests += 1
            elif decision.kind is DecisionKind.TAKEOVER:
                self.takeovers += 1
            elif decision.kind is DecisionKind.TAKE_BACK:
                self.take_backs += 1
        elif isinstance(event, RepairEvent):
            self.mended.append(event)
        elif isinstance(event, HeaderEvent):
            self.header = event
        elif isinstance(event, GiveUpEvent):
            self.gave_up = self.gave_up or event
        elif isinstance(event, StalledEvent):
            self.stalled = event
        elif isinstance(event, StatusEvent):
            if event.to == "FAILURE":
                self._failed_at[event.node] = event.t
        elif isinstance(event, EndEvent):
            self.end = event

    def _attempt(self, event: AttemptEvent) -> None:
        self.attempts += 1
        counts = self.skills[event.task.skill]
        self.time[event.performer] += event.duration
        if event.outcome == "success":
            counts.completed_by[event.performer] += 1
        elif event.outcome == "aborted":
            counts.aborted += 1
        else:
            counts.failures += 1
            self._last_failure[event.task.node] = event
            if event.outcome == "catastrophic":
                counts.catastrophic += 1
                self.repairs[event.performer] += 1

    def flush(self) -> None:
        pass

    @property
    def operator_time(self) -> float:
        return self.time[Performer.OPERATOR]

    @property
    def system_time(self) -> float:
        return self.time[Performer.SYSTEM]

    @property
    def status(self) -> str:
        """The end's status, or NO_END in words for a log that stops early."""
        return self.end.status if self.end is not None else NO_END

    @property
    def sim_time(self) -> float:
        """The end's simulated time, or, before an end, the latest event's."""
        return self.end.sim_time if self.end is not None else self.last_t

    @property
    def catastrophic(self) -> int:
        return sum(self.repairs.values())

    @property
    def failed(self) -> bool:
        """The mission ended and did not succeed (an interrupted run is no
        outcome of the mission)."""
        return self.end is not None and self.end.status == "FAILURE"

    @property
    def cause(self) -> str | None:
        """Why the mission failed, in words, or None if it did not fail: the
        first task that gave up, with the reason its last attempt failed, or
        why the run stalled; for a crashed run, the error."""
        if self.end is not None and self.end.status == "CRASHED":
            return f"the run crashed at t = {self.end.sim_time:.1f} s: {self.end.error}"
        if not self.failed:
            return None
        if self.gave_up is not None:
            task = self.gave_up.task
            text = (
                f"{task.node} ({task.skill}) gave up after {self.gave_up.attempts} attempts "
                f"at t = {self.gave_up.t:.1f} s"
            )
            last = self._last_failure.get(task.node)
            if last is not None:
                text += f"; its last attempt ({last.by}, {last.outcome}): {last.detail}"
            return text
        if self.stalled is not None:
            return f"stalled at t = {self.stalled.t:.1f} s: {self.stalled.reason}"
        return self._failed_node() or "the tree's root failed"

    def _failed_node(self) -> str | None:
        """Where the root's failure began: the deepest node of the chain of
        nodes that failed with it, from the root down (a timeout that fired,
        a condition that did not hold), with its kind; None without the
        tree."""
        if self.header is None or self.end is None:
            return None
        kinds = {n["id"]: n["kind"] for n in self.header.tree}
        children: dict[str | None, list[str]] = defaultdict(list)
        for n in self.header.tree:
            children[n["parent"]].append(n["id"])
        t = self.end.sim_time
        chain = [c for c in children[None] if self._failed_at.get(c) == t]
        while chain:
            below = [c for c in children[chain[-1]] if self._failed_at.get(c) == t]
            if not below:
                break
            chain.append(below[0])
        if len(chain) < 2:
            return None
        return f"{chain[-1]} ({kinds[chain[-1]]}) failed at t = {t:.1f} s"

    def spent_cost(self) -> float | None:
        """Eq 1's prices applied to what the run spent (time and repairs)."""
        if self.prices is None:
            return None
        operator, system = Performer.OPERATOR, Performer.SYSTEM
        return self.prices.of_operator(
            self.time[operator], self.repairs[operator]
        ) + self.prices.of_system(self.time[system], self.repairs[system])

    def failure_cost(self) -> float | None:
        """The price of a failed mission if this one failed, else 0."""
        return None if self.prices is None else self.prices.of_outcome(self.failed)

    def cost(self) -> float | None:
        """The run's cost: what it spent, plus the failure price if the mission failed."""
        spent, failure = self.spent_cost(), self.failure_cost()
        return None if spent is None or failure is None else spent + failure

    def to_json(self) -> dict[str, Any]:
        """What `text()` says, as one object (`executive run --json`)."""
        h, e = self.header, self.end
        skills = {
            skill: {
                "by_system": c.completed_by[Performer.SYSTEM],
                "by_operator": c.completed_by[Performer.OPERATOR],
                "failures": c.failures,
                "aborted": c.aborted,
                "catastrophic": c.catastrophic,
            }
            for skill, c in sorted(self.skills.items())
        }
        return {
            "mission": h and h.mission, "seed": h and h.seed, "policy": h and h.policy,
            "operator": h and h.operator, "status": e and e.status,
            "sim_time": self.sim_time, "operator_time": self.operator_time,
            "system_time": self.system_time, "requests": self.requests,
            "takeovers": self.takeovers, "take_backs": self.take_backs,
            "attempts": self.attempts, "repairs": len(self.mended),
            "repair_time": math.fsum(r.duration for r in self.mended),
            "catastrophic": self.catastrophic, "cause": self.cause, "skills": skills,
            "cost": self.cost(), "failure_cost": self.failure_cost(),
        }  # fmt: skip

    def text(self) -> str:
        h = self.header
        lines = [
            f"mission {h and h.mission}  seed {h and h.seed}  policy {h and h.policy}  "
            f"operator {h and h.operator}",
            f"status {self.status}  sim time {self.sim_time:.1f} s  "
            f"operator time {self.operator_time:.1f} s",
            f"requests {self.requests}  operator takeovers {self.takeovers}  "
            f"take-backs {self.take_backs}  attempts {self.attempts}  "
            f"repairs {len(self.mended)} ({math.fsum(r.duration for r in self.mended):.1f} s)",
            *([f"cause {self.cause}"] if self.cause else []),
            "",
            text_table(SKILL_COLUMNS, (
                (skill, str(c.completed_by[Performer.SYSTEM]),
                 str(c.completed_by[Performer.OPERATOR]), str(c.failures), str(c.aborted),
                 str(c.catastrophic))
                for skill, c in sorted(self.skills.items())
            )),
        ]  # fmt: skip
        cost, failure = self.cost(), self.failure_cost()
        if cost is not None:
            failed = f", failed mission {failure:.1f}" if failure else ""
            lines += [
                "",
                f"cost {cost:.1f} (operator {self.operator_time:.1f} s, "
                f"system {self.system_time:.1f} s, catastrophic failures {self.catastrophic}"
                f"{failed})",
            ]
        return "\n".join(lines)

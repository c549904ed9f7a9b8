"""A person at the controls: the operator interface (``OperatorLike``) for
someone who drives the agents themselves, as the console's user does.

``Person`` is offered tasks and answers them (``answer``), asks to take
over a robot's run (``request_takeover``), and drives the agent of their
attempt through ``Controls``: the velocities of one agent, held until the
next command, and named actions, each taken once. Their attempts are the
world's driven runs (``world.driven``): the motion comes from these
commands, success or failure from the same physics and geometry checks as
any attempt, and their duration from the person's clock (the process's
monotonic clock, never a browser's).

Everything here is called from the thread that runs the mission; whoever
relays a person's commands (the console's server) hands them over to that
thread first.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from world.interface import ACCEPT, DECLINE, TaskOffer

if TYPE_CHECKING:  # pragma: no cover
    from world.interface import OutcomeLike, RunLike, WorldLike

# Why an offer was declined with no one at the controls (the decline's reason).
LEFT = "the operator's console disconnected"
# Why an open offer closed when the tree stopped its task (a timeout, a parallel that ended).
STOPPED = "the task was stopped"
# Why an action is refused while the world mends what it mends first (a stuck crane).
MENDING = "wait: the world mends first, then your controls move"


def unanswered(seconds: float) -> str:
    """Why an offer was declined that the person left unanswered for `seconds`."""
    return f"no answer within {seconds:.15g} s"


# The actions a person takes in each skill's attempt (the console's `act`).
ACTS: dict[str, tuple[str, ...]] = {
    "manipulator.grasp": ("grip",),
    "eye.acquire": ("acquire",),
    "crane.brace": ("clamp",),
    "crane.release": ("release",),
    "manipulator.dock": ("insert",),
    "manipulator.release": ("release",),
    "manipulator.move": (),
}


@dataclass
class Controls:
    """What the person commands now: one agent's velocities (m/s, m/s,
    rad/s in the world's frame) and the actions not yet taken."""

    velocity: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    actions: list[str] = field(default_factory=list)

    def drive(self, agent: str, vx: float, vy: float, w: float) -> None:
        for value in (vx, vy, w):
            if not math.isfinite(value):
                raise ValueError("velocities must be finite numbers")
        self.velocity[agent] = (float(vx), float(vy), float(w))

    def of(self, agent: str) -> tuple[float, float, float]:
        return self.velocity.get(agent, (0.0, 0.0, 0.0))

    def take(self, name: str) -> bool:
        """Has the person asked for action `name` (taken now if so)?"""
        if name in self.actions:
            self.actions.remove(name)
            return True
        return False

    def clear(self) -> None:
        self.velocity.clear()
        self.actions.clear()


Listener = Callable[[str, dict[str, Any]], None]  # (op, message body)


class Person:
    """A person at the console, as the tree's operator."""

    def __init__(
        self,
        name: str,
        clock: Callable[[], float] = time.monotonic,
        answer_within: float | None = None,
    ) -> None:
        """`answer_within`: seconds of `clock` after which an offer the
        person may decline and has not answered is declined for them (the
        robots go on); None: it waits for their answer."""
        if answer_within is not None and not (math.isfinite(answer_within) and answer_within > 0):
            raise ValueError(f"answer_within must be a positive number of seconds, "
                             f"got {answer_within!r}")  # fmt: skip
        self.name = name
        self.clock = clock  # the person's attempts are timed on it
        self.answer_within = answer_within
        self.controls = Controls()
        self.connected = False  # is someone at the controls (a driving console)?
        self.listener: Listener | None = None  # told of offers, closed offers and results
        self.offers: dict[str, TaskOffer] = {}  # by node, until answered or withdrawn
        # each open offer's number (one more for each offer made) and when it was made
        self._opened: dict[str, tuple[int, float]] = {}
        self._offers_made = 0
        self._replies: dict[str, str] = {}
        # offers declined for the person (no one at the controls, no answer in
        # time), with why
        self._declined_for: dict[str, str] = {}
        self._takeover_run: int | None = None  # the robot's run the person asked for
        self._trials: dict[str, int] = {}
        self.run: RunLike | None = None  # the person's attempt, while it runs
        self.node: str | None = None  # the node of the task they have

    def _tell(self, op: str, body: dict[str, Any]) -> None:
        if self.listener is not None:
            self.listener(op, body)

    # -- the operator interface ------------------------------------------
    def offer(self, offer: TaskOffer) -> None:
        self._replies.pop(offer.node, None)
        self._declined_for.pop(offer.node, None)
        if offer.asked:  # they took it over: taken at once
            self._takeover_run = None
            self._replies[offer.node] = ACCEPT
            return
        self.offers[offer.node] = offer
        self._offers_made += 1
        self._opened[offer.node] = (self._offers_made, self.clock())
        self._tell("offer", self.offer_body(offer))

    def offer_body(self, offer: TaskOffer) -> dict[str, Any]:
        """An open offer as the console shows it (docs/console.md): the task,
        the decision's reason, whether it may be declined, its number, the
        seconds the person has to answer it (None: no limit, or they may
        not decline it) and has waited so far."""
        number, opened = self._opened[offer.node]
        within = self.answer_within if offer.may_decline else None
        return {"node": offer.node, "agent": offer.agent, "skill": offer.skill,
                "params": dict(offer.params), "reason": offer.reason,
                "may_decline": offer.may_decline, "id": number, "answer_within": within,
                "waited": round(max(0.0, self.clock() - opened), 3)}  # fmt: skip

    def reply(self, node: str) -> str | None:
        self._declined_for.pop(node, None)  # said again at each asking
        reply = self._replies.get(node)
        offer = self.offers.get(node)
        if reply is not None or offer is None or not offer.may_decline:
            return reply
        # the person has not answered an offer they may decline
        if not self.connected:
            self._declined_for[node] = LEFT  # no one at the controls: the system goes on
        elif self.answer_within is not None and \
                self.clock() - self._opened[node][1] >= self.answer_within:  # fmt: skip
            self._declined_for[node] = unanswered(self.answer_within)
        return DECLINE if node in self._declined_for else None

    def decline_reason(self, node: str) -> str | None:
        """Why `node`'s offer was declined, if not by the person's own N."""
        return self._declined_for.get(node)

    def withdraw(self, node: str) -> None:
        offer = self.offers.get(node)
        if offer is not None:  # closed with no answer of the person's: say why
            why = self._declined_for.get(node)
            self._tell("closed", {"node": node, "skill": offer.skill,
                                  "id": self._opened[node][0], "declined": why is not None,
                                  "reason": why or STOPPED})  # fmt: skip
        self.offers.pop(node, None)
        self._opened.pop(node, None)
        self._replies.pop(node, None)
        self._declined_for.pop(node, None)

    def start(self, world: WorldLike[Any], skill: str, params: dict[str, Any]) -> RunLike:
        from world.core import World

        if not isinstance(world, World):
            raise TypeError("a person drives the Pymunk world's agents")
        self.controls.clear()
        node = next((n for n, r in self._replies.items() if r == ACCEPT), None)
        if node is not None:
            self.withdraw(node)
        self.node = node
        self.run = world.start_driven(skill, params, self)
        return self.run

    def ended(self, node: str, outcome: OutcomeLike, result: str, detail: str) -> None:
        self.run, self.node = None, None
        self.controls.clear()
        self._tell("result", {"node": node, "outcome": result, "detail": detail,
                              "duration": round(outcome.duration - outcome.repair, 3)})  # fmt: skip

    def wants_control(self, run: RunLike, world: WorldLike[Any]) -> bool:
        return not run.done and run.operator is None and run.run_id == self._takeover_run

    def trials_done(self, skill: str) -> int:
        return self._trials.get(skill, 0)

    def set_trials_done(self, skill: str, n: int) -> None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ValueError(f"trials done must be a non-negative int, got {n!r}")
        self._trials[skill] = n

    def complete_trial(self, skill: str) -> None:
        """One more completed trial (the world calls this on a success)."""
        self._trials[skill] = self._trials.get(skill, 0) + 1

    # -- what the person says ----------------------------------------------
    def answer(self, reply: str, node: str | None = None, number: int | None = None) -> str | None:
        """The person's reply to the open offer (of `node`, numbered
        `number`, where given: an offer that has closed, answered or
        declined for them, is never taken for the next); an error's text if
        refused."""
        if not self.offers:
            return "no task is offered to you now"
        if node is None:
            node = next(iter(self.offers))
        offer = self.offers.get(node)
        if offer is None:
            return f"no offer of {node} is open"
        open_number = self._opened[node][0]
        if number is not None and number != open_number:
            return f"offer {number} of {node} is no longer open (offer {open_number} is)"
        if reply == DECLINE and not offer.may_decline:
            return f"{offer.skill} at {node} cannot be declined: it is the operator's"
        del self.offers[node]
        self._opened.pop(node, None)
        self._replies[node] = reply
        return None

    def request_takeover(self, runs: list[RunLike], agent: str | None) -> str | None:
        """Ask for the robot's run of `agent` (the only one, if None); an
        error's text if there is none to take."""
        if self.run is not None:
            return "you have a task already"
        robot = [r for r in runs if r.operator is None and not r.done]
        if agent is not None:
            robot = [r for r in robot if r.skill.partition(".")[0] == agent]
        if not robot:
            return "no robot task to take over" + (f" for {agent}" if agent else "")
        if len(robot) > 1:
            return "more than one robot task runs: say which agent's"
        self._takeover_run = robot[0].run_id  # honoured if the task allows it now
        return None

    def act(self, name: str) -> str | None:
        """A named action for the person's attempt; an error's text if refused."""
        run = self.run
        if run is None or run.done:
            return "you have no task to act in"
        if name not in ACTS[run.skill]:
            allowed = ", ".join(ACTS[run.skill]) or "none: drive it"
            return f"{name!r} is no action of {run.skill} (its actions: {allowed})"
        if getattr(run, "phase", None) == "repair":  # it would be taken the moment that ends
            return MENDING
        self.controls.actions.append(name)
        return None

    def drive(self, agent: str, vx: float, vy: float, w: float) -> str | None:
        """Velocities for the agent of the person's attempt; an error's text if refused."""
        run = self.run
        if run is None or run.done:
            return "you have no task to drive"
        mine = run.skill.partition(".")[0]
        if agent != mine:
            return f"you drive {mine} in this task, not {agent}"
        try:
            self.controls.drive(agent, vx, vy, w)
        except ValueError as exc:
            return str(exc)
        return None

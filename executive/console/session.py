"""A mission at the console: the person is the operator, the page shows it.

`ConsoleRunner` is the session's tree runner (`MissionSession`'s seam):
before each step of the world it applies what the clients said (through
the hub, on this thread only), and after it paces the world (`--speed`
times real time while only the robots work, real time while the person has
a task or an offer) and sends the page its `state` about ten times a
second. The first client to connect drives; the others watch; when the
driver leaves, their attempt is aborted (the world's driven run sees no one
at the controls) and the next watcher drives, told first what ended while
no one drove (the aborted attempt's result, the offers declined for them).

The log and the store rows are those of `executive run`: the same session,
with the person as the operator under their name.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from typing import Any

from arbitration.performer import Performer
from arbitration.store import ModelStore
from executive.console.hub import Hub
from executive.console.picture import Board, state_message, tasks
from executive.console.protocol import error
from executive.run import MissionSession, RunResult, RunSpec
from trees.runtime import TreeRunner
from world import World
from world.interface import ACCEPT, DECLINE, WorldLike
from world.person import Person

PUBLISH_EVERY = 0.1  # s of wall time between two `state` messages
JITTER = 0.01  # s early on the grid a step may end and still publish (the clock's jitter)
UNSEEN = 16  # results and closed offers kept for a driver who missed them
REAL_TIME = 1.0


class ConsoleRunner(TreeRunner):
    """The tree runner of a console session (see the module's docstring)."""

    def __init__(
        self,
        hub: Hub,
        person: Person,
        speed: float = 1.0,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if not speed > 0:
            raise ValueError(f"the speed must be more than 0, got {speed}")
        self.hub, self.person, self.speed = hub, person, speed
        self.clock, self.sleep = clock, sleep
        self.board = Board()
        self.session: MissionSession | None = None
        self.driver: int | None = None
        self.watchers: list[int] = []
        self._origin: tuple[float, float, float] | None = None  # (wall, sim, rate)
        self._next = -float("inf")
        self._curve: dict[str, list[float]] = {}
        self._curve_seen = -1
        self._left = False  # the driver left, and the world has not stepped since
        # results and closed offers the driver did not get (no one drove,
        # or the driver's tab had gone), for the next driver, with the
        # clients that got them; the latest UNSEEN
        self._unseen: deque[tuple[dict[str, Any], frozenset[int]]] = deque(maxlen=UNSEEN)
        self.stopped = False  # interrupted before the mission started: it runs no step
        person.listener = self._told

    # -- the clients ---------------------------------------------------------
    def _told(self, op: str, body: dict[str, Any]) -> None:
        """The person's interface tells them of an offer, a closed offer or a
        result."""
        message = {"op": op, **body}
        got = frozenset(self.hub.broadcast(message))
        if op != "offer" and self.driver not in got:  # an open offer is in every state
            self._unseen.append((message, got))
        self._next = -float("inf")  # and the page's state follows at once

    def _drives(self, client: int) -> None:
        """`client` drives now, told first what ended while no one drove."""
        self.driver = client
        self.person.connected = True
        for message, seen_by in self._unseen:
            if client not in seen_by:
                self.hub.send(client, message)
        self._unseen.clear()
        self._next = -float("inf")

    def pump(self) -> None:
        """Apply what the clients said since the last step."""
        if self.driver is None and self.watchers and not self._left:
            self._drives(self.watchers.pop(0))  # a watcher drives now
        for kind, client, message in self.hub.drain():
            self._arrived(kind, client, message)

    def _arrived(self, kind: str, client: int, message: dict[str, Any] | None) -> None:
        if kind == "connect":
            # the driver left in this batch: their attempt is aborted at the
            # next step, even if they come back at once; only then a new one drives
            if self.driver is None and not self.person.connected and not self._left:
                self._drives(client)
            else:
                self.watchers.append(client)
                self._next = -float("inf")
        elif kind == "disconnect":
            if client == self.driver:
                self.driver = None
                self.person.connected = False  # their attempt ends at the next step
                self._left = True  # and a watcher drives only after it
            elif client in self.watchers:
                self.watchers.remove(client)
        elif message is not None:
            refusal = self._command(client, message)
            if refusal is not None:
                self.hub.send(client, error(refusal, message["op"]))

    def _command(self, client: int, message: dict[str, Any]) -> str | None:
        """Carry out a client's (checked) command; the refusal's text if not."""
        if client != self.driver:
            return "you are watching: another console drives"
        person, op = self.person, message["op"]
        if op in ("accept", "decline"):
            return person.answer(ACCEPT if op == "accept" else DECLINE, message.get("node"),
                                 message.get("offer"))  # fmt: skip
        if op == "drive":
            return person.drive(message["agent"], message["vx"], message["vy"], message["w"])
        if op == "act":
            return person.act(message["action"])
        if op == "take_over":
            if self.session is None:
                return "the mission has not started"
            agent, node = message.get("agent"), message.get("node")
            if node is None:
                runs = list(self.session.world.active)
            else:  # the task the page showed, or nothing: never another that runs now
                refusal, runs = self._robot_run_at(node, agent)
                if refusal is not None:
                    return refusal
            return person.request_takeover(runs, agent)  # type: ignore[arg-type]
        return f"unknown op {op!r}"  # pragma: no cover - parse lets none through

    def _robot_run_at(self, node: str, agent: str | None) -> tuple[str | None, list[Any]]:
        """The robot's running attempt at `node` (of `agent`, if given), or
        the refusal's text: that task no longer runs, or is not the robots'."""
        assert self.session is not None
        task = next((t for t in tasks(self.session.root) if t.node_id == node), None)
        robots = task is not None and task.performer is Performer.SYSTEM
        run = task.autonomous.run if task is not None and robots else None
        if task is None or run is None or run.done:
            return f"take over: no robot task runs at {node} now (nothing was taken over)", []
        if agent is not None and task.plan.agent != agent:
            return f"take over: the task at {node} is {task.plan.agent}'s, not {agent}'s", []
        return None, [run]

    # -- the page's state --------------------------------------------------
    def curve(self) -> dict[str, list[float]]:
        """The person's trial times by skill (the store's, kept until a record)."""
        assert self.session is not None
        store: ModelStore = self.session.runtime.store
        seen = len(self.board.status)
        if seen != self._curve_seen:
            self._curve_seen = seen
            name = self.person.name
            self._curve = {
                skill: [round(t, 3) for t in store.human_history(name, agent, skill).times]
                for agent, skill in sorted({(t.agent, t.skill) for t in self.session.plan.tasks()})
            }
        return self._curve

    def publish(self, force: bool = False) -> None:
        """The page's `state`, when due: on a grid of PUBLISH_EVERY of wall
        time (a step that ends up to JITTER early on it publishes too, so a
        step of 0.1 s at real time publishes each time; one more than a
        period late starts the grid afresh)."""
        now = self.clock()
        if self.session is None or (not force and now < self._next - JITTER):
            return
        late = now - self._next >= PUBLISH_EVERY
        self._next = now + PUBLISH_EVERY if late else self._next + PUBLISH_EVERY
        self._send_state()

    def _send_state(self) -> None:
        assert self.session is not None
        world, root = self.session.world, self.session.root
        common = (world, root, self.person, self.board, self.curve())
        if self.driver is not None:
            self.hub.send(self.driver, state_message(*common, "driver", self.speed))
        for watcher in self.watchers:
            self.hub.send(watcher, state_message(*common, "watcher", self.speed))

    # -- the runner --------------------------------------------------------
    def rate(self) -> float:
        """Simulated seconds per real second now."""
        person = self.person
        return REAL_TIME if person.run is not None or person.offers else self.speed

    def step(self, world: WorldLike[Any]) -> None:
        self.pump()
        rate = self.rate()  # paced from the step's start
        if self._origin is None or self._origin[2] != rate:
            self._origin = (self.clock(), world.now, rate)
        world.step()
        self._left = False
        wall = self.clock()
        wall0, sim0, _ = self._origin
        ahead = wall0 + (world.now - sim0) / rate - wall
        if ahead > 0:
            self.sleep(ahead)
        elif ahead < -1.0:  # far behind (a slow step): pace on from here
            self._origin = (wall, world.now, rate)
        self.publish()

    def run(self, root: Any, runtime: Any, tracker: Any, *args: Any, **kwargs: Any) -> None:
        if self.stopped:  # Ctrl-C before any console came: the run is interrupted at once
            raise KeyboardInterrupt
        super().run(root, runtime, tracker, *args, **kwargs)

    def wait_for_driver(self, interrupted: Callable[[], bool] = lambda: False) -> bool:
        """Before the mission starts: wait for the first console to connect."""
        while self.driver is None:
            if interrupted():
                return False
            self.pump()
            self.sleep(0.05)
        return True


def prepare(
    spec: RunSpec,
    person: Person,
    hub: Hub,
    speed: float,
    store: str | None,
    log: str | None,
    team: str | None = None,
) -> tuple[MissionSession, ConsoleRunner]:
    """The session of a console mission (BadInput or MissionError: nothing
    ran); `team`: the team the person works for, kept with their trials."""
    runner = ConsoleRunner(hub, person, speed)
    session = MissionSession.prepare(
        spec,
        store=store,
        log_path=log,
        observers=[runner.board],
        tree_runner=runner,
        person=person,
        world_factory=World,
        team=team,
    )
    runner.session = session
    return session, runner


def finish(runner: ConsoleRunner, result: RunResult) -> None:
    """Tell every client how the mission ended."""
    runner.publish(force=True)
    runner.hub.broadcast({
        "op": "end",
        "status": result.status,
        "sim_time": round(result.sim_time, 3),
        "operator_time": round(result.summary.operator_time, 3),
    })  # fmt: skip

"""A console session in one process, without the network: the scripted
person's `Steering` reads every message the session sends (as JSON text,
as over the WebSocket) and its replies go through the protocol's parser to
the session. The person's clock is the simulated one and nothing sleeps,
so a square takes about a second."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from executive.console.protocol import ProtocolError, error, parse
from executive.console.scripted import Steering
from executive.console.session import finish, prepare
from executive.run import RunResult, RunSpec
from world.person import Person


@dataclass
class LocalHub:
    steering: Steering
    items: list[tuple[str, int, Any]] = field(default_factory=lambda: [("connect", 1, None)])
    sent: list[dict[str, Any]] = field(default_factory=list)

    def drain(self) -> list[tuple[str, int, Any]]:
        items, self.items = self.items, []
        return items

    def send(self, client: int, message: dict[str, Any]) -> None:
        self.sent.append(json.loads(json.dumps(message)))
        for reply in self.steering.on_message(self.sent[-1]):
            self.say(json.dumps(reply), client)

    def say(self, text: str, client: int = 1) -> None:
        """A client's message, as the server takes it (a bad one answered at once)."""
        try:
            self.items.append(("message", client, parse(text)))
        except ProtocolError as exc:
            self.send(client, error(str(exc)))

    def broadcast(self, message: dict[str, Any]) -> list[int]:
        self.send(1, message)
        return [1]


class TabChange(LocalHub):
    """The person's tab closes at the first message `closes` is true of
    (which that tab then never gets) and another opens: the disconnect and
    the new connection in one batch, as a reloaded tab makes them."""

    client = 1

    def closes(self, message: dict[str, Any]) -> bool:
        raise NotImplementedError

    def send(self, client: int, message: dict[str, Any]) -> None:
        if client != self.client:
            return  # a closed tab
        if self.client == 1 and self.closes(message):
            self.items += [("disconnect", 1, None), ("connect", 2, None)]
            self.client = 2
            return
        super().send(client, message)

    def broadcast(self, message: dict[str, Any]) -> list[int]:
        client = self.client
        self.send(client, message)
        return [client] if self.client == client else []  # the tab that closed got nothing


def run_local(
    mission: str,
    policy: str | None = None,
    store: str | None = None,
    log: str | None = None,
    name: str = "ada",
    decline: bool = False,
    seed: int = 0,
    team: str | None = None,
    hub_type: type[LocalHub] = LocalHub,
    answer_within: float | None = None,
) -> tuple[RunResult, LocalHub]:
    steering = Steering(decline)
    hub = hub_type(steering)
    clock = {"now": 0.0}
    person = Person(name, clock=lambda: clock["now"], answer_within=answer_within)
    session, runner = prepare(
        RunSpec(mission, seed=seed, operator=name, policy=policy), person, hub, 1.0, store, log,
        team,
    )  # type: ignore[arg-type]
    runner.clock = lambda: clock["now"]
    runner.sleep = lambda seconds: None
    step = session.world.step

    def stepped() -> None:
        step()
        clock["now"] = session.world.now

    session.world.step = stepped  # type: ignore[method-assign]
    with session:
        runner.wait_for_driver()
        result = session.run()
        finish(runner, result)
    return result, hub

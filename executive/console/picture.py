"""What the console shows, as plain data: the world (beams, nodes, clutter,
the three agents, the eye's view, the crane's hook), the tasks under way
with their performers and goals, the tree's state, the latest decisions and
the person's learning curve. `state_message` puts them in one `state`
message (docs/console.md)."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterator
from typing import Any

import py_trees
from py_trees.common import Status

from arbitration.performer import Performer
from trees.arbitrated import Arbitrated
from trees.compiler import walk
from trees.events import DecisionEvent, EndEvent, Event, StatusEvent
from trees.node_ids import node_id_of
from world import World
from world.driven import ARM_SPEED, TURN_SPEED
from world.person import ACTS, Person

LATEST = 8  # decisions shown
DIGITS = 4  # of a pose's numbers (a tenth of a millimetre)


def _pose(x: float, y: float, a: float = 0.0) -> dict[str, float]:
    return {"x": round(float(x), DIGITS), "y": round(float(y), DIGITS),
            "a": round(float(a), DIGITS)}  # fmt: skip


def _body(body: Any) -> dict[str, float]:
    x, y = body.position
    return _pose(x, y, body.angle)


def scene(world: World) -> dict[str, Any]:
    """The structure, the clutter and the agents now."""
    world.sync()
    s, sc = world.settings, world.scene
    eye = s.eye
    return {
        "beams": [
            {**_body(b), "length": round(s.beam_length, DIGITS), "width": s.bodies.beam_width}
            for b in sc.beams
        ],
        "nodes": [{**_body(n), "r": s.bodies.node_radius} for n in sc.nodes],
        "clutter": [{**_body(c.body), "size": c.size, "kind": c.kind} for c in sc.clutter],
        "latches": sorted(f"{side}:{end}" for side, end in world.latches),
        "agents": {
            "manipulator": {
                "base": {**_body(sc.base), "length": s.move.base_length,
                         "width": s.move.base_width},
                "arm": _body(sc.ee),
                "held": world.held,
            },
            "crane": {"hook": _body(sc.hook), "braced": None if world.brace is None
                      else world.brace[0]},
            "eye": {**_body(sc.eye), "fov": eye.fov_deg, "range": eye.range},
        },
    }  # fmt: skip


def tasks(root: py_trees.behaviour.Behaviour) -> Iterator[Arbitrated]:
    """The tree's tasks under way (running, with a performer)."""
    for b in walk(root):
        if isinstance(b, Arbitrated) and b.status == Status.RUNNING and b.performer is not None:
            yield b


def _speed(world: World, skill: str) -> float:
    s = world.settings
    return {"eye.acquire": s.eye.speed, "crane.brace": s.crane.speed,
            "manipulator.move": s.move.open_speed}.get(skill, ARM_SPEED)  # fmt: skip


def task_rows(root: py_trees.behaviour.Behaviour, world: World, person: Person) -> list[dict]:
    """Each task under way: its node, agent, skill, params, who has it, and
    for the person's own attempt its goal pose, actions, top speeds, working
    time so far, take-back deadline (c*N, s; None: none) and the mending the
    world does first, before they drive (`_mending`)."""
    rows = []
    for task in tasks(root):
        row: dict[str, Any] = {
            "node": task.node_id,
            "agent": task.plan.agent,
            "skill": task.plan.skill,
            "params": dict(task.plan.params),
            "by": "system" if task.performer is Performer.SYSTEM else person.name,
        }
        run = task.operator_run if row["by"] == person.name else task.autonomous.run
        row["running"] = run is not None and not run.done
        if run is not None and run is person.run and not run.done:
            target = getattr(run, "target", None)
            deadline = task.take_back_deadline()
            row.update(
                goal=None if target is None else _pose(*target),
                acts=list(ACTS[task.plan.skill]),
                speed=_speed(world, task.plan.skill),
                turn=TURN_SPEED,
                spent=round(task.operator_time(), 3),
                deadline=None if math.isinf(deadline) else round(deadline, 3),
                repair=_mending(run, world),
            )
        rows.append(row)
    return rows


def _mending(run: Any, world: World) -> dict[str, Any] | None:
    """What the world mends at the start of the person's attempt before
    their controls move anything (a stuck crane freed, a dropped beam
    recovered: the attempt's repair), with the simulated seconds left; None
    once they drive."""
    if getattr(run, "phase", None) != "repair":
        return None
    left = run.repair - (world.now - run.t_start)
    return {"detail": run.repair_detail, "left": round(max(0.0, left), 3)}


class Board:
    """An observer of the event stream keeping what the page shows of it:
    every node's status, the latest decisions, and the end."""

    def __init__(self) -> None:
        self.status: dict[str, str] = {}
        self.decisions: deque[dict[str, Any]] = deque(maxlen=LATEST)
        self.end: EndEvent | None = None

    def callback(self, event: Event) -> None:
        if isinstance(event, StatusEvent):
            self.status[event.node] = event.to
        elif isinstance(event, DecisionEvent):
            line = event.to_json()
            self.decisions.append({k: line[k] for k in (
                "t", "node", "skill", "kind", "choice", "initiator", "reason")})  # fmt: skip
        elif isinstance(event, EndEvent):
            self.end = event

    def flush(self) -> None:
        pass


def tree_rows(root: py_trees.behaviour.Behaviour, board: Board) -> list[dict[str, Any]]:
    rows = []
    for b in walk(root):
        parent = b.parent
        node = node_id_of(b)
        rows.append({"id": node, "name": b.name,
                     "parent": node_id_of(parent) if parent is not None else None,
                     "status": board.status.get(node, "INVALID")})  # fmt: skip
    return rows


def state_message(
    world: World,
    root: py_trees.behaviour.Behaviour,
    person: Person,
    board: Board,
    curve: dict[str, list[float]],
    role: str,
    speed: float,
) -> dict[str, Any]:
    """One `state` message (docs/console.md)."""
    offer = next(iter(person.offers.values()), None)
    rows = task_rows(root, world, person)
    active = next((r for r in rows if r["by"] == person.name and r["running"]), None)
    return {
        "op": "state",
        "t": round(world.now, 3),
        "role": role,
        "operator": person.name,
        "speed": speed,
        "world": scene(world),
        "active": active,
        "tasks": rows,
        "offer": None if offer is None else person.offer_body(offer),
        "tree": tree_rows(root, board),
        "decisions": list(board.decisions),
        "curve": curve,
    }  # fmt: skip

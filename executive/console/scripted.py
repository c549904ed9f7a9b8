"""A scripted person: drives the console through its protocol only.

`Steering` reads the server's messages (docs/console.md) and answers with
the client's: it accepts every offer (or declines those it may, with
`decline=True`), and steers the agent of its attempt to the goal pose the
`state` gives, with a proportional controller under the given top speeds,
then takes the task's action. It knows nothing of the world but what the
messages say. `drive(url)` runs it against a console over a WebSocket, for
tests and demos:

    python -m executive.console.scripted ws://127.0.0.1:PORT/ws [--decline]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any

GAIN = 2.0  # 1/s: velocity per metre (and turn rate per radian) of error
# (position tolerance m, angle tolerance rad or None) before the action is taken
TOLERANCE: dict[str, tuple[float, float | None]] = {
    "manipulator.grasp": (0.002, None),
    "manipulator.dock": (0.001, 0.002),
    "crane.brace": (0.003, None),
    "eye.acquire": (0.02, 0.02),
}
# the pose each skill drives: (agent, part of it in the state's world)
DRIVES: dict[str, tuple[str, str | None]] = {
    "manipulator.grasp": ("manipulator", "arm"),
    "manipulator.dock": ("manipulator", "arm"),
    "manipulator.move": ("manipulator", "base"),
    "crane.brace": ("crane", "hook"),
    "eye.acquire": ("eye", None),
}
HEADING = 0.05  # rad off the way's heading a driving base may be
RETRY = 1.5  # s (of the state's clock) before an unanswered offer or an action is said again


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class Steering:
    """From the server's messages to the client's, one message at a time."""

    def __init__(self, decline: bool = False) -> None:
        self.decline = decline
        self.said: dict[str, float] = {}  # what was said last, by key, at which state time
        self.results: list[dict[str, Any]] = []
        self.errors: list[dict[str, Any]] = []
        self.end: dict[str, Any] | None = None
        self.t = 0.0  # the last state's simulated time

    def answer(self, offer: dict[str, Any]) -> dict[str, Any]:
        op = "decline" if self.decline and offer["may_decline"] else "accept"
        return {"op": op, "node": offer["node"], "offer": offer["id"]}  # this very offer

    def on_message(self, message: dict[str, Any]) -> list[dict[str, Any]]:
        op = message.get("op")
        if op == "offer":
            # answered now: a state sent before the answer arrived still shows it
            self.said["offer:" + message["node"]] = self.t
            return [self.answer(message)]
        if op == "result":
            self.results.append(message)
            self.said.pop("act", None)
            return []
        if op == "error":
            self.errors.append(message)
            return []
        if op == "end":
            self.end = message
            return []
        if op == "state":
            return self.steer(message)
        return []

    def _again(self, key: str, t: float) -> bool:
        """Say `key` now (not said, or said RETRY ago)?"""
        last = self.said.get(key)
        if last is not None and t - last < RETRY:
            return False
        self.said[key] = t
        return True

    def steer(self, state: dict[str, Any]) -> list[dict[str, Any]]:
        t = self.t = state["t"]
        if state["role"] != "driver":
            return []
        offer = state.get("offer")
        if offer is not None and self._again("offer:" + offer["node"], t):
            return [self.answer(offer)]
        active = state.get("active")
        if active is None:
            return []
        skill, agent = active["skill"], active["agent"]
        goal = active.get("goal")
        acts = active.get("acts") or []
        if goal is None or skill not in DRIVES:  # nothing to drive: act
            return [{"op": "act", "action": acts[0]}] if acts and self._again("act", t) else []
        part_agent, part = DRIVES[skill]
        agents = state["world"]["agents"]
        pose = agents[part_agent] if part is None else agents[part_agent][part]
        ex, ey = goal["x"] - pose["x"], goal["y"] - pose["y"]
        ea = _wrap(goal["a"] - pose["a"])
        distance = math.hypot(ex, ey)
        speed, turn = active["speed"], active["turn"]
        tolerance, angle_tolerance = TOLERANCE.get(skill, (0.0, None))
        uses_angle = angle_tolerance is not None or skill == "manipulator.move"
        swing = skill == "manipulator.dock" and active["params"].get("end") == "second"
        v = min(speed, GAIN * distance)
        if skill == "manipulator.move":
            # turn to the way's heading first (the planner keeps its clearance for a
            # base heading along it), then on at full speed: the station is its end
            v = speed if abs(ea) <= HEADING else 0.0
        vx, vy = (ex / distance * v, ey / distance * v) if distance > 0 else (0.0, 0.0)
        if swing:  # the beam swings about its latched end: the angle sets the place
            vx = vy = 0.0
        w = max(-turn, min(turn, GAIN * ea)) if uses_angle else 0.0
        there = (swing or distance <= tolerance) and (
            angle_tolerance is None or abs(ea) <= angle_tolerance
        )
        if there and acts:
            out: list[dict[str, Any]] = [{"op": "drive", "agent": agent, "vx": 0, "vy": 0, "w": 0}]
            if self._again("act", t):
                out.append({"op": "act", "action": acts[0]})
            return out
        return [{"op": "drive", "agent": agent, "vx": vx, "vy": vy, "w": w}]


def drive(url: str, decline: bool = False, timeout: float = 3600.0) -> Steering:
    """Connect to the console at `url` (its /ws) and steer until its `end`."""
    from websockets.sync.client import connect

    steering = Steering(decline)
    deadline = time.monotonic() + timeout
    with connect(url, max_size=2**22) as ws:
        while steering.end is None:
            if time.monotonic() > deadline:
                raise TimeoutError(f"no end from {url} in {timeout:g} s")
            try:
                text = ws.recv(timeout=5.0)
            except TimeoutError:
                continue
            for reply in steering.on_message(json.loads(text)):
                ws.send(json.dumps(reply))
    return steering


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m executive.console.scripted",
                                     description="a scripted person at the console")  # fmt: skip
    parser.add_argument("url", help="the console's WebSocket, ws://127.0.0.1:PORT/ws")
    parser.add_argument("--decline", action="store_true", help="decline every task it may")
    args = parser.parse_args(argv)
    try:
        steering = drive(args.url, args.decline)
    except (OSError, TimeoutError) as exc:
        print(f"scripted person: {exc}", file=sys.stderr)
        return 1
    assert steering.end is not None
    done = sum(r["outcome"] == "success" for r in steering.results)
    print(f"{done} of {len(steering.results)} attempts succeeded; the mission: "
          f"{steering.end['status']}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())

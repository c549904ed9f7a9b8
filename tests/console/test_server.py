"""`executive console` over its WebSocket: every malformed message and every
command that is not the client's to give gets an `error` and changes
nothing; a second client watches; a driver who disconnects mid-attempt
aborts it (logged with that cause), and the watcher drives on to the end;
no traceback, no hang, the store intact; every message the server sent is
one the schema allows."""

from __future__ import annotations

import json
import time
from pathlib import Path

import jsonschema
import pytest

from arbitration.store import ModelStore
from executive.console.protocol import SCHEMA
from executive.console.scripted import Steering
from tests.console.serve import console
from tests.console.test_protocol import BAD
from tests.executive.test_cli import executive
from world.driven import DISCONNECTED

ROOT = Path(__file__).resolve().parents[2]
MISSION = ROOT / "tests" / "console" / "data" / "take_back.yaml"
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)


class Client:
    """One WebSocket client that keeps (and checks) everything it is sent."""

    def __init__(self, url: str):
        from websockets.sync.client import connect

        self.ws = connect(url, max_size=2**22)
        self.received: list[dict] = []

    def say(self, message: dict | str | bytes) -> None:
        self.ws.send(message if isinstance(message, str | bytes) else json.dumps(message))

    def next(self, timeout: float = 10.0) -> dict:
        message = json.loads(self.ws.recv(timeout=timeout))
        VALIDATOR.validate(message)
        self.received.append(message)
        return message

    def until(self, what, timeout: float = 20.0) -> dict:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            message = self.next(timeout)
            if what(message):
                return message
        raise AssertionError(f"timed out; last: {json.dumps(self.received[-1])[:300]}")

    def errors(self, count: int, timeout: float = 20.0) -> list[dict]:
        found: list[dict] = []
        while len(found) < count:
            found.append(self.until(lambda m: m["op"] == "error", timeout))
        return found


def _state_of(role):
    return lambda m: m["op"] == "state" and m["role"] == role


@pytest.mark.slow
def test_bad_messages_are_refused_a_watcher_watches_and_a_lost_driver_is_survived(tmp_path):
    store, log = tmp_path / "store.sqlite", tmp_path / "run.jsonl"
    with console(MISSION, "--operator", "lin", "--store", store, "--log", log,
                 "--speed", "2") as running:  # fmt: skip
        a = Client(running.ws)
        a.until(lambda m: m["op"] == "state" and m["offer"] is not None)
        # every malformed message: one error each, in order, and nothing else changes
        for text in BAD:
            a.say(text)
        refused = a.errors(len(BAD))
        assert all(e["to"] is None and e["message"] for e in refused)
        # well-formed, but not now: each refused saying why
        a.say({"op": "act", "action": "grip"})
        a.say({"op": "decline"})
        a.say({"op": "take_over"})
        a.say({"op": "drive", "agent": "eye", "vx": 0.1, "vy": 0})
        a.say({"op": "accept", "node": "no/such/task"})
        a.say({"op": "take_over", "agent": "eye", "node": "side_0/acquire_first"})
        why = [e["message"] for e in a.errors(6)]
        assert why[0] == "you have no task to act in"
        assert "cannot be declined" in why[1]
        assert why[2].startswith("no robot task to take over")
        assert why[3] == "you have no task to drive"
        assert why[4] == "no offer of no/such/task is open"
        # a take-over naming a robot task that does not run (yet, or any more)
        assert why[5] == ("take over: no robot task runs at side_0/acquire_first now "
                          "(nothing was taken over)")  # fmt: skip
        # a second client watches, and may not drive
        b = Client(running.ws)
        b.until(_state_of("watcher"))
        b.say({"op": "accept"})
        (refusal,) = b.errors(1)
        assert refusal["message"] == "you are watching: another console drives"
        # the driver takes the grasp, moves, and goes away mid-attempt
        a.say({"op": "accept"})
        a.until(lambda m: m["op"] == "state" and m["active"] is not None)
        a.say({"op": "drive", "agent": "manipulator", "vx": 0.05, "vy": 0})
        a.ws.close()
        lost = b.until(lambda m: m["op"] == "result")
        assert (lost["outcome"], lost["detail"]) == ("failure", DISCONNECTED)
        # the watcher drives now, and the scripted person finishes the mission
        steering = Steering()
        b.until(_state_of("driver"))
        while steering.end is None:
            for reply in steering.on_message(b.next(30)):
                b.say(reply)
        assert steering.end["status"] == "SUCCESS"
        assert next(r["outcome"] for r in steering.results) == "success"
        assert running.wait() == 0
    assert "Traceback" not in running.stderr and "Traceback" not in running.stdout
    for client in (a, b):
        assert {m["op"] for m in client.received} <= {"state", "offer", "result", "end", "error"}
    attempts = [json.loads(line) for line in log.read_text().splitlines()
                if '"event":"attempt"' in line]  # fmt: skip
    assert (attempts[0]["by"], attempts[0]["outcome"], attempts[0]["detail"]) == (
        "lin", "failure", DISCONNECTED)
    with ModelStore(str(store)) as models:
        grasps = models.human_history("lin", "manipulator", "manipulator.grasp")
        # one completed trial: the attempt the disconnect cut short, then the watcher's
        (trial,) = grasps.trials
        assert trial.completed and trial.time > attempts[0]["t_end"] - attempts[0]["t_start"]
    inspected = executive("inspect", log)
    assert inspected.returncode == 0, inspected.stderr


def test_the_console_refuses_an_address_that_is_not_loopback():
    refused = executive("console", MISSION, "--host", "0.0.0.0", "--port", "0")
    assert refused.returncode == 2
    assert "loopback" in refused.stderr and "Traceback" not in refused.stderr
    assert executive("console", MISSION, "--speed", "0").returncode == 2
    assert executive("console", MISSION, "--port", "70000").returncode == 2
    for seconds in ("0", "-2", "inf", "soon"):
        refused = executive("console", MISSION, "--answer-within", seconds, "--port", "0")
        assert refused.returncode == 2 and "Traceback" not in refused.stderr
        assert "--answer-within" in refused.stderr, refused.stderr


@pytest.mark.slow
def test_the_scripted_person_completes_the_square_over_the_websocket(tmp_path):
    """--policy operator: every task is the person's, at real time (about four
    minutes); the robots' stretches at --speed 4. The next mission on the
    same store predicts from this person's trials (tests/console/test_local.py
    runs that part in one process)."""
    from executive.console.scripted import drive
    from tests.console.local import run_local

    store, log = tmp_path / "store.sqlite", tmp_path / "run.jsonl"
    square = ROOT / "missions" / "square.yaml"
    with console(square, "--operator", "sam", "--policy", "operator", "--speed", "4",
                 "--store", store, "--log", log) as running:  # fmt: skip
        steering = drive(running.ws, timeout=900)
        assert running.wait() == 0
    assert steering.end["status"] == "SUCCESS"
    # The only refusals are of a command that crossed the attempt's end on the
    # wire (the protocol is asynchronous: a state can be out of date on arrival).
    late = {"you have no task to drive", "you have no task to act in"}
    assert {e["message"] for e in steering.errors} <= late
    assert all(r["outcome"] == "success" for r in steering.results)
    # nine tasks, four sides, each the person's, but for the braces of a node
    # the crane braced already (the last side's step 6): the tree skips those
    events = [json.loads(line) for line in log.read_text().splitlines()]
    skipped = [e for e in events if e["event"] == "status"
               and e["node"].endswith("/braced_already") and e["to"] == "SUCCESS"]
    assert len(skipped) == 3
    assert len(steering.results) == 36 - len(skipped)
    with ModelStore(str(store)) as models:
        assert len(models.human_history("sam", "manipulator", "manipulator.dock").times) == 8
    run_local(str(square), "principled", str(store), str(tmp_path / "two.jsonl"), name="sam")
    decisions = [json.loads(line) for line in (tmp_path / "two.jsonl").read_text().splitlines()
                 if '"event":"decision"' in line and '"kind":"policy"' in line]  # fmt: skip
    assert decisions and all(d["predictor"] not in ("prior", None) for d in decisions)


def test_ctrl_c_before_any_console_connects_leaves_a_valid_log(tmp_path):
    """Interrupted while waiting for the first browser: the log has its
    header and an end INTERRUPTED (as an interrupted run's), `inspect` reads
    it, the store is intact, and the exit is 130 saying so."""
    import signal

    from executive.log import read_log

    store, log = tmp_path / "store.sqlite", tmp_path / "run.jsonl"
    with console(MISSION, "--operator", "lin", "--store", store, "--log", log) as running:
        time.sleep(1.0)  # waiting for a console
        running.process.send_signal(signal.SIGINT)
        assert running.wait() == 130
    assert "interrupted: the log and the store are intact" in running.stderr
    assert "Traceback" not in running.stderr
    contents = read_log(str(log))
    assert contents.header.operator == "lin" and not contents.damage
    assert contents.events[-1].status == "INTERRUPTED"
    inspected = executive("inspect", log)
    assert inspected.returncode == 0, inspected.stderr
    with ModelStore(str(store)) as models:
        assert not models.human_history("lin", "manipulator", "manipulator.grasp").times


def test_a_port_in_use_is_one_clear_line_and_exit_2():
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        refused = executive("console", MISSION, "--port", port)
    assert refused.returncode == 2
    assert refused.stderr.splitlines() == [
        f"executive console: --port {port}: the console could not listen on 127.0.0.1:{port}"
    ], refused.stderr

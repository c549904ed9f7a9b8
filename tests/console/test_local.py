"""The console's session in one process: the scripted person completes the
square through the protocol's messages alone, every message the session
sends is one the schema allows, the person's trials reach the store under
their name, and the next mission's decisions predict from them."""

import itertools
import json
from pathlib import Path

import jsonschema
import pytest

from arbitration.store import ModelStore
from executive.console.protocol import SCHEMA
from executive.log import read_log
from tests.console.local import run_local

ROOT = Path(__file__).resolve().parents[2]
SQUARE = str(ROOT / "missions" / "square.yaml")


@pytest.fixture(scope="module")
def square(tmp_path_factory):
    folder = tmp_path_factory.mktemp("square")
    store, log = folder / "store.sqlite", folder / "one.jsonl"
    result, hub = run_local(SQUARE, "operator", str(store), str(log))
    return result, hub, store, log


def test_the_scripted_person_completes_the_square_by_the_protocol_alone(square):
    result, hub, _, log = square
    assert result.status == "SUCCESS"
    assert hub.steering.errors == []
    assert hub.steering.end["status"] == "SUCCESS"
    contents = read_log(str(log))
    attempts = [e for e in contents.events if type(e).__name__ == "AttemptEvent"]
    assert attempts and {a.by for a in attempts} == {"ada"}  # every task the person's
    assert contents.header.operator == "ada"
    assert not contents.damage


def test_every_message_the_session_sends_is_one_the_schema_allows(square):
    _, hub, _, _ = square
    validator = jsonschema.Draft202012Validator(SCHEMA)
    ops = set()
    for message in hub.sent:
        validator.validate(message)
        ops.add(message["op"])
    assert ops == {"state", "offer", "result", "end"}


def test_the_persons_trials_are_in_the_store_under_their_name(square):
    _, hub, store, _ = square
    with ModelStore(str(store)) as models:
        assert "ada" in models.operators()
        docks = models.human_history("ada", "manipulator", "manipulator.dock")
        assert len(docks.times) == 8 and all(t > 0 for t in docks.times)
    # the page's curve is the store's
    last = [m for m in hub.sent if m["op"] == "state"][-1]
    assert last["curve"]["manipulator.dock"] == [round(t, 3) for t in docks.times]


def test_the_next_mission_predicts_from_the_persons_trials(square, tmp_path):
    _, _, store, _ = square
    copy = tmp_path / "store.sqlite"
    copy.write_bytes(store.read_bytes())
    result, _ = run_local(SQUARE, "principled", str(copy), str(tmp_path / "two.jsonl"))
    assert result.status == "SUCCESS"
    decisions = [json.loads(line) for line in (tmp_path / "two.jsonl").read_text().splitlines()
                 if '"event":"decision"' in line]  # fmt: skip
    docks = [d for d in decisions if d["skill"] == "manipulator.dock" and d["kind"] == "policy"]
    assert docks[0]["trials"] == 8 and docks[0]["predictor"] != "prior"
    # the person's curve (a few seconds a dock), not the mission's prior (60 s)
    assert docks[0]["e_t_h"] < 30


def test_a_person_who_declines_hands_the_tasks_to_the_robots(tmp_path):
    _, hub = run_local(SQUARE, "operator", log=str(tmp_path / "log.jsonl"), decline=True)
    decisions = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()
                 if '"event":"decision"' in line]  # fmt: skip
    declines = [d for d in decisions if d["kind"] == "decline"]
    assert declines and all(d["initiator"] == "operator" and d["choice"] == "autonomous"
                            and d["reason"] == "the operator declined"
                            for d in declines)  # fmt: skip
    # only what cannot be declined (the pre-scripted grasps) was the person's
    people = {r["node"].rsplit("/", 1)[1] for r in hub.steering.results}
    assert people == {"grasp"}


def test_offers_made_while_no_one_is_at_the_controls_are_declined_and_closed(tmp_path):
    """A person who has left declines what they may: the robots go on, and
    the page shows no offer left open (nor runs the world at real time for it)."""
    from executive.console.scripted import Steering
    from executive.console.session import ConsoleRunner
    from tests.console.local import LocalHub
    from world.interface import TaskOffer
    from world.person import Person

    person = Person("ada")
    hub = LocalHub(Steering())
    runner = ConsoleRunner(hub, person, speed=8.0)  # type: ignore[arg-type]
    offer = TaskOffer("m/dock", "manipulator", "manipulator.dock", {}, "why", True)
    person.offer(offer)
    assert runner.rate() == 1.0  # an open offer: real time
    assert person.reply("m/dock") == "decline"  # no one is connected
    person.withdraw("m/dock")
    assert person.offers == {} and runner.rate() == 8.0
    person.offer(TaskOffer("m/grasp", "manipulator", "manipulator.grasp", {}, "why", False))
    assert person.reply("m/grasp") is None  # waits for someone to take it
    # each told to the clients, and why the first closed
    assert [m["op"] for m in hub.sent] == ["offer", "closed", "offer"]
    closed = hub.sent[1]
    assert closed == {"op": "closed", "node": "m/dock", "skill": "manipulator.dock", "id": 1,
                      "declined": True, "reason": "the operator's console disconnected"}
    # no one drove when it closed: the next driver is told of it, once
    before = len(hub.sent)
    runner._arrived("connect", 7, None)
    assert runner.driver == 7 and hub.sent[before:] == [closed]
    runner._arrived("disconnect", 7, None)
    runner._arrived("connect", 8, None)
    runner._left = False  # as the world's next step leaves it
    runner.pump()
    assert runner.driver == 8 and [m for m in hub.sent[before + 1:] if m["op"] == "closed"] == []


def test_what_a_driver_whose_tab_has_gone_was_told_goes_to_the_next_driver():
    """The driver's tab closed, and the server has not yet heard: a closed
    offer told meanwhile reached no one, so the next driver gets it."""
    from executive.console.scripted import Steering
    from executive.console.session import ConsoleRunner
    from tests.console.local import LocalHub
    from world.interface import TaskOffer
    from world.person import Person

    class Gone(LocalHub):
        def broadcast(self, message):
            self.sent.append(message)
            return []  # the driver's outbox has gone with its tab

    clock = {"now": 0.0}
    person = Person("ada", clock=lambda: clock["now"], answer_within=1.0)
    hub = Gone(Steering(), items=[("connect", 5, None)])
    runner = ConsoleRunner(hub, person)  # type: ignore[arg-type]
    runner.pump()
    assert runner.driver == 5
    person.offer(TaskOffer("m/dock", "manipulator", "manipulator.dock", {}, "why", True))
    clock["now"] = 1.0
    assert person.reply("m/dock") == "decline"
    person.withdraw("m/dock")
    (closed,) = [m for m in hub.sent if m["op"] == "closed"]
    runner._arrived("disconnect", 5, None)
    runner._arrived("connect", 6, None)
    runner._left = False  # as the world's next step leaves it
    before = len(hub.sent)
    runner.pump()
    assert runner.driver == 6 and hub.sent[before:][:1] == [closed]


def test_the_oracle_is_refused_for_a_person():
    from executive.errors import BadInput

    with pytest.raises(BadInput, match="ground truth"):
        run_local(SQUARE, "oracle")


class FakeClock:
    def __init__(self):
        self.now, self.slept = 0.0, []

    def __call__(self):
        return self.now

    def sleep(self, seconds):
        self.slept.append(seconds)
        self.now += seconds


def test_robots_run_at_the_speed_and_a_persons_attempt_at_real_time():
    from executive.console.scripted import Steering
    from executive.console.session import ConsoleRunner
    from tests.console.local import LocalHub
    from tests.trees.fakes import FakeWorld
    from world.person import Person

    person, clock, world = Person("ada"), FakeClock(), FakeWorld({}, dt=0.5)
    runner = ConsoleRunner(LocalHub(Steering()), person, speed=4.0, clock=clock,
                           sleep=clock.sleep)  # fmt: skip
    for _ in range(8):  # 4 simulated seconds of robots alone: 1 s of wall time
        runner.step(world)
    assert clock.now == pytest.approx(1.0)
    person.run = object()  # the person's attempt: real time
    for _ in range(8):
        runner.step(world)
    assert clock.now == pytest.approx(1.0 + 4.0)
    with pytest.raises(ValueError, match="more than 0"):
        ConsoleRunner(LocalHub(Steering()), person, speed=0.0)


def test_inspect_and_report_show_the_persons_curve(square, tmp_path):
    from tests.executive.test_cli import executive

    _, _, store, log = square
    plot = tmp_path / "ada_dock.png"
    shown = executive("inspect", "--store", store, "--operator", "ada",
                      "--skill", "manipulator.dock", "--plot", plot)  # fmt: skip
    assert shown.returncode == 0, shown.stderr
    assert plot.stat().st_size > 1000
    page = tmp_path / "ada.html"
    reported = executive("report", log, "--store", store, "-o", page)
    assert reported.returncode == 0, reported.stderr
    html = page.read_text(encoding="utf-8")
    assert "from the model store" in html
    with ModelStore(str(store)) as models:
        docks = models.human_history("ada", "manipulator", "manipulator.dock").times
    assert all(json.dumps(t) in html for t in docks)  # the curve's points are the person's


def test_a_driver_who_disconnects_and_reconnects_at_once_loses_their_attempt(tmp_path):
    """The disconnect and the new connection drained in one batch: the
    attempt is aborted all the same (docs/console.md), and the new console
    drives after it."""
    from tests.console.local import TabChange
    from world.driven import DISCONNECTED

    class Reconnecting(TabChange):
        def closes(self, message):  # mid-attempt: the tab reloaded
            active = message.get("active") if message["op"] == "state" else None
            return bool(active and active["running"])

    mission = str(ROOT / "tests" / "console" / "data" / "take_back.yaml")
    log = tmp_path / "run.jsonl"
    result, hub = run_local(mission, log=str(log), hub_type=Reconnecting)
    assert result.status == "SUCCESS"
    first, *_ = [e for e in read_log(str(log)).events if type(e).__name__ == "AttemptEvent"]
    assert (first.by, first.outcome, first.detail) == ("ada", "failure", DISCONNECTED)
    # the new console is told of it, then drives: the grasp offered again, done
    lost, *rest = hub.steering.results
    assert (lost["outcome"], lost["detail"]) == ("failure", DISCONNECTED)
    assert [r["outcome"] for r in rest][:1] == ["success"]


def test_an_offer_declined_because_the_console_went_away_says_so(tmp_path):
    """The tab closed with an offer open: the decline is the operator's, as
    the kind and schema have it, but its reason is not a person's N."""
    from tests.console.local import TabChange

    class Leaving(TabChange):
        def closes(self, message):  # an offer they may decline is open
            return message["op"] == "offer" and message["may_decline"]

    log = tmp_path / "run.jsonl"
    result, _ = run_local(SQUARE, "operator", log=str(log), hub_type=Leaving)
    assert result.status == "SUCCESS"
    lines = log.read_text().splitlines()
    declines = [json.loads(line) for line in lines if '"kind":"decline"' in line]
    assert [(d["initiator"], d["choice"], d["reason"]) for d in declines] == [
        ("operator", "autonomous", "the operator's console disconnected")]  # fmt: skip
    assert not read_log(str(log)).damage  # the log's schema holds
    assert '"answer_within"' not in lines[0]  # no time to answer set: none in the header


def test_an_offer_left_unanswered_is_declined_at_answer_within_and_says_so(tmp_path):
    """A slow hand: the person answers no offer they may decline. Each is
    declined for them once it has been open `answer_within` seconds (the
    person's clock), the robots do it, the log says why; what they may not
    decline (the pre-scripted grasps) still waits for them and is done."""
    from dataclasses import dataclass, field

    from tests.console.local import LocalHub

    @dataclass
    class Silent(LocalHub):
        """Answers only what cannot be declined: the page shows the rest,
        unanswered. When a task is offered again, a late accept of its
        earlier offer comes, naming that one."""

        seen: dict = field(default_factory=dict)  # each node's last offer's number
        late: tuple | None = None  # (node, the earlier offer's number, the open one's)

        def send(self, client, message):
            offer = message.get("offer") if message["op"] == "state" else \
                message if message["op"] == "offer" else None  # fmt: skip
            if offer is not None and offer["may_decline"]:
                earlier = self.seen.setdefault(offer["node"], offer["id"])
                if earlier != offer["id"] and self.late is None:
                    self.late = (offer["node"], earlier, offer["id"])
                    self.say(json.dumps({"op": "accept", "node": offer["node"],
                                         "offer": earlier}))  # fmt: skip
                self.seen[offer["node"]] = offer["id"]
                self.sent.append(json.loads(json.dumps(message)))
                return
            super().send(client, message)

    log = tmp_path / "run.jsonl"
    # (the robots may fail the mission without the person: only the offers matter here)
    _, hub = run_local(SQUARE, "operator", log=str(log), hub_type=Silent, answer_within=4.0)
    decisions = [json.loads(line) for line in log.read_text().splitlines()
                 if '"event":"decision"' in line]  # fmt: skip
    declines = [d for d in decisions if d["kind"] == "decline"]
    assert declines and {(d["initiator"], d["choice"], d["reason"]) for d in declines} == {
        ("operator", "autonomous", "no answer within 4 s")}  # fmt: skip
    # each was declined 4 s (of the person's clock, here the simulated one)
    # after its offer, to within a step
    offers = {m["node"]: m for m in hub.sent if m["op"] == "offer" and m["may_decline"]}
    assert {m["answer_within"] for m in offers.values()} == {4.0}
    for asked, declined in itertools.pairwise(decisions):
        if declined["kind"] == "decline":  # each follows the decision that asked
            assert (asked["node"], asked["choice"]) == (declined["node"], "operator")
            assert 4.0 <= declined["t"] - asked["t"] <= 4.0 + 0.25
    # the page's offer counts its time open up to the limit
    waited = [m["offer"]["waited"] for m in hub.sent if m["op"] == "state" and m["offer"]
              and m["offer"]["may_decline"]]  # fmt: skip
    assert waited and max(waited) <= 4.0 + 0.25 and min(waited) < 1.0
    people = {r["node"].rsplit("/", 1)[1] for r in hub.steering.results}
    assert people == {"grasp"}  # only what cannot be declined was the person's
    # the late accept of a task's earlier offer did not take its new one
    (late,) = [m for m in hub.sent if m["op"] == "error" and m["to"] == "accept"]
    node, earlier, number = hub.late
    assert late["message"] == f"offer {earlier} of {node} is no longer open (offer {number} is)"
    contents = read_log(str(log))
    assert not contents.damage and contents.header.answer_within == 4.0  # the header says so


def test_answer_within_declines_only_an_open_offer_they_may_decline_once_it_is_due():
    from world.interface import TaskOffer
    from world.person import Person

    clock = {"now": 100.0}
    person = Person("ada", clock=lambda: clock["now"], answer_within=2.5)
    person.connected = True
    person.offer(TaskOffer("m/dock", "manipulator", "manipulator.dock", {}, "why", True))
    person.offer(TaskOffer("m/grasp", "manipulator", "manipulator.grasp", {}, "why", False))
    clock["now"] = 102.4
    assert person.reply("m/dock") is None and person.decline_reason("m/dock") is None
    assert person.offer_body(person.offers["m/dock"])["waited"] == pytest.approx(2.4)
    clock["now"] = 102.5
    assert person.reply("m/dock") == "decline"
    assert person.decline_reason("m/dock") == "no answer within 2.5 s"
    clock["now"] = 1000.0
    assert person.reply("m/grasp") is None  # the operator's: it waits for them
    person.withdraw("m/dock")
    grasp = person.offer_body(person.offers["m/grasp"])
    assert grasp["answer_within"] is None  # they may not decline it: no time limit shown
    assert person.answer("accept", "m/dock") == "no offer of m/dock is open"
    assert person.answer("accept", "m/grasp", grasp["id"]) is None
    # a new offer of the same node has a new number and starts its own time
    person.offer(TaskOffer("m/dock", "manipulator", "manipulator.dock", {}, "why", True))
    dock = person.offer_body(person.offers["m/dock"])
    assert dock["id"] == grasp["id"] + 1 and dock["waited"] == 0.0
    clock["now"] = 1002.0
    assert person.reply("m/dock") is None
    stale = person.answer("accept", "m/dock", dock["id"] - 2)  # the first dock offer's
    assert stale == f"offer {dock['id'] - 2} of m/dock is no longer open (offer {dock['id']} is)"
    assert person.answer("accept", "m/dock", dock["id"]) is None  # in time: it stands
    assert person.reply("m/dock") == "accept" and person.decline_reason("m/dock") is None


def test_an_offer_that_closes_with_no_answer_of_the_persons_says_why_and_one_they_answered_not():
    """`closed` for an offer declined for the person (the robots do it) and
    for one the tree withdrew (it stopped the task); none for an offer the
    person answered, nor for a withdrawal of what is no longer open."""
    from world.interface import TaskOffer
    from world.person import Person

    told = []
    clock = {"now": 0.0}
    person = Person("ada", clock=lambda: clock["now"], answer_within=2.0)
    person.listener = lambda op, body: told.append((op, body))
    person.connected = True
    dock = TaskOffer("m/dock", "manipulator", "manipulator.dock", {}, "why", True)
    person.offer(dock)
    clock["now"] = 2.0
    assert person.reply("m/dock") == "decline"
    person.withdraw("m/dock")  # as the tree does once it has the decline
    person.offer(TaskOffer("m/brace", "crane", "crane.brace", {}, "why", True))
    person.withdraw("m/brace")  # the tree stopped the task (a timeout above it)
    person.offer(dock)
    assert person.answer("decline", "m/dock") is None  # the person's own N
    person.withdraw("m/dock")
    person.withdraw("m/dock")  # nothing open: nothing to say
    assert [body for op, body in told if op == "closed"] == [
        {"node": "m/dock", "skill": "manipulator.dock", "id": 1, "declined": True,
         "reason": "no answer within 2 s"},
        {"node": "m/brace", "skill": "crane.brace", "id": 2, "declined": False,
         "reason": "the task was stopped"},
    ]  # fmt: skip
    assert [op for op, _ in told] == ["offer", "closed", "offer", "closed", "offer"]


@pytest.mark.parametrize("bad", [0.0, -1.0, float("inf"), float("nan")])
def test_answer_within_is_a_positive_finite_number_of_seconds(bad):
    from world.person import Person

    with pytest.raises(ValueError, match="answer_within must be a positive number"):
        Person("ada", answer_within=bad)


class JitteryClock(FakeClock):
    """A sleep that overshoots by 2 ms every other time, as a real one may."""

    def sleep(self, seconds):
        super().sleep(seconds + (0.002 if len(self.slept) % 2 else 0.0))


@pytest.mark.parametrize("speed", [1.0, 4.0])
def test_the_state_goes_out_ten_times_a_second_of_wall_time(speed, monkeypatch):
    """The page's `state` about ten times a second (docs/console.md), at real
    time (a step of 0.1 s each 0.1 s) or faster, however the sleeps jitter."""
    from types import SimpleNamespace

    from executive.console import session as console_session
    from executive.console.session import ConsoleRunner
    from tests.trees.fakes import FakeWorld
    from world.person import Person

    clock, world = JitteryClock(), FakeWorld({}, dt=0.1)
    sent: list[float] = []
    hub = SimpleNamespace(drain=list, send=lambda client, message: sent.append(clock.now))
    runner = ConsoleRunner(hub, Person("ada"), speed=speed, clock=clock,  # type: ignore[arg-type]
                           sleep=clock.sleep)  # fmt: skip
    runner.session = SimpleNamespace(world=world, root=None)  # type: ignore[assignment]
    runner.driver = 1
    runner.curve = dict  # type: ignore[method-assign]
    monkeypatch.setattr(console_session, "state_message", lambda *args: {"op": "state"})
    while clock.now < 10.0:
        runner.step(world)
    assert len(sent) / clock.now == pytest.approx(10.0, abs=0.2)
    gaps = [b - a for a, b in itertools.pairwise(sent)]
    assert max(gaps) < 0.1 + 0.03


def test_the_page_is_shown_what_the_world_mends_before_the_persons_controls_move(tmp_path):
    """The robot's brace sticks; the person's dock begins by freeing the
    crane by hand (the attempt's repair, on the simulated clock): every
    state of the dock meanwhile names it, with the seconds left falling to
    0, and the hand stays where it was until it is done; then `repair` is
    null and the person drives the dock home."""
    log = tmp_path / "run.jsonl"
    result, hub = run_local(str(ROOT / "tests" / "console" / "data" / "stuck_crane.yaml"),
                            log=str(log))  # fmt: skip
    assert result.status == "SUCCESS", hub.steering.errors
    docks = [m for m in hub.sent if m["op"] == "state" and m["active"]
             and m["active"]["skill"] == "manipulator.dock"]  # fmt: skip
    mending = [m for m in docks if m["active"]["repair"] is not None]
    assert mending and docks[0] is mending[0]  # from the dock's start
    (repair,) = [json.loads(line) for line in log.read_text().splitlines()
                 if '"event":"repair"' in line]  # fmt: skip
    assert repair["detail"] == "the operator freed the stuck crane"
    spent = repair["t_end"] - repair["t_start"]
    lefts = [m["active"]["repair"]["left"] for m in mending]
    assert {m["active"]["repair"]["detail"] for m in mending} == {repair["detail"]}
    assert lefts == sorted(lefts, reverse=True) and 0 <= lefts[-1] < 0.2
    for m in mending:  # the seconds left are the repair's, on the state's clock
        assert m["active"]["repair"]["left"] == pytest.approx(repair["t_end"] - m["t"], abs=0.11)
    hands = {(m["world"]["agents"]["manipulator"]["arm"]["x"],
              m["world"]["agents"]["manipulator"]["arm"]["y"]) for m in mending}  # fmt: skip
    assert len(hands) == 1  # nothing moves it meanwhile
    after = docks[len(mending):]
    assert after and all(m["active"]["repair"] is None for m in after)
    assert spent > 0 and hub.steering.results[-1]["outcome"] == "success"
    validator = jsonschema.Draft202012Validator(SCHEMA)
    for message in docks:
        validator.validate(message)


def test_an_action_while_the_world_mends_first_is_refused_not_kept_for_later():
    from types import SimpleNamespace

    from world.person import MENDING, Person

    person = Person("ada")
    person.run = SimpleNamespace(done=False, skill="manipulator.dock", phase="repair")
    assert person.act("insert") == MENDING and person.controls.actions == []
    person.run.phase = "drive"  # mended: the insert is taken
    assert person.act("insert") is None and person.controls.actions == ["insert"]

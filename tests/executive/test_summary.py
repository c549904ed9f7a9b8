"""The summary counts by the events' types: requests, takeovers and
take-backs each by their decision's kind, time and repairs by performer."""

import pytest

from arbitration.cost import DecisionKind, Prices
from arbitration.human import HumanHistory
from arbitration.performer import Performer
from arbitration.policies import Situation, get_policy, unarbitrated
from arbitration.system import Attempt, SystemModel
from executive.summary import Summary
from trees.events import AttemptEvent, DecisionEvent, EndEvent, TaskRef

DOCK = TaskRef("m/dock", "manipulator", "manipulator.dock")
SYSTEM_MODEL = SystemModel.from_attempts([Attempt(0, True, 30.0), Attempt(0, False, 20.0)])


def decision(kind, choice):
    if kind is DecisionKind.POLICY:
        situation = Situation(0, SYSTEM_MODEL, HumanHistory.from_times([5.0]))
        made = get_policy("principled").decide(situation)
        assert made.choice is choice  # a fast operator is asked, a slow one is not
        return made
    situation = Situation(0, None, HumanHistory(), prior=60.0)
    return unarbitrated(kind, choice, policy="principled", failures=0, reason=kind.value,
                        situation=situation)  # fmt: skip


def test_each_kind_of_change_is_counted_once_and_only_as_itself():
    summary = Summary()
    events = [
        (DecisionKind.SCRIPT, Performer.OPERATOR),
        (DecisionKind.POLICY, Performer.OPERATOR),
        (DecisionKind.TAKEOVER, Performer.OPERATOR),
        (DecisionKind.TAKE_BACK, Performer.SYSTEM),
        (DecisionKind.TAKE_BACK, Performer.SYSTEM),
    ]
    for kind, choice in events:
        summary.callback(DecisionEvent(1.0, DOCK, decision(kind, choice)))
    assert (summary.requests, summary.takeovers, summary.take_backs) == (1, 1, 2)


def test_time_repairs_and_cost_by_performer():
    summary = Summary(Prices(operator=2.0, teleoperated=0.5, autonomous=1.0, repair=100.0))
    attempts = [
        AttemptEvent(0.0, 10.0, DOCK, Performer.SYSTEM, None, 0, "catastrophic", ""),
        AttemptEvent(10.0, 14.0, DOCK, Performer.SYSTEM, None, 1, "failure", ""),
        AttemptEvent(14.0, 20.0, DOCK, Performer.OPERATOR, "ann", 0, "success", ""),
    ]
    for attempt in attempts:
        summary.callback(attempt)
    assert summary.system_time == 14.0 and summary.operator_time == 6.0
    assert summary.catastrophic == 1 and summary.attempts == 3
    counts = summary.skills["manipulator.dock"]
    assert counts.completed_by[Performer.OPERATOR] == 1 and counts.failures == 2
    assert summary.cost() == pytest.approx(2.5 * 6.0 + 1.0 * 14.0 + 100.0)
    assert Summary().cost() is None


@pytest.mark.parametrize(
    ("status", "cost"), [("SUCCESS", 20.0), ("FAILURE", 20.0 + 500.0), ("INTERRUPTED", 20.0)]
)
def test_a_failed_mission_adds_the_failure_price(status, cost):
    summary = Summary(Prices(operator=1.0, autonomous=1.0, failure=500.0))
    summary.callback(AttemptEvent(0.0, 20.0, DOCK, Performer.SYSTEM, None, 0, "failure", ""))
    assert summary.cost() == pytest.approx(20.0)  # no outcome yet
    summary.callback(EndEvent(status, 20.0, 0.0, 0, 1, 0.0))
    assert summary.spent_cost() == pytest.approx(20.0)
    assert summary.cost() == pytest.approx(cost)
    assert ("failed mission 500.0" in summary.text()) is (status == "FAILURE")


def test_a_failed_missions_summary_names_the_task_that_gave_up_and_why():
    from trees.events import GiveUpEvent, StalledEvent

    summary = Summary()
    system = Performer.SYSTEM
    summary.callback(AttemptEvent(0.0, 9.0, DOCK, system, None, 0, "failure", "misaligned"))
    summary.callback(AttemptEvent(9.0, 12.0, DOCK, system, None, 1, "aborted", "aborted"))
    assert summary.cause is None  # no end yet: nothing failed
    summary.callback(GiveUpEvent(12.0, DOCK, 2))
    summary.callback(EndEvent("FAILURE", 12.0, 0.0, 0, 2, 0.0))
    expected = (
        "m/dock (manipulator.dock) gave up after 2 attempts at t = 12.0 s; "
        "its last attempt (system, failure): misaligned"
    )
    assert summary.cause == expected and f"cause {expected}" in summary.text()
    stalled = Summary()
    stalled.callback(StalledEvent(30.0, "nothing can change"))
    stalled.callback(EndEvent("FAILURE", 30.0, 0.0, 0, 0, 0.0))
    assert stalled.cause == "stalled at t = 30.0 s: nothing can change"
    succeeded = Summary()
    succeeded.callback(GiveUpEvent(12.0, DOCK, 2))  # a selector's failed branch
    succeeded.callback(EndEvent("SUCCESS", 20.0, 0.0, 0, 2, 0.0))
    assert succeeded.cause is None and "cause" not in succeeded.text()


def test_a_failed_mission_with_no_task_giving_up_names_the_node_its_failure_began_at():
    from trees.events import HeaderEvent, StatusEvent

    tree = [{"id": "m", "parent": None, "kind": "Sequence", "name": "m"},
            {"id": "m/ok", "parent": "m", "kind": "Arbitrated", "name": "ok"},
            {"id": "m/quick", "parent": "m", "kind": "Timeout", "name": "quick"},
            {"id": "m/quick/dock", "parent": "m/quick", "kind": "Arbitrated", "name": "dock"}]
    summary = Summary()
    summary.callback(HeaderEvent("m", "m.yaml", 0, "principled", "novice", 0, "m#1", {},
                                 "BASELINE", 0.1, "", tree))  # fmt: skip
    summary.callback(StatusEvent(3.0, "m/ok", "RUNNING", "FAILURE"))  # earlier, not the cause
    summary.callback(StatusEvent(3.0, "m/ok", "FAILURE", "RUNNING"))
    summary.callback(StatusEvent(25.0, "m", "RUNNING", "FAILURE"))
    summary.callback(StatusEvent(25.0, "m/quick", "RUNNING", "FAILURE"))
    summary.callback(StatusEvent(25.0, "m/quick/dock", "RUNNING", "INVALID"))  # stopped
    summary.callback(EndEvent("FAILURE", 25.0, 0.0, 0, 1, 0.0))
    assert summary.cause == "m/quick (Timeout) failed at t = 25.0 s"
    alone = Summary()  # the root alone failed, or no tree to read: as before
    alone.callback(EndEvent("FAILURE", 25.0, 0.0, 0, 1, 0.0))
    assert alone.cause == "the tree's root failed"


def test_aborted_attempts_are_not_failures_and_every_repair_is_counted():
    from trees.events import RepairEvent

    summary = Summary(Prices())
    for event in [
        AttemptEvent(0.0, 10.0, DOCK, Performer.SYSTEM, None, 0, "failure", "missed"),
        AttemptEvent(10.0, 12.0, DOCK, Performer.SYSTEM, None, 1, "aborted", "aborted"),
        RepairEvent(12.0, 57.0, DOCK, Performer.OPERATOR, "the operator freed the stuck crane"),
        AttemptEvent(12.0, 80.0, DOCK, Performer.OPERATOR, "ann", 0, "success", "latched",
                     repair=45.0),
    ]:
        summary.callback(event)
    counts = summary.skills["manipulator.dock"]
    assert (counts.failures, counts.aborted, counts.catastrophic) == (1, 1, 0)
    text = summary.text()
    assert "repairs 1 (45.0 s)" in text  # a fix of the crane is a repair, though no price's
    assert "catastrophic failures 0" in text
    row = next(line for line in text.splitlines() if line.startswith("manipulator.dock"))
    assert row.split()[1:] == ["0", "1", "1", "1", "0"]


def test_the_skill_table_keeps_its_columns_in_line_for_a_long_skill_name():
    summary = Summary()
    summary.skills["manipulator.release"].failures = 2
    summary.skills["a_very_long_agent_name.and_its_action"].catastrophic = 1
    table = summary.text().split("\n\n")[1].splitlines()
    assert table[0].split() == ["skill", "by", "system", "by", "operator", "failures",
                                "aborted", "catastrophic"]  # fmt: skip
    # every column ends where its title does, the long name's row too
    ends = [table[0].index(title) + len(title) for title in ("by system", "catastrophic")]
    for row in table[1:]:
        assert len(row) == ends[1] and row[ends[0] - 1] in "0123456789"
    assert table[1].split() == ["a_very_long_agent_name.and_its_action", "0", "0", "0", "0", "1"]


def test_a_log_without_its_end_reads_as_not_ended_at_its_last_events_time():
    """A cut log's summary said `status None  sim time 0.0 s` beside the
    time it had spent: it is not ended, at the time of its last event."""
    from trees.events import StatusEvent

    summary = Summary(Prices(operator=1.0, autonomous=1.0))
    summary.callback(StatusEvent(0.0, "m", "INVALID", "RUNNING"))
    summary.callback(AttemptEvent(0.0, 20.0, DOCK, Performer.SYSTEM, None, 0, "success", ""))
    summary.callback(StatusEvent(25.5, "m/dock", "INVALID", "RUNNING"))
    assert summary.sim_time == 25.5 and summary.to_json()["sim_time"] == 25.5
    status = summary.text().splitlines()[1]
    assert status.startswith("status not ended (the log stops early)  sim time 25.5 s  ")
    summary.callback(EndEvent("SUCCESS", 30.0, 0.0, 0, 1, 0.0))
    assert summary.text().splitlines()[1].startswith("status SUCCESS  sim time 30.0 s  ")

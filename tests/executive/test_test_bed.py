"""The test bed end to end: repairs are logged as repairs and never reach
the models' data; pure autonomy has no human watching; the layouts the sweep
draws are drivable."""

import json
from pathlib import Path

import pytest

from arbitration.policies import get_policy
from arbitration.store import ModelStore
from executive.run import RunSpec, run_once

ROOT = Path(__file__).resolve().parents[2]
SQUARE = str(ROOT / "missions" / "square.yaml")


def events(path):
    return [json.loads(line) for line in Path(path).read_text().splitlines()]


def test_a_repair_is_its_own_event_and_no_part_of_any_record(tmp_path):
    # seed 10 under `principled`: a system dock drops its beam, the next dock
    # begins by recovering it (found by scanning seeds; any such seed will do)
    log = tmp_path / "run.jsonl"
    with ModelStore(":memory:") as store:
        run_once(RunSpec(SQUARE, seed=10), store=store, log_path=str(log))
        records = store.trials(run_id="square#1")
    lines = events(log)
    repairs = [e for e in lines if e["event"] == "repair"]
    assert repairs, "seed 10 no longer drops a beam: pick another seed"
    for repair in repairs:
        attempt = next(e for e in lines if e["event"] == "attempt"
                       and e["t_end"] >= repair["t_end"] and e["node"] == repair["node"])
        assert attempt["repair"] == round(repair["t_end"] - repair["t_start"], 6) > 0
        began = round(attempt["t_start"] + attempt["switch_wait"] + attempt["repair"], 6)
        # the store holds the attempt from the end of the repair on, and only that
        held = [a for r in records if r.node == attempt["node"] for a in r.attempts
                if a.t_start == began]
        assert len(held) == 1
        assert held[0].duration == round(attempt["t_end"] - began, 6)


def test_pure_autonomy_has_no_human_watching(tmp_path):
    assert get_policy("autonomous").operator_watches is False
    assert all(get_policy(name).operator_watches
               for name in ("principled", "operator", "threshold:2"))
    log = tmp_path / "auto.jsonl"
    # the expert notices a stuck crane in 3 s; under autonomy nobody looks
    result = run_once(RunSpec(SQUARE, seed=2968811710, operator="expert",
                              policy="autonomous"), log_path=str(log))
    assert result.crane_jams >= 1
    kinds = {e["kind"] for e in events(log) if e["event"] == "decision"}
    assert "takeover" not in kinds


def _operator_attempts(log_lines, name):
    return {(e["node"], round(e["t_start"] + e["switch_wait"] + e["repair"], 6)): e
            for e in log_lines if e["event"] == "attempt" and e["by"] == name}


@pytest.mark.parametrize("seed", [0, 15])  # each: the novice frees a stuck crane while docking
def test_every_recorded_operator_trial_is_their_own_working_time(tmp_path, seed):
    from executive.lab.sweep import _trials_against_floors
    from executive.run import MissionSession
    from world.floors import operator_floor

    log = tmp_path / "run.jsonl"
    with ModelStore(":memory:") as store:
        with MissionSession.prepare(RunSpec(SQUARE, seed=seed), store=store,
                                    log_path=str(log)) as session:
            result = session.run()
        person, world = session.runtime.operator, session.world
        trials = store.trials(operator="novice")
        looked_at, below = _trials_against_floors(store, result.run_id, world, person)
    lines = events(log)
    fixes = [e for e in lines if e["event"] == "repair" and "freed the stuck crane" in e["detail"]]
    assert fixes, f"seed {seed} no longer has the novice free a stuck crane: pick another"
    logged = _operator_attempts(lines, "novice")
    for trial in trials:
        for attempt in trial.attempts:
            # the log's attempt less its switch-in and its repair is the record, exactly
            event = logged.pop((trial.node, attempt.t_start))
            assert attempt.duration == round(
                event["t_end"] - event["t_start"] - event["switch_wait"] - event["repair"], 6)
    assert not logged, f"operator attempts in the log and in no record: {list(logged)}"
    # the dock that began by freeing the crane is the operator's docking alone: no
    # shorter than the curve's infimum at the fastest pace drawn there
    fixed = {e["node"] for e in fixes}
    docks = [t for t in trials if t.node in fixed and t.completed]
    assert docks
    for dock in docks:
        assert dock.duration >= operator_floor(world, dock.skill, dict(dock.params), person, 10)
    assert looked_at == sum(t.completed for t in trials) > 5 and below == 0


def test_a_move_cut_short_goes_back_the_way_it_came(tmp_path):
    # seed 161328693, noisy, `full`: a takeover and a take-back cut moves short
    # after a collision; the next attempt retraced a way back that no longer
    # was, and failed at once until the attempt limit
    log = tmp_path / "run.jsonl"
    result = run_once(RunSpec(SQUARE, seed=161328693, operator="noisy", policy="full"),
                      log_path=str(log))
    moves = [e for e in events(log) if e["event"] == "attempt"
             and e["skill"] == "manipulator.move"]
    cut = [e for e in moves if e["detail"] == "aborted"]
    assert cut, "no move is cut short on this seed any more: pick another"
    assert result.status == "SUCCESS"
    instant = [e for e in moves if e["outcome"] == "failure"
               and e["t_end"] - e["t_start"] - e["switch_wait"] < 0.5]
    assert not instant, instant

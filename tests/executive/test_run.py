"""Running missions in-process through `MissionSession`: reproducible logs,
the three kinds of change, operators who learn across missions, `inspect
--at` against the live tree, and the session's seams."""

import json
import os
from pathlib import Path

import pytest

from arbitration.performer import Performer
from arbitration.store import ModelStore
from executive import inspection
from executive.calibrate import calibrate
from executive.errors import BadInput
from executive.log import read_log
from executive.run import MissionSession, RunSpec, calibration_trials, open_store, run_once
from trees.events import AttemptEvent, DecisionEvent, StatusEvent
from trees.plan import load_plan
from trees.runtime import TreeRunner
from world import World

ROOT = Path(__file__).resolve().parent.parent.parent
SQUARE = str(ROOT / "missions" / "square.yaml")


def run_mission(mission, *, seed=0, operator="novice", policy=None, **seams):
    spec = RunSpec(mission, seed=seed, operator=operator, policy=policy)
    return run_once(spec, **seams)


def without_wall_clock(path):
    lines = []
    for line in Path(path).read_text().splitlines():
        event = json.loads(line)
        event = {k: v for k, v in event.items() if not k.startswith("wall_") and k != "started_at"}
        lines.append(json.dumps(event))
    return lines


def test_same_seed_same_log_other_seed_other_log(tmp_path):
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        run_mission(SQUARE, seed=seed, log_path=str(tmp_path / f"{name}.jsonl"))
    a, b, c = (without_wall_clock(tmp_path / f"{n}.jsonl") for n in "abc")
    assert a == b
    assert a != c
    raw = (tmp_path / "a.jsonl").read_text()
    assert '"started_at"' in raw and '"wall_seconds"' in raw  # only there does time differ


def test_header_and_end_of_the_log(tmp_path):
    log_path = tmp_path / "run.jsonl"
    result = run_mission(SQUARE, seed=0, log_path=str(log_path))
    log = read_log(str(log_path))
    header, end = log.events[0].to_json(), log.events[-1].to_json()
    assert header["event"] == "header" and end["event"] == "end"
    assert header["versions"]["pymunk"].startswith("7.4") and header["solver"] == "BASELINE"
    ids = [node["id"] for node in header["tree"]]
    assert "square/side[2]/dock_first" in ids and len(ids) == len(set(ids))
    assert end["status"] == result.status == "SUCCESS"
    assert end["attempts"] == sum(1 for e in log.events if e.EVENT == "attempt")
    assert end["sim_time"] == pytest.approx(result.sim_time)


def test_every_decision_line_has_the_same_keys_whatever_made_it(tmp_path):
    path = tmp_path / "run.jsonl"
    run_mission(SQUARE, seed=0, log_path=str(path))
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    decisions = [d for d in lines if d["event"] == "decision"]
    assert {d["kind"] for d in decisions} == {"script", "policy", "takeover"}
    assert len({tuple(d) for d in decisions}) == 1  # one key set, one order
    initiator = {"script": "script", "policy": "system", "takeover": "operator"}
    assert all(d["initiator"] == initiator[d["kind"]] for d in decisions)


def test_all_three_kinds_of_change_appear_across_seeds(tmp_path):
    initiators = set()
    for seed in range(5):
        path = tmp_path / f"{seed}.jsonl"
        run_mission(SQUARE, seed=seed, operator="novice", log_path=str(path))
        initiators |= {d.decision.initiator for d in read_log(str(path)).of(DecisionEvent)}
    assert initiators == {"script", "system", "operator"}


def first_dock_predictions(log):
    return [
        d.decision.e_t_h
        for d in log.of(DecisionEvent)
        if d.task.skill == "manipulator.dock"
        and d.decision.initiator == "system"
        and d.decision.failures == 0
    ]


def test_an_operator_learns_across_missions_sharing_a_store(tmp_path):
    store = str(tmp_path / "models.sqlite")
    predictions, shares, completed = [], [], 0
    for i in range(5):
        path = tmp_path / f"{i}.jsonl"
        run_mission(SQUARE, seed=10 + i, operator="novice", store=store, log_path=str(path))
        log = read_log(str(path))
        completed += sum(a.performer is Performer.OPERATOR and a.outcome == "success"
                         for a in log.of(AttemptEvent) if a.task.skill == "manipulator.dock")
        predictions.append(first_dock_predictions(log))
        docks = [d.decision for d in log.of(DecisionEvent) if d.task.skill == "manipulator.dock"]
        shares.append(sum(d.choice == "operator" for d in docks) / len(docks))
    assert predictions[0][0] == 60.0  # the mission's prior: no trial yet
    early = sum(predictions[0] + predictions[1]) / len(predictions[0] + predictions[1])
    late = sum(predictions[3] + predictions[4]) / len(predictions[3] + predictions[4])
    assert late < early
    assert len(set(shares)) > 1  # the share of dockings given to the operator changes
    with ModelStore(store) as models:
        trials = models.human_history("novice", "manipulator", "manipulator.dock").j
        assert trials == completed >= 1  # every completed operator dock, kept across runs
        assert len([r for r in models.runs() if not r.startswith("calibration:")]) == 5


class LiveSnapshots:
    """A test observer: after each tick's status changes, every node's status."""

    def __init__(self):
        self.root = None
        self.snapshots = {}

    def callback(self, event):
        if isinstance(event, StatusEvent):
            self.snapshots[event.t] = {b.node_id: b.status.name for b in self.root.iterate()}

    def flush(self):
        pass


def test_inspect_at_matches_the_live_tree(tmp_path):
    live = LiveSnapshots()
    path = tmp_path / "run.jsonl"
    spec = RunSpec(SQUARE, seed=2)
    with MissionSession.prepare(spec, log_path=str(path), observers=(live,)) as session:
        live.root = session.root  # prepared: the tree exists, nothing has run
        session.run()
    log = read_log(str(path))
    times = sorted(live.snapshots)
    assert len(times) > 20
    for t in times:
        assert inspection.state_at(log, t) == live.snapshots[t], t
    # between two recorded moments the tree is as it was at the first
    middle = (times[10] + times[11]) / 2
    assert inspection.state_at(log, middle) == live.snapshots[times[10]]


class CountingWorld(World):
    steps = 0

    def step(self):
        self.steps += 1
        super().step()


class CountingRunner(TreeRunner):
    def __init__(self):
        self.ticks = 0

    def tick(self, root):
        self.ticks += 1
        super().tick(root)


def test_the_sessions_seams_see_the_whole_run_and_change_nothing(tmp_path):
    plain, seamed = tmp_path / "plain.jsonl", tmp_path / "seamed.jsonl"
    run_mission(SQUARE, seed=5, log_path=str(plain))
    runner = CountingRunner()
    with MissionSession.prepare(
        RunSpec(SQUARE, seed=5),
        log_path=str(seamed),
        world_factory=CountingWorld,
        tree_runner=runner,
    ) as session:
        assert session.world.steps == 0 and runner.ticks == 0  # prepared, not run
        session.run()
    assert session.world.steps > 1000 and 10 < runner.ticks < session.world.steps
    statuses = sum(1 for line in seamed.read_text().splitlines() if '"status"' in line[:20])
    assert runner.ticks <= statuses  # a tick is only made when something can change
    assert without_wall_clock(plain) == without_wall_clock(seamed)


class InterruptingRunner(TreeRunner):
    """Ctrl-C as the world's clock passes `at`."""

    def __init__(self, at):
        self.at = at

    def step(self, world):
        super().step(world)
        if world.now >= self.at:
            raise KeyboardInterrupt


@pytest.mark.parametrize("policy", ["autonomous", "operator"])
def test_an_interrupted_run_logs_the_attempt_it_cut_short_and_why(tmp_path, policy):
    log = tmp_path / "run.jsonl"
    result = run_mission(SQUARE, seed=2, policy=policy, log_path=str(log),
                         tree_runner=InterruptingRunner(100.0))  # fmt: skip
    assert result.status == "INTERRUPTED"
    events = [json.loads(line) for line in log.read_text().splitlines()]
    attempts = [e for e in events if e["event"] == "attempt"]
    cut = attempts[-1]  # at 100 s an attempt of the performer's is under way
    assert (cut["outcome"], cut["detail"]) == ("aborted", "the run was interrupted")
    assert (cut["by"] == "system") == (policy == "autonomous")
    assert cut["t_end"] == pytest.approx(result.sim_time)
    assert [e for e in attempts[:-1] if e["outcome"] == "aborted"] == []
    assert events[-1]["event"] == "end" and events[-1]["attempts"] == len(attempts)


def test_bad_paths_fail_before_the_mission_starts(tmp_path):
    (tmp_path / "a_file").write_text("not a folder\n")
    with pytest.raises(BadInput, match="cannot write the log"):
        run_mission(SQUARE, log_path=str(tmp_path / "a_file" / "dir" / "log.jsonl"))
    with pytest.raises(BadInput, match="does not exist"):
        run_mission(SQUARE, store=str(tmp_path / "no" / "dir" / "s.sqlite"))
    with pytest.raises(BadInput, match="no operator profile 'nobody'"):
        run_mission(SQUARE, operator="nobody", log_path=str(tmp_path / "x.jsonl"))
    assert not (tmp_path / "x.jsonl").exists()  # nothing was started, nothing written
    with pytest.raises(BadInput, match="unknown policy"):
        run_mission(SQUARE, policy="bogus")


def test_a_damaged_log_is_read_up_to_the_damage(tmp_path):
    path = tmp_path / "run.jsonl"
    run_mission(SQUARE, seed=1, log_path=str(path))
    lines = path.read_text().splitlines(keepends=True)
    damaged = tmp_path / "damaged.jsonl"
    damaged.write_text("".join(lines[:40]) + lines[40][:15] + "\n" + "".join(lines[41:]))
    log = read_log(str(damaged))
    assert len(log.events) == 40
    assert log.damage.startswith(f"{damaged}:41: damaged line (")
    cut = tmp_path / "cut.jsonl"
    cut.write_text("".join(lines[:30]) + lines[30][:20])
    assert read_log(str(cut)).damage == f"{cut}:31: the last line is cut off"


def test_calibration_data_without_params_takes_those_of_its_node_s_task(tmp_path):
    plan = load_plan(SQUARE)
    old = {"agent": "manipulator", "skill": "manipulator.dock", "run_id": "square#1",
           "completed": True, "node": "square/side[2]/dock_second",
           "attempts": [{"duration": 9.0, "failures_before": 0, "outcome": "success",
                         "t_start": 0.0}]}  # fmt: skip
    lines = [
        old,  # written before trials kept params
        {**old, "node": "elsewhere/dock"},  # another mission's task
        {**old, "node": None},
        {**old, "params": {"side": 1, "end": "first"}},  # its own params win
        {**old, "skill": "manipulator.release"},  # a task of that node, not of this skill
    ]
    data = tmp_path / "old.jsonl"
    data.write_text("".join(json.dumps(line) + "\n" for line in lines))
    trials = calibration_trials(plan, str(data))
    assert [t.params and dict(t.params) for t in trials] == [
        {"side": 2, "end": "second"},
        None,
        None,
        {"side": 1, "end": "first"},
        None,
    ]
    assert all(t.run_id == "calibration:square#1" for t in trials)


def test_the_shipped_calibration_keys_the_dock_by_end_in_a_store_file(tmp_path):
    plan = load_plan(SQUARE)
    with open_store(str(tmp_path / "s.sqlite"), plan) as store:
        first = store.system_attempts("manipulator", "manipulator.dock", {"end": "first"})
        second = store.system_attempts("manipulator", "manipulator.dock", {"end": "second"})
        every = store.system_attempts("manipulator", "manipulator.dock")
    assert first and second and len(first) + len(second) == len(every)


def _calibration_stores_held() -> tuple[int, int]:
    from executive import run_inputs

    return len(run_inputs._CALIBRATED), len(run_inputs._INHERITED)


def test_a_forked_process_never_uses_the_calibration_store_it_inherited():
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from executive import run_inputs

    plan = load_plan(SQUARE)
    open_store(None, plan).close()  # the parent has read the calibration once
    inherited = run_inputs._calibrated(plan, plan.calibration)
    fork = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(1, mp_context=fork) as child:
        # the child set the parent's store aside, untouched, before anything ran
        assert child.submit(_calibration_stores_held).result() == (0, len(run_inputs._CALIBRATED))
        # and reads the calibration into a store of its own
        assert child.submit(run_mission, SQUARE, seed=3).result().status == "SUCCESS"
        assert child.submit(_calibration_stores_held).result()[0] == 1
    assert run_inputs._calibrated(plan, plan.calibration) is inherited  # the parent's is its own


def test_calibrate_writes_each_trial_with_its_task_s_params(tmp_path):
    out = tmp_path / "calibration.jsonl"
    calibrate(SQUARE, runs=1, out=str(out), seed=5)
    tasks = {task.id: dict(task.params) for task in load_plan(SQUARE).tasks()}
    trials = [json.loads(line) for line in out.read_text().splitlines()]
    assert trials and all(t["params"] == tasks[t["node"]] for t in trials)


def test_a_first_run_that_looked_before_another_s_import_imports_nothing(tmp_path, monkeypatch):
    # Issue 28: runs starting at once all saw no calibration, then each
    # imported it. Here every run's first look is stale (another process
    # imported after it): the import itself must find the calibration.
    plan = load_plan(SQUARE)
    path = str(tmp_path / "s.db")
    monkeypatch.setattr(ModelStore, "runs", lambda self: [])
    for _ in range(3):
        open_store(path, plan).close()
    monkeypatch.undo()
    with ModelStore(path) as store:
        assert store.counts()["trials"] == len(calibration_trials(plan, plan.calibration))


def test_a_misspelt_policy_or_operator_gets_a_did_you_mean(tmp_path):
    from tests.executive.test_cli import executive

    policy = executive("run", "square", "--policy", "princpled")
    assert policy.returncode == 2 and "(did you mean 'principled'?)" in policy.stderr
    operator = executive("run", "square", "--operator", "novise")
    assert operator.returncode == 2 and "(did you mean 'novice'?)" in operator.stderr
    sweep = executive("sweep", "square", "--policies", "principled,lookahed", "--runs", "1",
                      "--out", tmp_path / "o")  # fmt: skip
    assert sweep.returncode == 2 and "(did you mean 'lookahead'?)" in sweep.stderr


def test_run_json_is_the_summary_as_one_object(tmp_path):
    from tests.executive.test_cli import executive

    text = executive("run", "square", "--log", tmp_path / "a.jsonl")
    shown = executive("run", "square", "--json", "--log", tmp_path / "b.jsonl")
    assert shown.returncode == text.returncode == 0
    summary = json.loads(shown.stdout)
    assert summary["status"] == "SUCCESS" and summary["mission"] == "square"
    assert f"sim time {summary['sim_time']:.1f} s" in text.stdout
    dock = summary["skills"]["manipulator.dock"]
    row = next(line for line in text.stdout.splitlines() if line.startswith("manipulator.dock"))
    assert row.split()[1:] == [str(dock[k]) for k in
                               ("by_system", "by_operator", "failures", "aborted", "catastrophic")]
    assert f"repairs {summary['repairs']} ({summary['repair_time']:.1f} s)" in text.stdout


def test_a_log_in_a_new_folder_is_written_with_its_folders(tmp_path, monkeypatch):
    # the README's `executive run missions/square.yaml --log runs/square.jsonl`
    # runs in an empty folder: runs/ is made
    monkeypatch.chdir(tmp_path)
    run_mission(SQUARE, log_path=os.path.join("runs", "deep", "square.jsonl"))
    lines = (tmp_path / "runs" / "deep" / "square.jsonl").read_text().splitlines()
    assert '"header"' in lines[0] and '"end"' in lines[-1]

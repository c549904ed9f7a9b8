"""The lookahead policy in a whole mission: every decision it makes logs its
terms (and no other policy's does), the tasks ahead come from the tree,
`inspect` shows the terms, and a fatigued operator's run is reproducible."""

import json
from pathlib import Path

from executive import inspection
from executive.log import read_log
from executive.run import RunSpec, run_once
from trees.profiles import load_operator_profiles

ROOT = Path(__file__).resolve().parent.parent.parent
SQUARE = str(ROOT / "missions" / "square.yaml")
TERMS = {
    "model_time", "predictive_sd", "operator_factor", "learning_slope", "practice_value",
    "information_value", "fatigue_factor", "recent_work", "expected_wait", "tasks_ahead",
    "expected_saving", "take_back_after",
}  # fmt: skip


def _decisions(path):
    return [e for e in map(json.loads, Path(path).read_text().splitlines())
            if e["event"] == "decision"]  # fmt: skip


def test_lookahead_logs_every_term_and_other_policies_none(tmp_path):
    run_once(RunSpec(SQUARE, seed=2, operator="tired", policy="lookahead"),
             log_path=str(tmp_path / "look.jsonl"))  # fmt: skip
    run_once(RunSpec(SQUARE, seed=2, operator="tired"), log_path=str(tmp_path / "paper.jsonl"))
    look = _decisions(tmp_path / "look.jsonl")
    by_policy = [d for d in look if d["kind"] == "policy"]
    assert by_policy and all(set(d["lookahead"]) == TERMS for d in by_policy)
    # every decision line has the same keys (docs/design.md): the others' terms are null
    assert all(d["lookahead"] is None for d in look if d["kind"] != "policy")
    paper = _decisions(tmp_path / "paper.jsonl")
    assert all(d["lookahead"] is None for d in paper)
    assert {tuple(d) for d in [*look, *paper]} == {tuple(look[0])}
    # the square has 32 arbitrated tasks: the first dock's decision sees the
    # 29 after the first acquisition, brace and itself; the last, the release
    # and the move after it
    docks = [d for d in by_policy if d["skill"] == "manipulator.dock"]
    assert docks[0]["lookahead"]["tasks_ahead"] == 29.0
    assert docks[-1]["lookahead"]["tasks_ahead"] == 2.0
    table = inspection.decisions_table(read_log(str(tmp_path / "look.jsonl")))
    assert table.splitlines()[0].split()[-6:] == ["practice", "info", "fatigue", "wait", "sd",
                                                  "factor"]  # fmt: skip
    plain = inspection.decisions_table(read_log(str(tmp_path / "paper.jsonl")))
    assert "practice" not in plain


def test_a_tired_operators_lookahead_run_reproduces(tmp_path):
    logs = []
    for name in ("a", "b"):
        path = tmp_path / f"{name}.jsonl"
        run_once(RunSpec(SQUARE, seed=5, operator="tired", policy="lookahead:no-practice"),
                 log_path=str(path))  # fmt: skip
        logs.append([json.loads(line) for line in path.read_text().splitlines()])
    for log in logs:  # wall-clock keys aside, the whole log is the same
        for event in log:
            for key in [k for k in event if k.startswith("wall_") or k == "started_at"]:
                del event[key]
    assert logs[0] == logs[1]
    decisions = [e for e in logs[0] if e["event"] == "decision" and e["lookahead"]]
    assert any(d["lookahead"]["recent_work"] > 0.2 for d in decisions)


def test_the_unseen_profiles_run_under_lookahead():
    # docs/lookahead.md's generalisation sweep reads them: they must load and run
    profiles = ROOT / "tests" / "arbitration" / "data" / "unseen_profiles.yaml"
    result = run_once(RunSpec(SQUARE, seed=1, operator=f"{profiles}:specialist",
                              policy="lookahead"))  # fmt: skip
    assert result.sim_time > 0
    assert set(load_operator_profiles(str(profiles))) == {"specialist", "fast_learner", "steady"}


def test_a_task_of_its_own_lookahead_policy_runs_under_another_mission_policy(tmp_path):
    text = Path(SQUARE).read_text(encoding="utf-8")
    old = "          params: {side: $side, end: first}\n        - selector: first_node"
    assert text.count(old) == 1
    new = old.replace("\n", "\n          policy: lookahead\n", 1)
    mission = tmp_path / "square.yaml"
    mission.write_text(
        text.replace(old, new).replace(
            "calibration: calibration/square.jsonl",
            f"calibration: {Path(SQUARE).parent / 'calibration' / 'square.jsonl'}",
        ),
        encoding="utf-8",
    )
    log = tmp_path / "run.jsonl"
    result = run_once(RunSpec(str(mission), seed=0, policy="principled"), log_path=str(log))
    assert result.status in ("SUCCESS", "FAILURE")
    decisions = [json.loads(line) for line in log.read_text().splitlines()
                 if '"event":"decision"' in line and "acquire_first" in line]
    assert decisions and all(d["policy"] == "lookahead" for d in decisions if d["kind"] == "policy")


def test_the_missions_scheduled_after_this_one_are_ahead_too(tmp_path):
    log = tmp_path / "ahead.jsonl"
    run_once(RunSpec(SQUARE, seed=2, operator="expert", policy="lookahead", missions_ahead=2),
             log_path=str(log))  # fmt: skip
    header = json.loads(log.read_text().splitlines()[0])
    assert header["missions_ahead"] == 2
    docks = [d for d in _decisions(log) if d["kind"] == "policy" and d["skill"].endswith("dock")]
    assert docks[0]["lookahead"]["tasks_ahead"] == 29.0 + 2 * 32
    assert docks[-1]["lookahead"]["tasks_ahead"] == 2.0 + 2 * 32


def test_a_plan_priced_again_at_another_speed_is_the_plan_walked_at_it(tmp_path, monkeypatch):
    """The rollout prices a plan at the information value's speeds again
    from its walk at the model's speed (Rollout._repriced) where no task of
    the skill is decided otherwise: every decision of a campaign's first
    mission, every term to the last bit, is that of walking each plan."""
    from arbitration.lookahead.rollout import Rollout

    priced_again = []
    reprice = Rollout._repriced

    def counted(self, *args):
        plan = reprice(self, *args)
        priced_again.append(plan is not None)
        return plan

    spec = RunSpec(SQUARE, seed=6, operator="novice", policy="lookahead", missions_ahead=3)
    monkeypatch.setattr(Rollout, "_repriced", counted)
    run_once(spec, log_path=str(tmp_path / "priced.jsonl"))
    monkeypatch.setattr(Rollout, "_repriced", lambda self, *args: None)
    run_once(spec, log_path=str(tmp_path / "walked.jsonl"))
    assert sum(priced_again) > 100 and not all(priced_again)  # both ways were taken
    assert _decisions(tmp_path / "priced.jsonl") == _decisions(tmp_path / "walked.jsonl")


HEAVY_TAILED = str(ROOT / "tests" / "arbitration" / "data" / "heavy_tailed.yaml") + ":heavy_tailed"


def test_lookahead_cuts_an_operators_trial_at_its_own_deadline(tmp_path):
    """An operator whose trials now and then run many times their usual
    length (a profile of the tests' own): each trial `lookahead` takes back
    was cut within one control step of the deadline its decision logged,
    counted on the operator's working time, and the system finished the
    task."""
    path = tmp_path / "heavy.jsonl"
    run_once(RunSpec(SQUARE, seed=1, operator=HEAVY_TAILED, policy="lookahead"),
             log_path=str(path))  # fmt: skip
    log = [json.loads(line) for line in path.read_text().splitlines()]
    step = log[0]["control_dt"]
    backs = [i for i, e in enumerate(log) if e["event"] == "decision" and e["kind"] == "take_back"]
    assert len(backs) == 2
    for i in backs:
        node = log[i]["node"]
        asked = [e for e in log[:i] if e["event"] == "decision" and e["node"] == node
                 and e["choice"] == "operator" and e["kind"] == "policy"]  # fmt: skip
        deadline = asked[-1]["lookahead"]["take_back_after"]
        assert deadline > asked[-1]["lookahead"]["model_time"]
        cut = [e for e in log[:i] if e["event"] == "attempt" and e["node"] == node][-1]
        assert cut["outcome"] == "aborted" and cut["by"] == "heavy_tailed"
        worked = cut["t_end"] - cut["t_start"] - cut["switch_wait"]
        assert deadline <= worked + 1e-9 < deadline + step + 1e-6
        assert f"deadline {deadline:.1f} s" in log[i]["reason"]
        after = [e for e in log[i:] if e["event"] == "attempt" and e["node"] == node]
        assert after[0]["by"] == "system" and after[-1]["outcome"] == "success"
    assert log[-1]["event"] == "end"

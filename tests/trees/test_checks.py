"""Static checks before a run (trees.checks) and the JSON Schema's registry:
what `validate` and an editor report, at which lines."""

import copy
import json
import subprocess
import sys
import textwrap
from pathlib import Path
from types import MappingProxyType

import jsonschema
import pytest
import yaml

from tests.trees.test_language import CALIBRATION, HEADER, errors_of, line_of, warnings_of
from trees.jsonschema import mission_schema
from world.actions import ACTIONS, SIDES, ActionSpec, declare, withdraw
from world.facts import AtStation, Contract, GripEmpty

ROOT = Path(__file__).resolve().parent.parent.parent
NO_CALIBRATION = HEADER.replace(f"calibration: {CALIBRATION}\n", "")

SAME_AGENT = """
tree:
  sequence: s
  children:
    - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
    - parallel: both
      children:
        - {task: dock, skill: manipulator.dock, params: {side: 0, end: first}}
        - sequence: other
          children:
            - {task: look, skill: eye.acquire, params: {side: 0, end: first}}
            - {task: move, skill: manipulator.move, params: {side: 0}}
"""


def test_one_agent_in_two_branches_of_a_parallel_is_an_error_at_both():
    message = (
        "agent manipulator is in two branches of parallel 'both': task 'dock' "
        "(manipulator.dock) and task 'move' (manipulator.move); an agent does one thing at a "
        "time, so put them in one branch, in order"
    )
    assert errors_of(SAME_AGENT) == [
        f"m.yaml:{line_of(SAME_AGENT, 'task: dock')}:11: {message}",
        f"m.yaml:{line_of(SAME_AGENT, 'task: move')}:15: {message}",
    ]


def test_agents_in_branches_of_their_own_are_fine():
    apart = SAME_AGENT.replace(
        "manipulator.move, params: {side: 0}", "crane.brace, params: {side: 0, end: first}"
    )
    assert warnings_of(apart) == []


REACTIVE = """
tree:
  sequence: side
  memory: false
  children:
    - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
    - {task: look, skill: eye.acquire, params: {side: 0, end: first}}
    - sequence: then
      children:
        - {task: brace, skill: crane.brace, params: {side: 0, end: first}}
    - {task: dock, skill: manipulator.dock, params: {side: 0, end: first}}
"""


def test_a_reactive_composite_may_hold_tasks_in_its_last_child_only():
    # every tick starts again from the first child: a finished task would run
    # again (a sequence over four tasks grasped twenty times, then failed)
    found = errors_of(REACTIVE)
    assert [f.split(":")[1] for f in found] == [
        str(line_of(REACTIVE, f"task: {name}")) for name in ("grasp", "look", "brace")
    ]
    assert "sequence 'side' has memory: false" in found[0] and "task 'grasp'" in found[0]
    assert "put only conditions before its last child" in found[0]
    # a guard before the one task is what a reactive sequence is for
    guarded = """
tree:
  sequence: guarded
  memory: false
  children:
    - {condition: braced, check: braced, params: {side: 0, end: first}}
    - {task: dock, skill: manipulator.dock, params: {side: 0, end: first}}
"""
    for fine in (guarded, REACTIVE.replace("  memory: false\n", "", 1)):  # or with memory
        assert not any("memory: false" in w for w in warnings_of(fine))  # and no error raised


IMPOSSIBLE = """
tree:
  sequence: s
  children:
    - {task: grasp, skill: manipulator.grasp, params: {side: 2}}
    - {task: dock, skill: manipulator.dock, params: {side: 2, end: second}}
    - {task: move, skill: manipulator.move, params: {side: 0}}
"""


def test_an_ordering_whose_preconditions_cannot_hold_is_a_warning_at_its_task():
    line = line_of(IMPOSSIBLE, "task: grasp")
    assert warnings_of(IMPOSSIBLE) == [
        f"m.yaml:{line}:7: task 'grasp' (manipulator.grasp side=2) cannot succeed where it "
        "runs: by then the manipulator is at side 0's station, not side 2's, so every attempt "
        "would fail",
        f"m.yaml:{line + 1}:7: task 'dock' (manipulator.dock side=2 end=second) cannot succeed "
        "where it runs: by then beam 2's first end is not docked yet, so every attempt would "
        "fail",
        f"m.yaml:{line + 2}:7: task 'move' (manipulator.move side=0) cannot succeed where it "
        "runs: by then the gripper holds beam 2 still, so every attempt would fail",
    ]


@pytest.fixture
def wave():
    """A throwaway skill, declared for one test and withdrawn after it: the
    manipulator waves at side `side`'s station, with nothing in its grip."""
    spec = ActionSpec(
        agent="manipulator",
        action="wave",
        params=MappingProxyType({"side": int}),
        allowed=MappingProxyType({"side": SIDES}),
        description="wave at side `side`'s station",
        contract=Contract(needs=(AtStation("manipulator"), GripEmpty()), end=None),
    )
    declare(spec)
    yield spec
    withdraw(spec.skill)
    assert spec.skill not in ACTIONS


def test_a_skill_is_checked_by_what_it_declares_alone(wave):
    tree = """
    tree:
      sequence: s
      children:
        - {task: hello, skill: manipulator.wave, params: {side: 0}, operator_prior: 5.0}
        - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
        - {task: again, skill: manipulator.wave, params: {side: 0}, operator_prior: 5.0}
        - {task: there, skill: manipulator.wave, params: {side: 1}, operator_prior: 5.0}
    """
    assert warnings_of(tree) == [
        f"m.yaml:{line_of(tree, 'task: again')}:7: task 'again' (manipulator.wave side=0) "
        "cannot succeed where it runs: by then the gripper holds beam 0 still, so every "
        "attempt would fail",
        f"m.yaml:{line_of(tree, 'task: there')}:7: task 'there' (manipulator.wave side=1) "
        "cannot succeed where it runs: by then the manipulator is at side 0's station, not "
        "side 1's, so every attempt would fail",
    ]
    schema = mission_schema()
    assert "manipulator.wave" in schema["definitions"]["TaskNode"]["properties"]["skill"]["enum"]


def test_an_acquisition_loses_the_eyes_other_estimates():
    # world/skills_eye.py: the eye moves to acquire, and holds only its newest
    # estimate; a dock the system must do needs its own end's
    tree = """
    tree:
      sequence: s
      children:
        - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
        - {task: look_first, skill: eye.acquire, params: {side: 0, end: first}}
        - {task: look_second, skill: eye.acquire, params: {side: 0, end: second}}
        - {task: dock, skill: manipulator.dock, params: {side: 0, end: first}, mode: autonomous}
    """
    assert warnings_of(tree) == [
        f"m.yaml:{line_of(tree, 'task: dock')}:7: task 'dock' (manipulator.dock side=0 "
        "end=first) cannot succeed where it runs: by then no pose estimate of beam 0's first "
        "end (acquire it first), so every attempt would fail",
    ]


def test_a_grasp_with_a_full_grip_at_the_wrong_station_is_told_what_it_is_refused_for():
    # both needs fail: the first declared is the controller's first refusal
    tree = """
    tree:
      sequence: s
      children:
        - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
        - {task: again, skill: manipulator.grasp, params: {side: 1}}
    """
    (warning,) = warnings_of(tree)
    assert "by then the gripper holds beam 0 still" in warning


def test_a_selector_is_fine_when_one_branch_is_and_force_success_is_quiet():
    tree = """
    tree:
      sequence: s
      children:
        - selector: either
          children:
            - {task: wrong, skill: manipulator.grasp, params: {side: 1}}
            - {task: right, skill: manipulator.grasp, params: {side: 0}}
        - force_success: try
          child: {task: move_wrong, skill: manipulator.move, params: {side: 3}}
    """
    assert warnings_of(tree) == []


def test_the_bundled_missions_and_examples_have_no_warnings():
    from trees.plan import load_plan

    for path in [*ROOT.glob("missions/*.yaml"), *ROOT.glob("missions/examples/*.yaml")]:
        if path.name != "operators.yaml":
            assert load_plan(str(path)).warnings == (), path


def test_a_missing_calibration_and_a_missing_prior_are_warnings():
    header = NO_CALIBRATION.replace("  manipulator.dock: {operator_prior: 60.0}\n", "")
    tree = """
    tree:
      sequence: s
      children:
        - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
        - {task: look, skill: eye.acquire, params: {side: 0, end: first}}
        - {task: dock, skill: manipulator.dock, params: {side: 0, end: first}}
        - {task: dock2, skill: manipulator.dock, params: {side: 0, end: first}}
    """
    line = line_of(tree, "task: dock,", header)
    assert warnings_of(tree, header) == [
        "m.yaml:1:1: no `calibration:`: the system model has no data, so the principled policy "
        "never hands a task to the operator (the system attempts every task, failures or "
        "not, until its own attempts calibrate it); "
        "make the data with `executive calibrate` and name the file here",
        f"m.yaml:{line}:27: manipulator.dock has no operator_prior (in `skills:` or on the "
        "task): before the operator's first trial of it the policy has no estimate of their "
        "time, so it never hands them the task (unless the model store has other operators' "
        "trials)",
    ]


DOCK_TREE = """
tree:
  sequence: s
  children:
    - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
    - {task: dock, skill: manipulator.dock, params: {side: 0, end: first}}
"""


def test_an_empty_calibration_file_is_warned_of_at_its_key(tmp_path):
    # Before: `ok`, no warning, while a mission with no `calibration:` gets one.
    (tmp_path / "none.jsonl").write_text("\n")
    header = HEADER.replace(f"calibration: {CALIBRATION}", "calibration: none.jsonl")
    path = tmp_path / "m.yaml"
    path.write_text(header + DOCK_TREE)
    from trees.plan import load_plan

    warnings = [str(w) for w in load_plan(str(path), read_calibration=True).warnings]
    assert warnings == [
        f"{path}:3:1: calibration file none.jsonl holds no attempts: the system model has no "
        "data, so the principled policy never hands a task to the operator (the system attempts "
        "every task, failures or not, until its own attempts calibrate it); make the data with "
        "`executive calibrate` and name the file here"
    ]


def test_an_empty_calibration_value_is_warned_of_at_its_key_not_at_1_1():
    header = HEADER.replace(f"calibration: {CALIBRATION}", "calibration:")
    [warning] = warnings_of(DOCK_TREE, header)
    assert warning.startswith("m.yaml:3:1: `calibration:` names no file: the system model has")


def test_the_model_warnings_concern_only_tasks_a_model_policy_decides():
    header = NO_CALIBRATION
    tree = """
    policy: {name: autonomous}
    tree:
      sequence: s
      children:
        - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
        - {task: dock, skill: manipulator.dock, params: {side: 0, end: first}, mode: operator}
    """
    assert warnings_of(tree, header) == []


@pytest.mark.parametrize("policy", ["lookahead:no-fatigue", "lookahead:no-practice+no-transfer"])
def test_a_variant_of_a_model_policy_is_warned_of_a_missing_calibration(policy):
    tree = f"""
    policy: {{name: "{policy}"}}
    tree:
      sequence: s
      children:
        - {{task: dock, skill: manipulator.dock, params: {{side: 0, end: first}}}}
    """
    said = f"no `calibration:`: the system model has no data, so the {policy} policy"
    assert any(said in warning for warning in warnings_of(tree, NO_CALIBRATION))


def executive(*args, cwd):
    return subprocess.run([sys.executable, "-m", "executive", *args], cwd=cwd,
                          capture_output=True, text=True)  # fmt: skip


def test_validate_prints_warnings_and_exits_0_and_strict_makes_them_errors(tmp_path):
    path = tmp_path / "order.yaml"
    path.write_text(HEADER + textwrap.dedent(IMPOSSIBLE))
    loose = executive("validate", "order.yaml", cwd=tmp_path)
    assert loose.returncode == 0
    assert loose.stdout == "order.yaml: ok (3 tasks, 3 warnings)\n"
    lines = loose.stderr.splitlines()
    assert len(lines) == 3 and all(": warning: task '" in line for line in lines)
    strict = executive("validate", "--strict", "order.yaml", cwd=tmp_path)
    assert strict.returncode == 2 and strict.stdout == ""
    assert strict.stderr.splitlines() == [line.replace("warning: ", "") for line in lines]


def test_validate_reports_the_same_agent_parallel_with_exit_2(tmp_path):
    (tmp_path / "par.yaml").write_text(HEADER + textwrap.dedent(SAME_AGENT))
    result = executive("validate", "par.yaml", cwd=tmp_path)
    assert result.returncode == 2
    assert [line.split(":")[1] for line in result.stderr.splitlines()] == [
        str(line_of(SAME_AGENT, "task: dock")),
        str(line_of(SAME_AGENT, "task: move")),
    ]


# -- the JSON Schema ----------------------------------------------------------
@pytest.fixture(scope="module")
def validator():
    command = [sys.executable, "-m", "executive", "schema"]
    schema = json.loads(subprocess.run(command, capture_output=True, text=True, check=True).stdout)
    jsonschema.Draft7Validator.check_schema(schema)
    assert schema == json.loads(json.dumps(mission_schema()))
    return jsonschema.Draft7Validator(schema)


def square():
    return yaml.safe_load((ROOT / "missions" / "square.yaml").read_text())


def errors(validator, data):
    return [(list(e.absolute_path), e.message) for e in validator.iter_errors(data)]


def test_the_schema_accepts_every_bundled_mission_and_example(validator):
    for path in [*ROOT.glob("missions/*.yaml"), *ROOT.glob("missions/examples/*.yaml")]:
        if path.name != "operators.yaml":
            assert errors(validator, yaml.safe_load(path.read_text())) == [], path


def test_the_schema_rejects_an_unknown_policy_skill_and_agent_at_their_keys(validator):
    data = square()
    data["policy"]["name"] = "principal"
    assert [p for p, _ in errors(validator, data)] == [["policy", "name"]]
    data = square()
    data["subtrees"]["side_of_square"]["tree"]["children"][3]["skill"] = "manipulator.dokc"
    ((path, message),) = errors(validator, data)
    assert path == ["subtrees", "side_of_square", "tree", "children", 3, "skill"]
    assert "'manipulator.dokc' is not one of" in message
    data = square()
    data["agents"] = ["drone"]
    assert errors(validator, data) == [
        (["agents", 0], "'drone' is not one of ['manipulator', 'crane', 'eye']")
    ]
    data = square()
    data["skills"]["manipulator.dokc"] = {}
    assert [p for p, _ in errors(validator, data)] == [["skills"]]


@pytest.mark.parametrize("name", ["lookahead", "lookahead:no-fatigue", "threshold:3", "full",
                                  "lookahead:no-practice+no-information", "oracle"])
def test_the_schema_accepts_every_policy_validate_accepts(validator, name):
    from arbitration.policies import get_policy

    get_policy(name)
    data = square()
    data["policy"]["name"] = name
    assert errors(validator, data) == []


@pytest.mark.parametrize("name", ["lookahead:fatigue", "lookahead[:no-PART+...]", "threshold:K",
                                  "lookahead:", "", " "])
def test_the_schema_refuses_a_policy_validate_refuses(validator, name):
    from arbitration.policies import get_policy

    with pytest.raises(ValueError):
        get_policy(name)
    data = square()
    data["policy"]["name"] = name
    assert [p for p, _ in errors(validator, data)] == [["policy", "name"]]


def test_the_schema_points_at_a_bad_key_inside_a_node_and_at_bad_values(validator):
    data = square()
    tree = data["subtrees"]["side_of_square"]["tree"]
    tree["children"][3]["parms"] = {}
    assert errors(validator, data) == [
        (["subtrees", "side_of_square", "tree", "children", 3],
         "Additional properties are not allowed ('parms' was unexpected)")
    ]  # fmt: skip
    data = square()
    data["subtrees"]["side_of_square"]["tree"]["children"][1]["params"]["end"] = "middle"
    assert [p for p, _ in errors(validator, data)] == [
        ["subtrees", "side_of_square", "tree", "children", 1, "params", "end"]
    ]
    data = square()
    data["subtrees"]["side_of_square"]["tree"]["children"][7]["params"]["end"] = "first"
    ((path, message),) = errors(validator, data)
    assert path[-1] == "params" and "'end' was unexpected" in message  # release has no end
    data = copy.deepcopy(square())
    data["tree"] = {"condition": "c", "check": "dockd", "params": {"side": 0, "end": "first"}}
    assert [p for p, _ in errors(validator, data)] == [["tree", "check"]]



@pytest.mark.parametrize(("name", "said"), [
    ('"lookahead:"', "policy 'lookahead:': no setting after ':' (write 'lookahead' for every"),
    ('""', "the policy name is empty; valid policies: principled, "),
])  # fmt: skip
def test_a_missions_empty_policy_or_lookahead_colon_is_a_located_error(name, said):
    """`lookahead:` ran as lookahead, labelled as if another policy."""
    from trees.errors import MissionError
    from trees.plan import load_plan

    task = "{task: t, skill: manipulator.dock, params: {side: 0, end: first}}"
    text = f"mission: m\nagents: [manipulator]\npolicy: {{name: {name}}}\ntree: {task}\n"
    with pytest.raises(MissionError) as caught:
        load_plan("m.yaml", text=text)
    assert [e for e in map(str, caught.value.errors) if e.startswith("m.yaml:3:")] == [
        f"m.yaml:3:16: {said}" + str(caught.value.errors[0]).partition(said)[2]
    ]

"""The mission language beyond sequences and tasks: node kinds, settings
per task, subtree defaults, structures of 3 to 8 sides, and the messages
that go with them (issue 13)."""

import textwrap
from pathlib import Path

import pytest
from py_trees.common import Status

from arbitration.policies import get_policy
from arbitration.store import ModelStore
from tests.trees.fakes import FakeOperator, FakeWorld, LineRecorder, ScriptedPolicy
from trees import nodes
from trees.arbitrated import STOPPED_BY_TREE
from trees.compiler import compile_node, compile_plan, setup_tree
from trees.errors import MissionError
from trees.events import EventStream
from trees.plan import PlanNode, load_plan
from trees.runtime import Runtime, TreeRunner
from trees.status import StatusTracker

ROOT = Path(__file__).resolve().parent.parent.parent
CALIBRATION = str(ROOT / "missions" / "calibration" / "square.jsonl")
HEADER = f"""mission: m
agents: [manipulator, crane, eye]
calibration: {CALIBRATION}
skills:
  manipulator.grasp: {{mode: operator}}
  manipulator.dock: {{operator_prior: 60.0}}
  eye.acquire: {{operator_prior: 20.0}}
  crane.brace: {{operator_prior: 40.0}}
  manipulator.release: {{operator_prior: 8.0}}
  manipulator.move: {{operator_prior: 45.0}}
"""


def plan_of(tree: str, header: str = HEADER):
    return load_plan("m.yaml", header + textwrap.dedent(tree))


def errors_of(tree: str, header: str = HEADER) -> list[str]:
    with pytest.raises(MissionError) as info:
        plan_of(tree, header)
    return [str(e) for e in info.value.errors]


def warnings_of(tree: str, header: str = HEADER) -> list[str]:
    return [str(w) for w in plan_of(tree, header).warnings]


def line_of(text: str, needle: str, header: str = HEADER) -> int:
    """The 1-based line of the mission where `needle` first appears."""
    lines = (header + textwrap.dedent(text)).splitlines()
    return next(i for i, line in enumerate(lines, 1) if needle in line)


# -- node kinds compile to py_trees' classes --------------------------------
ALL_KINDS = """
tree:
  sequence: s
  children:
    - {condition: c, check: holding, params: {side: 0}}
    - retry: r
      attempts: 3
      child: {task: g, skill: manipulator.grasp, params: {side: 0}}
    - timeout: t
      seconds: 30
      child: {task: a, skill: eye.acquire, params: {side: 0, end: first}}
    - invert: i
      child: {condition: d, check: docked, params: {side: 0, end: first}}
    - force_success: fs
      child: {condition: b, check: braced, params: {side: 0, end: first}}
    - force_failure: ff
      child: {condition: at, check: at_station, params: {side: 0}}
    - once: o
      child: {condition: q, check: acquired, params: {side: 0, end: first}}
    - selector: sel
      memory: false
      children:
        - {condition: h, check: holding, params: {side: 1}}
    - parallel: p
      success: 2
      children:
        - {task: a2, skill: eye.acquire, params: {side: 0, end: second}}
        - {task: b2, skill: crane.brace, params: {side: 0, end: second}}
"""


def test_every_node_kind_compiles_to_its_py_trees_class_with_its_settings():
    root = compile_plan(plan_of(ALL_KINDS))
    assert root.memory is True  # the default; `sel` below sets memory: false
    kinds = {c.name: type(c).__name__ for c in root.children}
    assert kinds == {
        "c": "Condition",
        "r": "Retry",
        "t": "Timeout",
        "i": "Inverter",
        "fs": "FailureIsSuccess",
        "ff": "SuccessIsFailure",
        "o": "OneShot",
        "sel": "Selector",
        "p": "ParallelOf",
    }
    by_name = {c.name: c for c in root.children}
    assert by_name["r"].num_failures == 3
    assert by_name["t"].seconds == 30.0
    assert by_name["sel"].memory is False
    assert by_name["p"].needed == 2
    assert by_name["c"].check == "holding" and by_name["c"].params == {"side": 0}
    assert [c.node_id for c in root.children][:2] == ["s/c", "s/r"]
    assert by_name["r"].children[0].node_id == "s/r/g"


def test_a_parallel_cannot_need_more_successes_than_it_has_children():
    tree = """
    tree:
      parallel: p
      success: 3
      children:
        - {task: a, skill: eye.acquire, params: {side: 0, end: first}}
        - {task: b, skill: crane.brace, params: {side: 0, end: first}}
    """
    line = line_of(tree, "success: 3")
    assert errors_of(tree) == [
        f"m.yaml:{line}:12: `success: 3` of a parallel of 2 children can never be met"
    ]


def test_an_unknown_condition_lists_the_conditions():
    tree = """
    tree:
      sequence: s
      children:
        - {condition: c, check: dockd, params: {side: 0, end: first}}
    """
    (error,) = errors_of(tree)
    assert error.endswith(
        "unknown condition 'dockd' (did you mean 'docked'?); conditions: docked, braced, "
        "acquired, at_station, holding"
    )


# -- behaviours on a scripted world -----------------------------------------
DOCK = "manipulator.dock"


def task(name, mode=None, attempts=20, takeover=None):
    from types import MappingProxyType

    return PlanNode(f"m/{name}", name, "task", (), skill=DOCK,
                    params=MappingProxyType({"side": 0, "end": "first"}), mode=mode,
                    attempts=attempts, takeover=takeover)  # fmt: skip


def run(root_plan, script, policy=None, operator=None, world=None):
    world = world or FakeWorld(script)
    recorder = LineRecorder()
    runtime = Runtime(world=world, store=ModelStore(":memory:"),
                      policy=policy or ScriptedPolicy(["autonomous"] * 50),
                      operator=operator or FakeOperator(), events=EventStream([recorder]),
                      run_id="r1")  # fmt: skip
    root = compile_node(root_plan)
    setup_tree(root, runtime)
    TreeRunner().run(root, runtime, StatusTracker(root, runtime), max_sim_time=1000)
    return root, recorder, world


def seq(*children, kind="sequence", **settings):
    return PlanNode("m", "m", kind, (), children=tuple(children), **settings)


def deco(kind, child, **settings):
    return PlanNode(f"m/{kind}", kind, kind, (), children=(child,), **settings)


def test_retry_starts_its_failed_child_again_until_its_runs_are_spent():
    script = {(DOCK, "system"): [("failure", 5.0), ("failure", 5.0), ("success", 5.0)]}
    root, rec, world = run(seq(deco("retry", task("dock", attempts=1), attempts=3)), script)
    assert root.status == Status.SUCCESS
    assert [a["outcome"] for a in rec.lines("attempt")] == ["failure", "failure", "success"]
    assert world.trials == [DOCK] * 3  # each run of the child is a new trial


def test_retry_fails_after_its_last_run():
    script = {(DOCK, "system"): [("failure", 5.0)] * 3}
    root, rec, _ = run(seq(deco("retry", task("dock", attempts=1), attempts=2)), script)
    assert root.status == Status.FAILURE
    assert len(rec.lines("attempt")) == 2


def test_timeout_is_simulated_seconds_and_stops_its_child():
    script = {(DOCK, "system"): [("success", 50.0)]}
    root, rec, world = run(seq(deco("timeout", task("dock"), seconds=20.0)), script)
    assert root.status == Status.FAILURE
    assert world.now == pytest.approx(20.0)
    assert world.runs[0].done and world.runs[0].outcome.detail == "aborted"
    # the attempt it cut short is in the log, with why
    (attempt,) = rec.lines("attempt")
    assert (attempt["by"], attempt["outcome"], attempt["detail"]) == (
        "system", "aborted", STOPPED_BY_TREE)
    assert attempt["t_end"] == pytest.approx(20.0)


def test_a_parallel_that_ends_logs_the_attempt_it_stops_by_either_performer():
    from types import MappingProxyType

    look = PlanNode("m/look", "look", "task", (), skill="eye.acquire",
                    params=MappingProxyType({"side": 0, "end": "first"}), attempts=20)  # fmt: skip
    script = {("eye.acquire", "system"): [("success", 5.0)], (DOCK, "system"): [("success", 50.0)],
              (DOCK, "alice"): [("success", 50.0)]}  # fmt: skip
    for mode, by in (None, "system"), ("operator", "alice"):  # the dock the system's, alice's
        root, rec, _ = run(seq(task("dock", mode=mode), look, kind="parallel", success="one"),
                           script)  # fmt: skip
        assert root.status == Status.SUCCESS
        stopped = [a for a in rec.lines("attempt") if a["node"] == "m/dock"]
        assert [(a["by"], a["outcome"], a["detail"]) for a in stopped] == [
            (by, "aborted", STOPPED_BY_TREE)]
        assert stopped[0]["t_end"] == pytest.approx(5.0)


def test_timeout_lets_a_quick_child_through():
    script = {(DOCK, "system"): [("success", 5.0)]}
    root, _, world = run(seq(deco("timeout", task("dock"), seconds=20.0)), script)
    assert root.status == Status.SUCCESS and world.now == pytest.approx(5.0)


@pytest.mark.parametrize(
    ("kind", "result", "expected"),
    [
        ("invert", "success", Status.FAILURE),
        ("invert", "failure", Status.SUCCESS),
        ("force_success", "failure", Status.SUCCESS),
        ("force_success", "success", Status.SUCCESS),
        ("force_failure", "success", Status.FAILURE),
        ("force_failure", "failure", Status.FAILURE),
    ],
)
def test_result_decorators(kind, result, expected):
    script = {(DOCK, "system"): [(result, 5.0)]}
    root, _, _ = run(seq(deco(kind, task("dock", attempts=1))), script)
    assert root.status == expected


def test_once_runs_its_child_once_and_then_gives_its_result():
    script = {(DOCK, "system"): [("success", 5.0), ("success", 5.0)]}
    once = deco("once", task("dock"))
    other = task("other", attempts=1)
    # a retry around both: the second run of the sequence skips the done task
    body = PlanNode("m/retry/both", "both", "sequence", (), children=(once, other))
    script[(DOCK, "system")] = [("success", 5.0), ("failure", 5.0), ("success", 5.0)]
    root, rec, _ = run(seq(deco("retry", body, attempts=2)), script)
    assert root.status == Status.SUCCESS
    assert [a["node"] for a in rec.lines("attempt")] == ["m/dock", "m/other", "m/other"]


def test_parallel_of_n_succeeds_at_n_and_fails_when_n_is_out_of_reach():
    def plan(results, needed):
        children = [
            PlanNode(f"m/p/t{i}", f"t{i}", "task", (), skill=f"a{i}.act", attempts=1)
            for i in range(len(results))
        ]
        script = {(f"a{i}.act", "system"): [(r, 5.0 + i)] for i, r in enumerate(results)}
        parallel = PlanNode("m/p", "p", "parallel", (), children=tuple(children), success=needed)
        return seq(parallel), script

    root, _, world = run(*plan(["success", "success", "success"], 2))
    assert root.status == Status.SUCCESS and world.now == pytest.approx(6.0)
    assert world.runs[2].outcome.detail == "aborted"  # the third was stopped
    root, _, world = run(*plan(["failure", "failure", "success"], 2))
    assert root.status == Status.FAILURE and world.now == pytest.approx(6.0)
    root, _, _ = run(*plan(["failure", "success", "success"], 2))
    assert root.status == Status.SUCCESS


class ObservedWorld(FakeWorld):
    """A fake world with what the team observes."""

    def __init__(self, script, held=None):
        super().__init__(script)
        self.sides = 4
        self.latches, self.acquired = {}, {}
        self.crane_belief, self.base_side, self.held = None, 0, held


def test_a_condition_reads_what_the_team_observes():
    holding = PlanNode("m/c", "c", "condition", (), skill="holding",
                       params={"side": 0})  # fmt: skip
    script = {(DOCK, "system"): [("success", 5.0)]}
    root, _, _ = run(seq(holding, task("dock")), script, world=ObservedWorld(script, held=0))
    assert root.status == Status.SUCCESS
    root, rec, _ = run(seq(holding, task("dock")), script, world=ObservedWorld(script))
    assert root.status == Status.FAILURE and rec.lines("attempt") == []


def test_a_reactive_selector_skips_what_is_done():
    done = PlanNode("m/c", "c", "condition", (), skill="docked",
                    params={"side": 0, "end": "first"})  # fmt: skip
    script = {(DOCK, "system"): [("success", 5.0)]}
    world = ObservedWorld(script)
    world.latches = {(0, "first"): None}
    root, rec, _ = run(seq(done, task("dock"), kind="selector", memory=False), script, world=world)
    assert root.status == Status.SUCCESS and rec.lines("attempt") == []


# -- fixed mode and takeovers -----------------------------------------------
def test_a_fixed_autonomous_task_is_not_taken_over_unless_it_allows_it():
    script = {(DOCK, "system"): [("success", 20.0)], (DOCK, "alice"): [("success", 3.0)]}
    root, rec, _ = run(seq(task("dock", mode="autonomous")), script,
                       operator=FakeOperator(takes_over_at=5))  # fmt: skip
    assert [d["kind"] for d in rec.lines("decision")] == ["script"]
    script = {(DOCK, "system"): [("success", 20.0)], (DOCK, "alice"): [("success", 3.0)]}
    root, rec, _ = run(seq(task("dock", mode="autonomous", takeover=True)), script,
                       operator=FakeOperator(takes_over_at=5))  # fmt: skip
    assert [d["kind"] for d in rec.lines("decision")] == ["script", "takeover"]
    assert root.status == Status.SUCCESS


def test_takeover_false_keeps_the_operator_off_an_arbitrated_task():
    script = {(DOCK, "system"): [("success", 20.0)]}
    _, rec, _ = run(seq(task("dock", takeover=False)), script,
                       operator=FakeOperator(takes_over_at=5))  # fmt: skip
    assert [d["choice"] for d in rec.lines("decision")] == ["autonomous"]


def test_a_mission_with_fixed_autonomous_mode_is_never_taken_over_in_a_real_run(tmp_path):
    from executive.run import RunSpec, run_once

    text = (ROOT / "missions" / "square.yaml").read_text()
    text = text.replace("manipulator.dock: {operator_prior: 60.0, context: [end]}",
                        "manipulator.dock: {operator_prior: 60.0, mode: autonomous}")  # fmt: skip
    text = text.replace("calibration: calibration/square.jsonl", f"calibration: {CALIBRATION}")
    path = tmp_path / "fixed.yaml"
    path.write_text(text)
    recorder = LineRecorder()
    run_once(RunSpec(str(path), seed=0), observers=[recorder])
    docks = [d for d in recorder.lines("decision") if d["skill"] == DOCK]
    assert docks and all(d["kind"] == "script" and d["choice"] == "autonomous" for d in docks)


# -- settings per task and per mission ----------------------------------------
def test_attempts_policy_prior_and_takeover_per_task_with_mission_defaults():
    tree = """
    attempts: 7
    tree:
      sequence: s
      children:
        - {task: a, skill: manipulator.dock, params: {side: 0, end: first}}
        - task: b
          skill: manipulator.dock
          params: {side: 0, end: second}
          attempts: 3
          policy: threshold:2
          operator_prior: 12.5
          takeover: false
    """
    a, b = plan_of(tree).tasks()
    assert (a.attempts, a.policy, a.operator_prior, a.takeover_allowed) == (7, None, None, True)
    assert (b.attempts, b.policy, b.operator_prior, b.takeover_allowed) == (3, "threshold:2",
                                                                            12.5, False)


def test_without_settings_a_task_has_twenty_attempts():
    (a,) = plan_of("tree: {sequence: s, children: [{task: a, skill: eye.acquire, "
                   "params: {side: 0, end: first}}]}\n").tasks()  # fmt: skip
    assert a.attempts == 20


def test_a_tasks_own_policy_decides_it():
    plan = plan_of("""
    tree:
      sequence: s
      children:
        - {task: a, skill: manipulator.dock, params: {side: 0, end: first}, policy: operator}
    """)
    assert len(plan.tasks()) == 1
    script = {(DOCK, "alice"): [("success", 5.0)]}
    node = PlanNode("m", "m", "sequence", (), children=(plan.root.children[0],))
    world = FakeWorld(script)
    recorder = LineRecorder()
    runtime = Runtime(world=world, store=ModelStore(":memory:"), policy=get_policy("autonomous"),
                      operator=FakeOperator(), events=EventStream([recorder]), run_id="r",
                      task_policies={"operator": get_policy("operator")})  # fmt: skip
    root = compile_node(node)
    setup_tree(root, runtime)
    TreeRunner().run(root, runtime, StatusTracker(root, runtime), max_sim_time=100)
    (decision,) = recorder.lines("decision")
    assert (decision["policy"], decision["choice"]) == ("operator", "operator")


def test_an_unknown_task_policy_is_located():
    tree = """
    tree:
      sequence: s
      children:
        - {task: a, skill: eye.acquire, params: {side: 0, end: first}, policy: principal}
    """
    (error,) = errors_of(tree)
    assert error.startswith(f"m.yaml:{line_of(tree, 'principal')}:")
    assert "unknown policy 'principal'" in error and "(did you mean 'principled'?)" in error


def test_subtree_parameters_take_their_defaults():
    tree = """
    subtrees:
      look:
        params: {side: int, end: {type: str, default: second}}
        tree: {task: look, skill: eye.acquire, params: {side: $side, end: $end}}
    tree:
      sequence: s
      children:
        - {subtree: look, name: one, args: {side: 1}}
        - {subtree: look, name: two, args: {side: 1, end: first}}
    """
    one, two = plan_of(tree).tasks()
    assert dict(one.params) == {"side": 1, "end": "second"}
    assert dict(two.params) == {"side": 1, "end": "first"}


@pytest.mark.parametrize("use", ["{subtree: look, args: {side: 1}}", "{subtree: look}"])
def test_a_default_of_the_wrong_type_is_located_and_not_reported_again_at_its_use(use):
    tree = f"""
    subtrees:
      look:
        params: {{side: {{type: int, default: first}}}}
        tree: {{task: look, skill: eye.acquire, params: {{side: $side, end: first}}}}
    tree:
      sequence: s
      children:
        - {use}
    """
    errors = errors_of(tree)
    assert f"m.yaml:{line_of(tree, 'default: first')}:41: the default of parameter 'side' " \
        "must be int, got 'first'" in errors  # fmt: skip
    [error] = errors
    assert "the default of parameter 'side' must be int" in error


def test_a_parameter_of_the_wrong_declared_type_is_one_mistake_said_in_words():
    # Before: once with the value, once with an internal `_Typed(kind=...)`.
    tree = """
    subtrees:
      grab:
        params: {side: str}
        tree: {task: grasp, skill: manipulator.grasp, params: {side: $side}}
    tree:
      sequence: s
      children:
        - {subtree: grab, args: {side: "0"}}
    """
    assert errors_of(tree) == [
        f"m.yaml:{line_of(tree, 'params: {side: $side}')}:66: parameter 'side' of "
        "manipulator.grasp must be int, got $side: subtree parameter 'side' is declared str"
    ]


def test_a_loop_variable_of_the_wrong_type_is_one_mistake_not_one_per_copy():
    tree = """
    subtrees:
      look:
        params: {end: str}
        tree: {task: look, skill: eye.acquire, params: {side: 0, end: $end}}
    tree:
      repeat: r
      count: 2
      var: k
      child: {subtree: look, args: {end: $k}}
    """
    assert errors_of(tree) == [
        f"m.yaml:{line_of(tree, 'args: {end: $k}')}:38: parameter 'end' of subtree 'look' "
        "must be str, got $k: loop variable 'k' is an int"
    ]



def test_an_int_fits_a_float_parameter_as_in_python():
    tree = """
    subtrees:
      wait:
        params: {seconds: float, margin: {type: float, default: 2}}
        tree: {task: look, skill: eye.acquire, params: {side: 0, end: first}}
    tree:
      sequence: s
      children:
        - {subtree: wait, args: {seconds: 1}}
    """
    assert [t.skill for t in plan_of(tree).tasks()] == ["eye.acquire"]


# -- sides --------------------------------------------------------------------
SIX = """
tree:
  repeat: r
  count: 6
  var: k
  child:
    subtree: one
    args: {side: $k}
subtrees:
  one:
    params: {side: int}
    tree:
      sequence: s
      children:
        - {task: look, skill: eye.acquire, params: {side: $side, end: first}}
        - {task: move, skill: manipulator.move, params: {side: $side}}
"""


def test_a_count_past_the_sides_is_reported_once_at_the_count():
    line = line_of(SIX, "count: 6")
    assert errors_of(SIX) == [
        f"m.yaml:{line}:10: the structure has 4 sides (world.layout.sides); `count: 6` on line "
        f"{line} makes side 4"
    ]


def test_the_side_parameter_follows_the_sides():
    hexagon = HEADER + "world: {layout: {sides: 6}}\n"
    assert len(plan_of(SIX, hexagon).tasks()) == 12
    triangle = HEADER + "world: {layout: {sides: 3}}\n"
    errors = errors_of(SIX, triangle)
    line = line_of(SIX, "count: 6", triangle)
    assert errors[0].endswith(
        f"the structure has 3 sides (world.layout.sides); `count: 6` on line {line} makes side 3"
    )
    direct = (
        "tree: {sequence: s, children: [{task: m, skill: manipulator.move, params: {side: 3}}]}\n"
    )
    (error,) = errors_of(direct, triangle)
    assert error.endswith("parameter 'side' of manipulator.move must be one of 0, 1, 2 (the "
                          "structure has 3 sides), got 3")  # fmt: skip


def test_sides_out_of_range_are_refused():
    for sides in (2, 9):
        errors = errors_of("tree: {sequence: s, children: []}\n",
                           HEADER + f"world: {{layout: {{sides: {sides}}}}}\n")  # fmt: skip
        assert any("world.layout.sides" in e for e in errors), errors


# -- messages ---------------------------------------------------------------
def test_a_tab_gets_a_plain_message():
    with pytest.raises(MissionError) as info:
        load_plan("m.yaml", "mission: m\nagents: [eye]\ntree:\n\tsequence: s\n")
    assert str(info.value) == (
        "m.yaml:4:1: invalid YAML: a tab character: YAML indents with spaces only "
        "(replace the tab with spaces)"
    )


def test_an_unknown_agents_action_lists_the_worlds_agents_not_an_empty_list():
    header = "mission: m\nagents: [drone]\n"
    errors = errors_of("tree: {sequence: s, children: [{task: c, skill: drone.carry}]}\n", header)
    assert errors == [
        "m.yaml:2:10: unknown agent 'drone' (did you mean 'crane'?); the world's agents: "
        "manipulator, crane, eye",
        "m.yaml:3:49: unknown agent 'drone' (did you mean 'crane'?); the world's agents: "
        "manipulator, crane, eye",
    ]


def test_an_unknown_world_key_lists_the_valid_ones():
    errors = errors_of("tree: {sequence: s, children: []}\n",
                       HEADER + "world: {layout: {shape: hex}}\n")  # fmt: skip
    assert any(
        e.endswith("world.layout: unknown key 'shape'; valid keys: sides, square_side, origin, "
                   "node_jitter, station_offset, carry_offset, view_distance, view_along, "
                   "park_crane, rack_start, rack_spacing, rack_depth, eye_start")
        for e in errors
    ), errors  # fmt: skip


def test_conditions_are_never_ground_truth_a_robot_cannot_see():
    """The crane's `braced` is its belief: a stuck crane believes what it
    was told, so the condition follows the belief, not the physics."""
    from world.conditions import observe

    world = ObservedWorld({})
    world.crane_belief = 1
    assert observe(world, "braced", {"side": 0, "end": "second"})
    assert not observe(world, "braced", {"side": 0, "end": "first"})
    assert nodes.Condition  # the behaviour that asks it

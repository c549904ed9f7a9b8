"""Loading mission files: located errors (all at once), refusals of hostile
input, the schema for editors, and the shipped missions."""

import json
from pathlib import Path

import jsonschema
import pytest
import yaml

from trees.errors import MissionError
from trees.jsonschema import mission_schema
from trees.plan import load_plan
from trees.source import MAX_BYTES, read_yaml

HERE = Path(__file__).parent
MISSIONS = sorted((HERE.parent.parent / "missions").glob("*.yaml"))
MISSIONS = [p for p in MISSIONS if p.name != "operators.yaml"]


def errors_of(text, path="m.yaml"):
    with pytest.raises(MissionError) as info:
        load_plan(path, text)
    return [str(e) for e in info.value.errors]


def test_five_mistakes_are_all_reported_at_their_lines():
    # One against the schema, four found by the checks after it: all in one go.
    path = str(HERE.parent.parent / "missions" / "mistakes" / "five_mistakes.yaml")
    with pytest.raises(MissionError) as info:
        load_plan(path)
    assert [str(e) for e in info.value.errors] == [
        f"{path}:4:30: world.crane.stuck_probability: Input should be less than or equal to 1",
        f"{path}:8:9: unknown policy 'principal'; valid policies: principled, "
        "lookahead[:no-PART+...], full, autonomous, operator, threshold:K, oracle "
        "(did you mean 'principled'?)",
        f"{path}:17:26: undefined variable '$sied' (did you mean '$side'?)",
        f"{path}:19:18: manipulator cannot 'dokc' (did you mean 'dock'?); its actions: "
        "grasp, dock, release, move",
        f"{path}:29:14: unknown subtree 'sidee' (did you mean 'side'?)",
    ]


def test_a_subtree_that_breaks_the_schema_is_not_also_unknown():
    text = """mission: m
agents: [eye]
subtrees:
  look:
    tree: {task: a, skil: eye.acquire}
tree:
  sequence: s
  children:
    - {subtree: look}
    - {task: b, skill: eye.acquire, params: {side: 9, end: first}}
"""
    errors = errors_of(text)
    assert errors[:2] == [
        "m.yaml:5:11: subtrees.look.tree: missing key 'skill'",
        "m.yaml:5:21: subtrees.look.tree: unknown key 'skil' (did you mean 'skill'?); valid "
        "keys: task, skill, params, mode, takeover, policy, operator_prior, attempts",
    ]
    assert errors[2].startswith("m.yaml:10:52: parameter 'side' of eye.acquire must be one of")
    assert len(errors) == 3  # and no "unknown subtree 'look'"


def test_a_tree_node_that_breaks_the_schema_hides_no_other_mistake_of_the_tree():
    # Before: a node of the tree against the schema dropped the whole tree
    # from the checks, so its other three mistakes came one fix later.
    text = """mission: m
agents: [manipulator]
skills: {manipulator.grasp: {mode: operator}}
tree:
  sequence: s
  children:
    - {task: grasp, skill: manipulator.grasp, params: {side: 0}, retries: 3}
    - parallel: both
      children:
        - {task: dock, skill: manipulator.dock, params: {side: 0, end: first}}
        - {task: move, skill: manipulator.move, params: {side: 0}}
    - {task: place, skill: manipulator.plase, params: {side: 0}}
    - sequence: again
      memory: false
      children:
        - {task: grasp, skill: manipulator.grasp, params: {side: 1}}
        - {task: oops, params: {side: 1}}
        - {task: release, skill: manipulator.release, params: {side: 1}}
"""
    errors = errors_of(text)
    two_branches = "agent manipulator is in two branches of parallel 'both'"
    assert [e.split(": ", 1)[0] for e in errors] == [
        "m.yaml:7:66", "m.yaml:10:11", "m.yaml:11:11", "m.yaml:12:28", "m.yaml:16:11",
        "m.yaml:17:11",
    ]  # fmt: skip
    assert "unknown key 'retries'" in errors[0]
    assert two_branches in errors[1] and two_branches in errors[2]
    assert "manipulator cannot 'plase'" in errors[3]
    assert "sequence 'again' has memory: false" in errors[4]  # its first task, before the last
    assert "missing key 'skill'" in errors[5]  # the broken child is dropped, not the sequence


def test_a_composite_whose_own_fields_break_the_schema_still_has_its_children_checked():
    # Before: a composite with a key or value that does not fit stood in whole
    # for its children too, so their mistakes came one fix later.
    text = """mission: m
agents: [manipulator]
tree:
  sequence: s
  memroy: false
  children:
    - parallel: both
      success: most
      children:
        - {task: dock, skill: manipulator.dock, params: {side: 0, end: first}}
        - {task: move, skill: manipulator.move, params: {side: 0}}
    - {task: place, skill: manipulator.plase, params: {side: 0}}
    - retry: again
      attempts: 0
      child: {task: grip, skill: manipulator.gasp, params: {side: 0}}
"""
    errors = errors_of(text)
    two_branches = "agent manipulator is in two branches of parallel 'both'"
    assert [e.split(": ", 1)[0] for e in errors] == [
        "m.yaml:5:3", "m.yaml:8:16", "m.yaml:10:11", "m.yaml:11:11", "m.yaml:12:28",
        "m.yaml:14:17",
    ]  # fmt: skip
    assert "unknown key 'memroy'" in errors[0] and "success" in errors[1]
    assert two_branches in errors[2] and two_branches in errors[3]
    assert "manipulator cannot 'plase'" in errors[4]
    assert "attempts: Input should be greater than or equal to 1" in errors[5]
    # a retry whose attempts do not fit has no default to stand in: the whole
    # node is the stand-in, so its child's unknown action waits for that fix
    assert not any("gasp" in e for e in errors)


def test_two_uses_of_unknown_subtrees_are_two_mistakes_not_a_name_clash():
    text = """mission: m
agents: [eye]
tree:
  sequence: s
  children:
    - {subtree: look}
    - {subtree: peek}
"""
    assert errors_of(text) == [
        "m.yaml:6:17: unknown subtree 'look'",
        "m.yaml:7:17: unknown subtree 'peek'",
    ]


def test_schema_errors_are_located_and_all_reported():
    text = """mission: m
agents: [manipulator]
skils: {}
policy: {name: principled, take_back: on}
tree:
  sequence: s
  children:
    - task: a
      skil: manipulator.dock
    - tsk: b
    - task: c
      sequence: d
"""
    assert errors_of(text) == [
        "m.yaml:3:1: unknown key 'skils' (did you mean 'skills'?); valid keys: mission, "
        "description, world, agents, skills, policy, attempts, calibration, subtrees, tree",
        "m.yaml:4:39: policy.take_back: Input should be a valid number",
        "m.yaml:8:7: tree.children[0]: missing key 'skill'",
        "m.yaml:9:7: tree.children[0]: unknown key 'skil' (did you mean 'skill'?); valid keys: "
        "task, skill, params, mode, takeover, policy, operator_prior, attempts",
        "m.yaml:10:7: tree.children[1]: a tree node needs exactly one of the keys sequence, "
        "selector, parallel, repeat, task, subtree, condition, retry, timeout, invert, "
        "force_success, force_failure, once (did you mean 'task'?)",
        "m.yaml:11:7: tree.children[2]: a tree node has one kind, this one has sequence, task",
    ]


def test_semantic_checks_before_building():
    text = """mission: m
agents: [manipulator, crane, eyes]
tree:
  sequence: s
  children:
    - task: a
      skill: manipulator.dock
      params: {side: 7, end: middle, speed: 3}
    - task: a
      skill: crane.brace
      params: {side: "0", end: first}
    - task: g
      skill: manipulator.grasp
      params: {side: 0}
"""
    errors = errors_of(text)
    assert (
        "m.yaml:2:30: unknown agent 'eyes' (did you mean 'eye'?); the world's agents: "
        "manipulator, crane, eye" in errors
    )
    assert any(
        e.startswith("m.yaml:8:22: parameter 'side' of manipulator.dock must be one of")
        for e in errors
    )
    assert any(e.startswith("m.yaml:8:30: parameter 'end'") for e in errors)
    assert "m.yaml:8:38: manipulator.dock has no parameter 'speed'" in errors
    assert any(e.startswith("m.yaml:9:7: two children named 'a'") for e in errors)
    assert "m.yaml:11:22: parameter 'side' of crane.brace must be int, got '0'" in errors
    assert any("manipulator.grasp cannot run autonomously" in e for e in errors)


@pytest.mark.parametrize(
    "name, text, message",
    [
        ("empty", "", "the file is empty"),
        ("comments only", "# nothing\n", "the file is empty"),
        ("binary", bytes(range(256)) * 4, "not UTF-8"),
        ("python tag", "mission: !!python/object/apply:os.system [echo]\n", "is not allowed"),
        (
            "alias bomb",
            "a: &a [x, x, x, x, x, x, x, x, x]\n"
            + "".join(
                f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n"
                for p, c in zip("abcdefgh", "bcdefghi", strict=True)
            )
            + "j: [*i, *i, *i, *i, *i, *i, *i, *i, *i]\n",
            "aliases",
        ),
        ("merge key", "base: {a: 1}\nother:\n  <<: {a: 1}\n", "merge keys"),
        ("duplicate key", "mission: a\nmission: b\n", "duplicate key 'mission'"),
        ("too large", "#" * (MAX_BYTES + 1), "larger than"),
        ("not a mapping", "- a\n- b\n", "must be a mapping"),
        ("bad syntax", "mission: [a\n", "invalid YAML"),
    ],
)
def test_hostile_or_broken_input_is_refused(name, text, message):
    # An alias bomb is refused by the rule against aliases, before anything
    # is expanded (how long refusing takes is a benchmark's, not a test's).
    errors = errors_of(text)
    assert any(message in e for e in errors), errors


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("mission: a\n---\nmission: b\n", "m.yaml:2:1: invalid YAML: a mission file holds one "
         "YAML document; another starts here"),
        ("mission: a\n---\n# the end\n", "m.yaml:2:1: invalid YAML: a mission file holds one "
         "YAML document; another starts here (an empty one: remove the `---`)"),
        ("mission: &a x\nagents: &a [eye]\n", "m.yaml:2:9: invalid YAML: anchor &a is defined "
         "twice (first at line 1, column 10); anchors and aliases (&name, *name) are not allowed "
         "in mission files"),
        ("mission: [a\n", "m.yaml:2:1: invalid YAML: did not find expected ',' or ']' (while "
         "parsing a flow sequence at line 1, column 10)"),
    ],
)  # fmt: skip
def test_a_yaml_syntax_error_is_a_whole_sentence(text, message):
    # Before: PyYAML's problem alone, half a sentence ("but found another
    # document", "second occurrence"), its context dropped.
    assert errors_of(text) == [message]


def test_unreadable_path_is_a_located_error(tmp_path):
    errors = errors_of(None, str(tmp_path / "missing.yaml"))
    assert errors[0].startswith(f"{tmp_path / 'missing.yaml'}:1:1: cannot read")


def test_positions_of_every_node():
    located = read_yaml("x.yaml", "a:\n  - 1\n  - {b: 2}\n")
    assert located.positions[("a", 1, "b")] == (3, 9)
    assert located.key_positions[("a", 1, "b")] == (3, 6)


@pytest.mark.parametrize("mission", MISSIONS, ids=lambda p: p.name)
def test_shipped_missions_load_and_match_the_json_schema(mission):
    plan = load_plan(str(mission))
    assert plan.tasks()
    schema = mission_schema()
    jsonschema.Draft7Validator.check_schema(schema)
    jsonschema.Draft7Validator(schema).validate(yaml.safe_load(mission.read_text()))


def test_json_schema_rejects_what_the_loader_rejects():
    validator = jsonschema.Draft7Validator(mission_schema())
    bad = {"mission": "m", "agents": ["eye"], "tree": {"task": "t", "skil": "eye.acquire"}}
    assert list(validator.iter_errors(bad))
    assert json.loads(json.dumps(mission_schema()))["$schema"].endswith("draft-07/schema#")


def test_world_settings_are_strict_and_located():
    text = """mission: m
agents: [eye]
world:
  crane: {stuck_probability: yes}
  physics: {substeps: "6", substep: 2}
tree:
  sequence: s
  children:
    - {task: a, skill: eye.acquire, params: {side: 0, end: first}}
"""
    assert errors_of(text) == [
        "m.yaml:4:30: world.crane.stuck_probability: Input should be a valid number",
        "m.yaml:5:23: world.physics.substeps: Input should be a valid integer",
        "m.yaml:5:28: world.physics: unknown key 'substep' (did you mean 'substeps'?); valid "
        "keys: control_dt, substeps, iterations, settle_speed",
    ]


def test_a_view_or_corner_in_both_of_its_lists_is_refused_in_the_validators_own_words():
    # Before: accepted, whichever list the world read last winning; and a
    # validator's message came with pydantic's "Value error, " before it.
    text = """mission: m
agents: [eye]
world:
  crane: {stuck_from: 0.9, stuck_until: 0.2}
  clutter:
    occluded_views: [{side: 0, end: first}, {side: 1, end: second}]
    clear_views: [{side: 1, end: second}, {side: 0, end: second}]
    cluttered_corners: [3, 2]
    clear_corners: [2, 3]
tree:
  sequence: s
  children:
    - {task: a, skill: eye.acquire, params: {side: 0, end: first}}
"""
    assert errors_of(text) == [
        "m.yaml:4:10: world.crane: crane.stuck_from must not exceed crane.stuck_until",
        "m.yaml:6:5: world.clutter: each of these is in both lists: view side 1 second in "
        "occluded_views and clear_views; corner 2 in cluttered_corners and clear_corners; "
        "corner 3 in cluttered_corners and clear_corners",
    ]


def test_a_policy_without_its_variant_is_told_the_variant_not_its_own_name():
    # Before: "unknown policy 'threshold' ... (did you mean 'threshold'?)".
    text = """mission: m
agents: [eye]
policy: {name: threshold}
tree:
  sequence: s
  children:
    - {task: a, skill: eye.acquire, params: {side: 0, end: first}, policy: "full:2"}
"""
    assert errors_of(text) == [
        "m.yaml:3:16: policy 'threshold' needs its K: write threshold:K, K a whole number "
        "(the operator is asked after K autonomous failures)",
        "m.yaml:7:76: policy 'full' takes no variant: write full",
    ]


def test_a_world_s_agent_missing_from_agents_is_said_missing_not_misspelt():
    # Before: "agent not in this mission: 'eye' (did you mean 'eyes'?)",
    # pointing at the typo in `agents` as if it were right.
    text = """mission: m
agents: [manipulator, eyes]
tree:
  sequence: s
  children:
    - {task: a, skill: eye.acquire, params: {side: 0, end: first}}
"""
    assert errors_of(text) == [
        "m.yaml:2:23: unknown agent 'eyes' (did you mean 'eye'?); the world's agents: "
        "manipulator, crane, eye",
        "m.yaml:6:24: agent 'eye' is not in this mission's `agents` (manipulator, eyes): "
        "add it there",
    ]


@pytest.mark.parametrize(
    ("lines", "message"),
    [
        ("policy: full\n", "m.yaml:3:9: policy: must be a mapping of its settings (name, prices, "
         "take_back), got 'full' (write `policy: {name: full}`)"),
        ("subtrees:\n  a:\n    params: {side: {type: int}}\n    tree: {sequence: s, children: ["
         "{task: b, skill: eye.acquire, params: {side: $side, end: first}}]}\n",
         "m.yaml:5:20: subtrees.a.params.side: a parameter's long form needs a `default` (`{type: "
         "int, default: 0}`); without one, write its type alone (`side: int`)"),
        ("skills: {eye: {operator_prior: 20.0}}\n",
         "m.yaml:3:10: skills: a skill is agent.action, e.g. manipulator.dock, got 'eye'"),
    ],
)  # fmt: skip
def test_schema_errors_say_what_to_write_not_pydantic_s_internals(lines, message):
    # Before: "Input should be a valid dictionary or instance of
    # PolicySettings"; "...ParamDef: missing key 'default'" beside a
    # "literal[...]" message; a raw regular expression (and, for a skill's
    # key, a traceback from the checks after the schema).
    task = "{task: a, skill: eye.acquire, params: {side: 0, end: first}}"
    tree = f"tree: {{sequence: s, children: [{task}]}}\n"
    assert errors_of("mission: m\nagents: [eye]\n" + lines + tree) == [message]


def test_a_parallel_s_success_and_a_task_s_skill_are_said_in_words():
    text = """mission: m
agents: [manipulator, eye]
tree:
  parallel: p
  success: some
  children:
    - {task: a, skill: eye.acquire, params: {side: 0, end: first}}
    - {task: b, skill: manipulator, params: {side: 0}}
"""
    assert errors_of(text) == [
        "m.yaml:5:12: tree.success: must be all, one or a whole number of children from 1 to 2, "
        "got 'some'",
        "m.yaml:8:24: tree.children[1].skill: a skill is agent.action, e.g. manipulator.dock, "
        "got 'manipulator'",
    ]


def test_a_missing_agents_list_hides_no_mistake_of_the_tree():
    # Before: `agent:` for `agents:` was the only error reported; the world's
    # agents stand in for the list, so nothing is said about it but its key.
    text = """mission: m
agent: [manipulator]
tree:
  sequence: s
  children:
    - {task: a, skill: manipulator.dokc, params: {side: 0, end: first}}
"""
    assert errors_of(text) == [
        "m.yaml:1:1: missing key 'agents'",
        "m.yaml:2:1: unknown key 'agent' (did you mean 'agents'?); valid keys: mission, "
        "description, world, agents, skills, policy, attempts, calibration, subtrees, tree",
        "m.yaml:6:24: manipulator cannot 'dokc' (did you mean 'dock'?); its actions: grasp, "
        "dock, release, move",
    ]


def test_a_missing_tree_or_name_hides_no_other_mistake():
    text = "agents: [manipulator]\nskills: {manipulator.dokc: {}}\n"
    assert errors_of(text) == [
        "m.yaml:1:1: missing key 'mission'",
        "m.yaml:1:1: missing key 'tree'",
        "m.yaml:2:10: manipulator cannot 'dokc' (did you mean 'dock'?); its actions: grasp, "
        "dock, release, move",
    ]


def test_subtree_arguments_are_checked_like_parameters():
    text = """mission: m
agents: [eye]
subtrees:
  look:
    params: {side: int}
    tree: {task: a, skill: eye.acquire, params: {side: $side, end: first}}
tree:
  sequence: s
  children:
    - {subtree: look, name: one, args: {side: "0"}}
    - {subtree: look, name: two, args: {sid: 1}}
    - {subtree: look, name: three, args: {side: $nope}}
"""
    assert errors_of(text) == [
        "m.yaml:10:47: parameter 'side' of subtree 'look' must be int, got '0'",
        "m.yaml:11:40: subtree 'look' needs parameter 'side' (int)",
        "m.yaml:11:41: subtree 'look' has no parameter 'sid' (did you mean 'side'?)",
        "m.yaml:12:49: undefined variable '$nope'",
    ]


def test_a_skill_s_context_names_parameters_of_its_action():
    text = """mission: m
agents: [manipulator, crane]
skills:
  manipulator.dock: {context: [ned, end, end]}
  manipulator.grasp: {mode: operator, context: [side]}
  crane.brace: {context: end}
tree:
  sequence: s
  children:
    - {task: a, skill: manipulator.dock, params: {side: 0, end: first}}
"""
    assert errors_of(text) == [
        "m.yaml:4:32: manipulator.dock has no parameter 'ned' (did you mean 'end'?); "
        "its parameters: side, end",
        "m.yaml:4:42: context parameter 'end' is listed twice",
        "m.yaml:5:48: manipulator.grasp cannot run autonomously, so it has no system model "
        "to key by context",
        "m.yaml:6:26: skills.crane.brace.context: Input should be a valid list",
    ]


def test_a_task_s_context_is_its_values_of_the_skill_s_context_params():
    text = """mission: m
agents: [manipulator, eye]
skills:
  manipulator.dock: {context: [end, side]}
tree:
  sequence: s
  children:
    - {task: a, skill: manipulator.dock, params: {side: 2, end: second}}
    - {task: b, skill: eye.acquire, params: {side: 2, end: second}}
"""
    dock, acquire = load_plan("m.yaml", text).tasks()
    assert dict(dock.context) == {"end": "second", "side": 2}
    assert list(dock.context) == ["end", "side"]  # sorted: one text form
    assert dict(acquire.context) == {}  # no context: the skill's one model

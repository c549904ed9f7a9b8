"""Classes of bad mission files that once crashed or hung the reader, each
refused with a located error: explicit tags the text does not fit, nesting
past the limit, control characters, YAML 1.1 exponents, and trees whose
unrolled size (repeats x subtree uses) is over the budget."""

import pytest
import yaml

from trees import plan as plan_module
from trees.errors import MissionError
from trees.plan import MAX_PLAN_DEPTH, MAX_PLAN_NODES, load_plan
from trees.source import MAX_DEPTH, read_yaml

HEAD = "mission: m\nagents: [manipulator]\n"
DOCK = "{task: t, skill: manipulator.dock, params: {side: 0, end: first}}"


def errors_of(text: str, path: str = "m.yaml") -> list[str]:
    with pytest.raises(MissionError) as caught:
        load_plan(path, text=text)
    return [str(e) for e in caught.value.errors]


@pytest.mark.parametrize(
    ("value", "kind"),
    [("!!float abc", "float"), ("!!int abc", "int"), ("!!bool abc", "bool"),
     ('!!float ""', "float"), ("!!int 1.5", "int"), ("!!null x", "null")],
)  # fmt: skip
def test_an_explicit_tag_the_text_does_not_fit_is_a_located_error(value, kind):
    located = f"description: {value}\n"
    with pytest.raises(MissionError) as caught:
        read_yaml("m.yaml", located)
    [error] = caught.value.errors
    assert (error.line, error.column) == (1, 14)
    assert f"as {kind} (tag !!{kind})" in error.message


def test_an_explicit_tag_that_fits_converts():
    assert read_yaml("m.yaml", "a: !!float 3\nb: !!str 4\n").data == {"a": 3.0, "b": "4"}


@pytest.mark.parametrize("shape", ["[", "{a: ", "- "])
def test_nesting_past_the_limit_is_refused_where_it_passes_it(shape):
    deep = shape * (MAX_DEPTH + 20) + "1"
    closing = {"[": "]", "{a: ": "}", "- ": ""}[shape] * (MAX_DEPTH + 20)
    text = (
        deep + closing
        if shape != "- "
        else "\n".join("  " * i + "- " for i in range(MAX_DEPTH + 20)) + "1\n"
    )
    with pytest.raises(MissionError) as caught:
        read_yaml("m.yaml", text)
    [error] = caught.value.errors
    assert f"nested more than {MAX_DEPTH} levels deep" in error.message


def test_nesting_within_the_limit_is_read():
    text = "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1)
    assert read_yaml("m.yaml", text).data is not None


@pytest.mark.parametrize("char", ["\x00", "\x01", "\x1b", "\ufffe"])
def test_a_control_character_is_reported_where_it_stands(char):
    text = f"mission: m\ndescription: ab{char}c\n"
    with pytest.raises(MissionError) as caught:
        read_yaml("m.yaml", text)
    [error] = caught.value.errors
    assert (error.line, error.column) == (2, 16)
    assert f"#x{ord(char):04x}" in error.message


def test_a_yaml_1_1_exponent_is_explained():
    text = (
        HEAD
        + "world: {bodies: {node_mass: 1.0e3}}\ntree: {sequence: s, children: ["
        + DOCK
        + "]}\n"
    )
    [error] = errors_of(text)
    assert error.startswith("m.yaml:3:29: world.bodies.node_mass:")
    assert "write 1.0e+3, the exponent with a sign" in error


@pytest.mark.parametrize(
    ("value", "written"),
    [("1e3", "1.0e+3"), ("1e+3", "1.0e+3"), ("2E+1", "2.0E+1"), ("1e+300", "1.0e+300"),
     ("1.0e3", "1.0e+3"), ("-1e-3", "-1.0e-3"), (".5e3", "0.5e+3")],
)  # fmt: skip
def test_every_exponent_yaml_1_1_reads_as_text_gets_advice_that_works(value, written):
    # Before: `1e3` was told to write `1e+3`, which PyYAML reads as text too.
    assert isinstance(yaml.safe_load(value), str)
    assert isinstance(yaml.safe_load(written), float)  # the advice, checked by PyYAML
    child = "{task: t, skill: manipulator.dock, params: {side: 0, end: first}}"
    timeout = f"{{timeout: w, seconds: {value}, child: {child}}}"
    [error] = errors_of(HEAD + f"tree: {{sequence: s, children: [{timeout}]}}\n")
    assert error.startswith("m.yaml:3:54: tree.children[0].seconds: Input should be a valid")
    assert f"(YAML 1.1 reads {value} as text: write {written}, " in error


def test_an_exponent_in_a_whole_number_field_is_advised_as_digits():
    text = HEAD + "attempts: 1e3\ntree: {sequence: s, children: [" + DOCK + "]}\n"
    [error] = errors_of(text)
    assert error.endswith("(YAML 1.1 reads 1e3 as text: write 1000)")


def test_a_quoted_number_gets_no_exponent_hint():
    text = (
        HEAD + "world: {physics: {substeps: '6'}}\ntree: {sequence: s, children: [" + DOCK + "]}\n"
    )
    [error] = errors_of(text)
    assert "exponent" not in error


def nested_repeats(counts: list[int]) -> str:
    text, indent = HEAD + "tree:\n", "  "
    for i, count in enumerate(counts):
        text += f"{indent}repeat: r{i}\n{indent}count: {count}\n{indent}child:\n"
        indent += "  "
    return text + f"{indent}{DOCK}\n"


def test_nested_repeats_over_the_budget_are_refused_at_the_count_that_breaks_it():
    [error] = errors_of(nested_repeats([1000, 1000, 1000]))
    # r1 (1000 x r2's 1001 nodes) is the innermost repeat over the budget
    assert error.startswith("m.yaml:8:12: repeat 'r1': count 1000 x 1,001 nodes each")
    assert f"more than the limit of {MAX_PLAN_NODES:,}" in error


def test_repeats_within_the_budget_are_expanded():
    plan = load_plan("m.yaml", text=nested_repeats([10, 10, 10]))
    assert len(plan.tasks()) == 1000


def chain(depth: int, used: bool) -> str:
    """Subtree s_k uses s_(k-1) twice: s_k unrolls to 2^(k+1) - 1 nodes."""
    text = HEAD + f"subtrees:\n  s0: {{tree: {DOCK}}}\n"
    for k in range(1, depth):
        text += (
            f"  s{k}: {{tree: {{sequence: q, children: [{{subtree: s{k - 1}, name: a}}, "
            f"{{subtree: s{k - 1}, name: b}}]}}}}\n"
        )
    root = f"{{subtree: s{depth - 1}}}" if used else DOCK
    return text + f"tree: {{sequence: root, children: [{root}]}}\n"


def test_subtree_fan_out_over_the_budget_is_refused_even_unused():
    errors = errors_of(chain(20, used=False))
    # every s_k over the budget is too big because of the same sequence
    assert len(errors) == 1 and "sequence 'q': its children unroll to" in errors[0]


def test_each_subtree_definition_is_expanded_once(monkeypatch):
    calls: list[str] = []
    original = plan_module._Expander.expand

    def counting(self, node, path, *args, **kwargs):
        calls.append(path[1] if path[:1] == ("subtrees",) else "tree")
        return original(self, node, path, *args, **kwargs)

    monkeypatch.setattr(plan_module._Expander, "expand", counting)
    load_plan("m.yaml", text=chain(12, used=False))
    # each definition's own check walks its few nodes, not its unrolled uses
    assert len(calls) < 12 * 4 + 10


def test_a_subtree_cycle_is_still_reported_when_unused():
    text = HEAD + (
        "subtrees:\n"
        "  a: {tree: {sequence: x, children: [{subtree: b}]}}\n"
        "  b: {tree: {sequence: y, children: [{subtree: a}]}}\n"
        f"tree: {{sequence: root, children: [{DOCK}]}}\n"
    )
    errors = errors_of(text)
    assert any("subtree 'a' uses itself" in e for e in errors)
    assert any("subtree 'b' uses itself" in e for e in errors)


def test_a_subtree_that_uses_itself_beside_a_big_repeat_is_refused_at_once():
    """The culprit search followed the self-use into the subtree again, and
    again: `validate` never ended (and run, show, sweep and report with it)."""
    text = HEAD + (
        "subtrees:\n"
        "  s:\n"
        "    tree:\n"
        "      sequence: q\n"
        "      children:\n"
        "        - {subtree: s, name: me}\n"
        f"        - {{repeat: r, count: 200, child: {{repeat: r2, count: 200, child: {DOCK}}}}}\n"
        "tree: {sequence: root, children: [{subtree: s}]}\n"
    )
    errors = errors_of(text)
    assert any("repeat 'r': count 200 x 201 nodes each" in e for e in errors), errors


def single_chain(links: int) -> str:
    """Subtree s_k uses s_(k-1) once: the mission unrolls links + 2 levels deep."""
    text = HEAD + f"subtrees:\n  s0: {{tree: {{sequence: q, children: [{DOCK}]}}}}\n"
    for k in range(1, links):
        text += f"  s{k}: {{tree: {{sequence: q, children: [{{subtree: s{k - 1}}}]}}}}\n"
    return text + f"tree: {{sequence: root, children: [{{subtree: s{links - 1}}}]}}\n"


@pytest.mark.parametrize("links", [MAX_PLAN_DEPTH - 1, 247, 2000])
def test_a_chain_of_subtrees_deeper_than_the_limit_is_refused_once_where_it_crosses(links):
    """247 links (12 KB) once raised RecursionError; the error is at the use
    inside the first subtree too deep, the same for every longer one."""
    [error] = errors_of(single_chain(links))
    line = MAX_PLAN_DEPTH + 3  # s_(MAX_PLAN_DEPTH - 1)'s line: it uses s_(MAX_PLAN_DEPTH - 2)
    assert error.startswith(f"m.yaml:{line}:")
    assert f"subtree 's{MAX_PLAN_DEPTH - 2}' unrolls {MAX_PLAN_DEPTH} levels deep under 1" in error
    assert f"more than the limit of {MAX_PLAN_DEPTH} levels" in error


def test_a_chain_at_the_depth_limit_is_expanded():
    plan = load_plan("m.yaml", text=single_chain(MAX_PLAN_DEPTH - 2))
    depth, nodes = 0, [(plan.root, 1)]
    while nodes:
        node, level = nodes.pop()
        depth = max(depth, level)
        nodes.extend((child, level + 1) for child in node.children)
    assert depth == MAX_PLAN_DEPTH

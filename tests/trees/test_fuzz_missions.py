"""The mission fuzzer: seeded mutants of the shipped missions (a scalar
replaced by a targeted value, a node cut, copied or nested deeper, a line
dropped) must either load or be refused with located errors, quickly;
nothing else may come out of `load_plan`. A few hundred in the ordinary
suite; thousands, and runs of the accepted ones, under `-m fuzz`."""

from __future__ import annotations

import random
import time
from pathlib import Path

import pytest
import yaml

from executive.run import RunCrashed, RunSpec, run_once
from trees.errors import MissionError
from trees.plan import load_plan

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "missions").glob("*.yaml"))
MISSIONS = [p for p in SHIPPED if p.name != "operators.yaml"]

TARGETED = [
    ".inf", "-.inf", ".nan", "-1", "0", "-0.0", "1.0e+300", "1.0e300", "1e-300", "''", "~",
    "!!float abc", "!!int abc", "!!bool abc", '!!float ""', "!!null x", "!!str 7", "[]", "{}",
    "999999999999999999999999", "1000", "1001", "'٣'", "'²'", "\"\\x00\"", "yes", "on",
    "[" * 80 + "]" * 80, "{a: 1}", "&a 1", "*a", "!!python/object:os.system x", "0x10", "1_000",
]  # fmt: skip


def scalar_spans(text: str) -> list[tuple[int, int]]:
    """(start, end) of every scalar value of the document."""
    spans = []
    nodes = [yaml.compose(text, Loader=yaml.SafeLoader)]
    while nodes:
        node = nodes.pop()
        if isinstance(node, yaml.ScalarNode):
            spans.append((node.start_mark.index, node.end_mark.index))
        elif isinstance(node, yaml.SequenceNode):
            nodes.extend(node.value)
        elif isinstance(node, yaml.MappingNode):
            nodes.extend(value for _, value in node.value)
    return sorted(spans)


def mutant(text: str, spans: list[tuple[int, int]], rng: random.Random) -> str:
    kind = rng.randrange(6)
    start, end = rng.choice(spans)
    if kind <= 2:  # a targeted value where a scalar was
        return text[:start] + rng.choice(TARGETED) + text[end:]
    lines = text.splitlines(keepends=True)
    i = rng.randrange(len(lines))
    if kind == 3:  # a line dropped
        return "".join(lines[:i] + lines[i + 1 :])
    if kind == 4:  # a line copied (duplicate keys, doubled children)
        return "".join(lines[: i + 1] + lines[i:])
    # a number made big: counts multiply
    return text[:start] + str(rng.choice([10, 1000, 10**6, 2**63])) + text[end:]


def check_mutants(count: int, seed: int) -> dict[str, int]:
    rng = random.Random(seed)
    sources = [(p, p.read_text()) for p in MISSIONS]
    spans = {p: scalar_spans(t) for p, t in sources}
    outcomes = {"loaded": 0, "refused": 0}
    for case in range(count):
        path, text = rng.choice(sources)
        mutated = mutant(text, spans[path], rng)
        started = time.process_time()
        try:
            load_plan(str(path), text=mutated)
            outcomes["loaded"] += 1
        except MissionError as exc:
            assert exc.errors, case
            assert all(e.path == str(path) and e.line >= 1 and e.column >= 1 for e in exc.errors)
            outcomes["refused"] += 1
        # generous: a slow reader or an unbudgeted expansion takes seconds
        assert time.process_time() - started < 2.0, (case, mutated)
    return outcomes


def test_mutants_of_the_shipped_missions_load_or_are_refused_located():
    outcomes = check_mutants(300, seed=1503)
    assert outcomes["loaded"] > 20 and outcomes["refused"] > 100


def test_the_shipped_profiles_mutated_load_or_are_refused_located():
    from trees.profiles import load_operator_profiles

    path = ROOT / "missions" / "operators.yaml"
    text = path.read_text()
    spans = scalar_spans(text)
    rng = random.Random(1504)
    for _ in range(150):
        mutated = mutant(text, spans, rng)
        try:
            load_operator_profiles(str(path), text=mutated)
        except MissionError as exc:
            assert all(e.path == str(path) for e in exc.errors)


@pytest.mark.fuzz
def test_many_more_mutants():
    check_mutants(5000, seed=15)


@pytest.mark.fuzz
def test_accepted_world_mutants_run_to_an_end(tmp_path):
    """A world value the schema accepts never crashes a run."""
    rng = random.Random(1505)
    text = (ROOT / "missions" / "square.yaml").read_text()
    from world import WorldSettings

    schema = WorldSettings.model_json_schema()
    defs = schema["$defs"]
    ran = 0
    while ran < 12:
        section = rng.choice(sorted(schema["properties"]))
        ref = schema["properties"][section].get("$ref", "").rsplit("/", 1)[-1]
        fields = {
            k: v
            for k, v in defs.get(ref, {}).get("properties", {}).items()
            if v.get("type") in ("number", "integer")
        }
        if not fields:
            continue
        name = rng.choice(sorted(fields))
        bound = rng.choice(["minimum", "maximum"])
        if bound not in fields[name]:
            continue
        value = fields[name][bound]
        mission = tmp_path / f"w{ran}.yaml"
        mission.write_text(
            text.replace("\ntree:", f"\nworld: {{{section}: {{{name}: {value!r}}}}}\ntree:", 1)
            .replace("calibration: calibration/", f"calibration: {ROOT}/missions/calibration/")
        )
        try:
            result = run_once(RunSpec(str(mission), max_sim_time=1800.0))
        except MissionError:
            continue  # the value breaks a rule between fields: refused, located
        except RunCrashed as exc:
            pytest.fail(f"{section}.{name} = {value}: {exc}")
        assert result.status in ("SUCCESS", "FAILURE")
        ran += 1

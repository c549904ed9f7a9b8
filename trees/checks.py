"""Static checks of an expanded plan, before anything runs.

- Error: one agent in two branches of a `parallel`. An agent does one thing
  at a time: the world refuses the second attempt (`agent ... is busy`), so
  the mission could not run. Reported at the task in each branch.
- Warning: an ordering whose preconditions cannot hold. The plan is walked
  in the order it runs, with an abstract state of what the team can observe
  (where the base is, what the gripper holds, which ends are latched, which
  node the crane braces, which ends the eye has acquired), each task assumed
  to succeed; a task whose precondition does not hold at that point would
  fail every attempt (e.g. grasping beam 2 while the base is at side 0).
  The preconditions and effects are those each skill declares
  (`world.actions.ACTIONS`, its `needs` and `makes` of `world/facts.py`,
  which its controller's `on_start` refuses to start without), so a skill
  is checked without a word of it here; a selector is fine when one branch is,
  and nothing under a `force_success` is reported (its author expects
  failure).
- Warning: no `calibration:` (or an empty one, or a calibration file that
  holds no attempts) while a model policy (principled, full, lookahead and
  its variants: `arbitration.policies.FAMILIES`) decides a task: the system
  model has no data, so that policy never hands a task to the operator.
- Warning: a skill with no `operator_prior` decided by a model policy: the
  human model has no estimate before the operator's first trial of it
  (unless the store has other operators' trials), so it is never handed to
  them.

`executive validate` prints warnings and exits 0; `--strict` makes them
errors.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, assert_never

from arbitration.policies import reads_models
from trees.errors import SourceError
from trees.schema import Mission
from trees.source import Located, Path
from world import ACTIONS, node_of
from world.facts import (
    Acquired,
    AtStation,
    Braced,
    Fact,
    GripEmpty,
    Holding,
    Latched,
    Unbraced,
)

if TYPE_CHECKING:  # trees.plan runs these checks
    from trees.plan_nodes import PlanNode



@dataclass(frozen=True)
class Findings:
    errors: tuple[SourceError, ...]
    warnings: tuple[SourceError, ...]


def check_plan(
    root: PlanNode, mission: Mission, located: Located, empty_calibration: bool = False
) -> Findings:
    """The errors and warnings of an expanded plan (each location once);
    `empty_calibration`: the calibration file was read and holds no attempts."""
    warnings = [
        *_Ordering(located, mission.world.layout.sides).walk(root),
        *_model_inputs(root, mission, located, empty_calibration),
    ]
    return Findings(tuple(structure_errors(root, located)), tuple(_once(warnings)))


def structure_errors(root: PlanNode, located: Located) -> list[SourceError]:
    """The errors a tree's shape shows, each location once. They hold of
    the parts of a tree that expanded when others did not (what a part
    that did not adds can only be more), so `validate` says them with the
    other mistakes of a file."""
    return _once([*_parallel_agents(root, located), *_reactive_tasks(root, located)])


def _once(found: Iterable[SourceError]) -> list[SourceError]:
    """The first finding at each location (a subtree used n times is one text)."""
    seen: dict[tuple[str, int, int], SourceError] = {}
    for f in found:
        seen.setdefault((f.path, f.line, f.column), f)
    return sorted(seen.values())


def _tasks(node: PlanNode) -> Iterator[PlanNode]:
    return (n for n in node.walk() if n.kind == "task")


# -- one agent, two branches ----------------------------------------------
def _parallel_agents(root: PlanNode, located: Located) -> Iterator[SourceError]:
    for node in root.walk():
        if node.kind != "parallel":
            continue
        first: dict[str, tuple[int, PlanNode]] = {}  # agent -> (branch, its first task there)
        for branch, child in enumerate(node.children):
            mine: dict[str, PlanNode] = {}
            for task in _tasks(child):
                assert task.agent is not None
                mine.setdefault(task.agent, task)
            for agent, task in mine.items():
                if agent not in first:
                    first[agent] = (branch, task)
                    continue
                _, other = first[agent]
                message = (
                    f"agent {agent} is in two branches of parallel '{node.name}': task "
                    f"'{other.name}' ({other.skill}) and task '{task.name}' ({task.skill}); an "
                    "agent does one thing at a time, so put them in one branch, in order"
                )
                yield located.error(other.source, message)
                yield located.error(task.source, message)


# -- a reactive composite starts again from its first child ---------------
def _reactive_tasks(root: PlanNode, located: Located) -> Iterator[SourceError]:
    """A `memory: false` sequence or selector ticks its children from the
    first again on every tick, so a task before its last child would be
    started again once it had finished (a second grasp, a third ...):
    only conditions may come before the last child."""
    for node in root.walk():
        if node.kind not in ("sequence", "selector") or node.memory:
            continue
        for child in node.children[:-1]:
            task = next(_tasks(child), None)
            if task is not None:
                yield located.error(
                    task.source,
                    f"{node.kind} '{node.name}' has memory: false, so every tick starts again "
                    f"from its first child and task '{task.name}' ({task.skill}) would run again "
                    f"after it finished; give the {node.kind} memory: true, or put only "
                    "conditions before its last child",
                )


# -- orderings --------------------------------------------------------------
@dataclass(frozen=True)
class _State:
    """What the team can observe, as the walk assumes it."""

    base_side: int = 0
    held: int | None = None
    latched: frozenset[tuple[int, str]] = frozenset()
    acquired: frozenset[tuple[int, str]] = frozenset()
    braced: int | None = None


@dataclass
class _Ordering:
    located: Located
    sides: int
    quiet: int = 0  # inside a force_success: nothing reported
    found: list[SourceError] = field(default_factory=list)

    def walk(self, root: PlanNode) -> list[SourceError]:
        self.run(root, _State())
        return self.found

    def run(self, node: PlanNode, state: _State) -> _State:
        """The state after `node`, reporting its tasks that cannot start."""
        if node.kind == "task":
            return self.task(node, state)
        if node.kind == "selector":
            return self.selector(node, state)
        if node.kind == "force_success":
            self.quiet += 1
            try:
                return self.run(node.children[0], state)
            finally:
                self.quiet -= 1
        for child in node.children:  # sequences, parallels in order, decorators
            state = self.run(child, state)
        return state

    def selector(self, node: PlanNode, state: _State) -> _State:
        """Fine if some branch with tasks is: then its state follows (a
        branch of conditions only, such as a skip, changes nothing the walk
        knows of); else the first such branch's problems are reported."""
        tried = []
        for child in node.children:
            if not any(True for _ in _tasks(child)):
                continue
            branch = _Ordering(self.located, self.sides, self.quiet)
            after = branch.run(child, state)
            if not branch.found:
                return after
            tried.append((branch.found, after))
        if not tried:
            return state
        found, after = tried[0]
        self.found += found
        return after

    def task(self, node: PlanNode, s: _State) -> _State:
        assert node.skill is not None
        skill, contract = node.skill, ACTIONS[node.skill].contract
        side = node.params.get(contract.side)
        end = str(node.params.get(contract.end, "")) if contract.end else ""
        assert isinstance(side, int)
        at = _Task(side, end, node_of(side, end, self.sides), node.mode, self.sides)
        why = next(filter(None, (_unmet(need, s, at) for need in contract.needs)), None)
        after = s
        for fact in contract.makes:
            after = _made(fact, after, at)
        if why is not None and not self.quiet:
            message = (
                f"task '{node.name}' ({skill} {_params(node)}) cannot succeed where it runs: "
                f"by then {why}, so every attempt would fail"
            )
            self.found.append(self.located.error(node.source, message))
        return after  # as if it had succeeded: later tasks are judged on their own


@dataclass(frozen=True)
class _Task:
    """A task's beam, end and node (its skill's contract names the
    parameters), its fixed mode and the structure's sides."""

    side: int
    end: str
    node: int
    mode: str | None
    sides: int


def _unmet(need: Fact, s: _State, t: _Task) -> str | None:
    """Why `need` does not hold in `s` for task `t` (None: it holds)."""
    match need:
        case AtStation(who=who, offset=offset):
            station = (t.side + offset) % t.sides
            if s.base_side != station:
                return f"the {who} is at side {s.base_side}'s station, not side {station}'s"
        case GripEmpty():
            if s.held is not None:
                return f"the gripper holds beam {s.held} still"
        case Holding():
            if s.held != t.side:
                return _not_holding(s.held, t.side)
        case Latched(end=end, when_end=when):
            end = end or t.end
            if (when is None or t.end == when) and (t.side, end) not in s.latched:
                return f"beam {t.side}'s {end} end is not docked yet"
        case Acquired(system_only=only):
            if (not only or t.mode == "autonomous") and (t.side, t.end) not in s.acquired:
                return f"no pose estimate of beam {t.side}'s {t.end} end (acquire it first)"
        case Braced():
            if s.braced != t.node:
                return f"the crane is not bracing node {t.node}"
        case Unbraced():
            if s.braced is not None:
                return f"the crane braces node {s.braced} still"
        case _:
            assert_never(need)
    return None


def _made(fact: Fact, s: _State, t: _Task) -> _State:
    """`s` once a task `t` made `fact` hold."""
    match fact:
        case AtStation(offset=offset):
            return replace(s, base_side=(t.side + offset) % t.sides)
        case GripEmpty():
            return replace(s, held=None)
        case Holding():
            return replace(s, held=t.side)
        case Latched(end=end):
            return replace(s, latched=s.latched | {(t.side, end or t.end)})
        case Acquired():  # the eye holds one estimate: the newest
            return replace(s, acquired=frozenset({(t.side, t.end)}))
        case Braced():
            return replace(s, braced=t.node)
        case Unbraced():
            return replace(s, braced=None)
        case _:
            assert_never(fact)


def _beam(held: int | None) -> str:
    return "nothing" if held is None else f"beam {held}"


def _not_holding(held: int | None, side: int) -> str:
    return f"the gripper holds {_beam(held)}, not beam {side}"


def _params(node: PlanNode) -> str:
    return " ".join(f"{k}={v}" for k, v in node.params.items())


# -- what the models need ---------------------------------------------------
def _model_inputs(
    root: PlanNode, mission: Mission, located: Located, empty_calibration: bool
) -> Iterator[SourceError]:
    modelled = [
        t
        for t in _tasks(root)
        if t.mode is None and reads_models(t.policy or mission.policy.name)
    ]
    if not modelled:
        return
    if mission.calibration is None or empty_calibration:
        names = sorted({t.policy or mission.policy.name for t in modelled})
        key = ("calibration",) in located.key_positions
        yield located.error(
            ("calibration",) if key else ("mission",),
            f"{_no_data(mission, empty_calibration, not key)}: the system model has no data, so "
            f"the {' and '.join(names)} policy never hands a task to the operator (the system "
            "attempts every task, failures or not, until its own attempts calibrate it); make "
            "the data with `executive calibrate` and name the file here",
            at_key=True,
        )
    yield from _priors(modelled, mission, located)


def _no_data(mission: Mission, empty_calibration: bool, named: bool) -> str:
    """Why the system model has no data: no `calibration:`, an empty one, or
    a file that holds no attempts."""
    if empty_calibration:
        return f"calibration file {mission.calibration} holds no attempts"
    return "no `calibration:`" if named else "`calibration:` names no file"


def _priors(
    modelled: list[PlanNode], mission: Mission, located: Located
) -> Iterator[SourceError]:
    priors = {k for k, s in mission.skills.items() if s.operator_prior is not None}
    reported: set[str] = set()
    for task in modelled:
        assert task.skill is not None
        if task.operator_prior is not None or task.skill in priors or task.skill in reported:
            continue
        reported.add(task.skill)
        path: Path = (*task.source, "skill")
        yield located.error(
            path,
            f"{task.skill} has no operator_prior (in `skills:` or on the task): before the "
            "operator's first trial of it the policy has no estimate of their time, so it never "
            "hands them the task (unless the model store has other operators' trials)",
        )

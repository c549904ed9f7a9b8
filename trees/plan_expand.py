"""The expander (a room of `trees.plan`): one walk of a mission that
checks it against the world (every task's agent in the mission and able to
perform the action, every subtree there, every `$variable` defined, every
parameter of the type and value the action expects) and expands repeats
and subtrees into a concrete tree of `PlanNode`s with stable ids
(`square/side[2]/dock_first`), each problem collected and located.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import MappingProxyType

from arbitration.policies import get_policy
from trees.errors import SourceError, did_you_mean
from trees.kinds import KIND_OF_MODEL, NodeKind
from trees.plan_nodes import PlanNode
from trees.plan_params import (
    Scope,
    _param,
    _type_of,
    _Typed,
    as_declared,
    declared_scope,
    fits,
    param_defaults,
    param_types,
    variable_names,
)
from trees.plan_walk import _inner, _used_by
from trees.schema import (
    ConditionNode,
    Mission,
    Node,
    ParallelNode,
    RepeatNode,
    SubtreeNode,
    TaskNode,
)
from trees.source import Located, Path
from world import ACTIONS, AGENTS, ActionSpec
from world.conditions import CONDITIONS


class _Expander:
    def __init__(self, mission: Mission, located: Located, broken: frozenset[str] = frozenset()):
        self.mission = mission
        self.located = located
        self.broken = broken  # subtrees that did not fit the schema
        self.errors: list[SourceError] = []
        self.agents = list(AGENTS)
        self.sides = mission.world.layout.sides
        self.bad_counts: set[object] = set()  # repeats' counts that make a side too many
        self.definition_only = False  # checking a subtree on its own: uses are bound only
        # a composite lost a child that did not expand (its error said): the
        # tree is kept without it, for the checks of its shape alone
        self.partial = False

    def fail(self, path: Path, message: str, at_key: bool = False) -> None:
        self.errors.append(self.located.error(path, message, at_key))

    # -- the parts of a mission other than its tree ---------------------
    def check_header(self) -> None:
        m = self.mission
        seen: set[str] = set()
        for i, agent in enumerate(m.agents):
            if agent not in self.agents:
                self.fail(("agents", i), self.unknown_agent(agent))
            if agent in seen:
                self.fail(("agents", i), f"agent '{agent}' is listed twice")
            seen.add(agent)
        for skill, settings in m.skills.items():
            spec = self.skill_spec(skill, ("skills", skill), at_key=True)
            if spec and settings.mode == "autonomous" and not spec.autonomous:
                self.fail(("skills", skill, "mode"), f"{skill} cannot run autonomously")
            if spec:
                self.check_context(spec, settings.context)
        self.check_policy(m.policy.name, ("policy", "name"))

    def check_policy(self, name: str, path: Path) -> None:
        try:
            get_policy(name)
        except ValueError as exc:
            self.fail(path, str(exc))  # get_policy's words, a did-you-mean with them

    def unknown_agent(self, agent: str) -> str:
        hint = did_you_mean(agent, self.agents)
        return f"unknown agent '{agent}'{hint}; the world's agents: {', '.join(self.agents)}"

    def allowed(self, allowed: Mapping[str, tuple[object, ...]]) -> dict[str, tuple[object, ...]]:
        """Allowed parameter values in this mission's world: its sides only."""
        narrowed = dict(allowed)
        if "side" in narrowed:
            narrowed["side"] = tuple(range(self.sides))
        return narrowed

    def check_context(self, spec: ActionSpec, names: Sequence[str]) -> None:
        """A skill's `context`: parameters of its action, each named once,
        of a skill the system can perform (else it has no system model)."""
        path = ("skills", spec.skill, "context")
        if names and not spec.autonomous:
            self.fail(
                path,
                f"{spec.skill} cannot run autonomously, so it has no system model to key by "
                "context",
            )
            return
        seen: set[str] = set()
        for i, name in enumerate(names):
            if name not in spec.params:
                hint = did_you_mean(name, spec.params)
                known = ", ".join(spec.params) or "none"
                message = f"{spec.skill} has no parameter '{name}'{hint}; its parameters: {known}"
                self.fail((*path, i), message)
            elif name in seen:
                self.fail((*path, i), f"context parameter '{name}' is listed twice")
            seen.add(name)

    def skill_spec(self, skill: str, path: Path, at_key: bool = False) -> ActionSpec | None:
        agent, action = skill.split(".", 1)
        if agent not in self.agents:
            self.fail(path, self.unknown_agent(agent), at_key)
            return None
        if agent not in self.mission.agents:
            # A world's agent, so not a misspelling here (a misspelt one in
            # `agents` is reported there): it is missing from the list.
            listed = ", ".join(self.mission.agents)
            message = (
                f"agent '{agent}' is not in this mission's `agents` ({listed}): add it there"
            )
            self.fail(path, message, at_key)
            return None
        spec = ACTIONS.get(skill)
        if spec is None:
            actions = [s.action for s in ACTIONS.values() if s.agent == agent]
            hint = did_you_mean(action, actions)
            self.fail(
                path, f"{agent} cannot '{action}'{hint}; its actions: {', '.join(actions)}", at_key
            )
        return spec

    # -- the tree --------------------------------------------------------
    def expand(
        self,
        node: Node,
        path: Path,
        scope: Scope,
        parent_id: str,
        stack: tuple[str, ...],
        suffix: str = "",
        rename: str | None = None,
    ) -> PlanNode | None:
        """The plan of `node`, named `rename` (a subtree's use) or its own
        name, plus `suffix` (`[i]` inside a repeat)."""
        if isinstance(node, SubtreeNode):
            return self.subtree(node, path, scope, parent_id, stack, suffix, rename)
        kind = KIND_OF_MODEL[type(node)]
        name: str = (rename or getattr(node, kind.name)) + suffix
        if isinstance(node, TaskNode):
            return self.task(node, path, scope, parent_id, name)
        if isinstance(node, ConditionNode):
            return self.condition(node, path, scope, parent_id, name)
        if kind.role == "decorator":
            return self.decorator(node, kind, name, path, scope, parent_id, stack)
        if isinstance(node, RepeatNode):
            node_id = f"{parent_id}/{name}" if parent_id else name
            children: list[PlanNode | None] = []
            for i in range(node.count):
                inner = dict(scope)
                if node.var:
                    inner[node.var] = i
                    inner["@" + node.var] = (*path, "count")
                    inner.pop("%" + node.var, None)  # a loop variable, not a parameter
                child = self.expand(node.child, (*path, "child"), inner, node_id, stack, f"[{i}]")
                children.append(child)
            return self.composite("sequence", name, node_id, path, children)
        node_id = f"{parent_id}/{name}" if parent_id else name
        written = _inner(node)  # a composite's children
        children = [
            self.expand(child, (*path, *step), scope, node_id, stack) for step, child in written
        ]
        self.unique_names([child for _, child in written], path)
        if (
            isinstance(node, ParallelNode)
            and isinstance(node.success, int)
            and node.success > len(children)
        ):
            self.fail(
                (*path, "success"),
                f"`success: {node.success}` of a parallel of {len(children)} children "
                "can never be met",
            )
        return self.composite(kind.name, name, node_id, path, children, **_settings(node, kind))

    def composite(
        self,
        kind: str,
        name: str,
        node_id: str,
        path: Path,
        children: Sequence[PlanNode | None],
        **settings: object,
    ) -> PlanNode:
        built = tuple(c for c in children if c is not None)
        if len(built) < len(children):
            self.partial = True
        return PlanNode(node_id, name, kind, path, built, **settings)  # type: ignore[arg-type]

    def decorator(
        self,
        node: Node,
        kind: NodeKind,
        name: str,
        path: Path,
        scope: Scope,
        parent_id: str,
        stack: tuple[str, ...],
    ) -> PlanNode | None:
        """A decorator node of one child (retry, timeout, invert, force_*,
        once), with the settings its kind carries (a retry's attempts ...)."""
        node_id = f"{parent_id}/{name}" if parent_id else name
        ((step, written),) = _inner(node)
        child = self.expand(written, (*path, *step), scope, node_id, stack)
        return self.composite(kind.name, name, node_id, path, [child], **_settings(node, kind))

    def condition(
        self, node: ConditionNode, path: Path, scope: Scope, parent_id: str, name: str
    ) -> PlanNode | None:
        spec = CONDITIONS.get(node.check)
        if spec is None:
            hint = did_you_mean(node.check, CONDITIONS)
            known = ", ".join(CONDITIONS)
            message = f"unknown condition '{node.check}'{hint}; conditions: {known}"
            self.fail((*path, "check"), message)
            for key, raw in node.params.items():  # still report undefined variables
                self.resolve(raw, (*path, "params", key), scope)
            return None
        owner = f"condition '{spec.name}'"
        params = self.bind(
            node.params, spec.params, self.allowed(spec.allowed), owner, (*path, "params"), scope
        )
        if params is None:
            return None
        return PlanNode(
            f"{parent_id}/{name}",
            name,
            "condition",
            path,
            skill=spec.name,
            params=MappingProxyType({key: _param(value) for key, value in params.items()}),
        )

    def name_of(self, node: Node) -> str | None:
        """The name a child will have, known before expanding it."""
        if isinstance(node, SubtreeNode):
            definition = self.mission.subtrees.get(node.subtree)
            if node.name is not None or definition is None:
                return node.name
            node = definition.tree
        name: str = getattr(node, KIND_OF_MODEL[type(node)].name)
        return name

    def unique_names(self, children: Sequence[Node], path: Path) -> None:
        seen: set[str] = set()
        for i, child in enumerate(children):
            name = self.name_of(child)
            if name is None:  # an unknown subtree's use, unnamed: reported already
                continue
            if name in seen:
                self.fail(
                    (*path, "children", i), f"two children named '{name}': node ids must be unique"
                )
            seen.add(name)

    def resolve(self, value: object, path: Path, scope: Scope) -> tuple[bool, object]:
        if isinstance(value, str) and value.startswith("$"):
            name = value[1:]
            if name not in scope:
                known = [f"${k}" for k in variable_names(scope)]
                self.fail(path, f"undefined variable '{value}'{did_you_mean(value, known)}")
                return False, None
            return True, scope[name]
        return True, value

    def bind(
        self,
        given: Mapping[str, object],
        expected: Mapping[str, type],
        allowed: Mapping[str, tuple[object, ...]],
        owner: str,
        path: Path,
        scope: Scope,
        defaults: Mapping[str, object] | None = None,
    ) -> dict[str, object] | None:
        """Resolve the values of a task's `params` or a subtree's `args` (at
        `path`) in `scope` and check them against what `owner` expects:
        no unknown names, none missing (but those with `defaults`), the
        right types and allowed values. The bound values, or None after
        reporting every problem."""
        defaults = defaults or {}
        bound: dict[str, object] = {}
        ok = True
        for key, raw in given.items():
            where = (*path, key)
            if key not in expected:
                hint = did_you_mean(key, expected)
                self.fail(where, f"{owner} has no parameter '{key}'{hint}", at_key=True)
                ok = False
                continue
            resolved, value = self.resolve(raw, where, scope)
            if resolved and key == "side" and self.side_out_of_range(value, raw, scope):
                ok = False  # reported at the repeat's count that made it
            else:
                ok &= resolved and self.check_value(
                    owner, key, value, expected[key], allowed.get(key), where, raw, scope
                )
            bound[key] = as_declared(value, expected[key])
        for key, kind in expected.items():
            if key in given:
                continue
            if key in defaults:
                bound[key] = as_declared(defaults[key], kind)
                continue
            self.fail(path, f"{owner} needs parameter '{key}' ({kind.__name__})")
            ok = False
        return bound if ok else None

    def side_out_of_range(self, value: object, raw: object, scope: Scope) -> bool:
        """Is `value`, a loop variable's (`raw` is `$name`), a side the
        structure lacks? Then it is reported once, at the `count` that made
        it: "the structure has 4 sides; `count: 6` on line 31 makes side 4"."""
        if not (isinstance(raw, str) and raw.startswith("$")):
            return False
        count_path = scope.get("@" + raw[1:])
        if not isinstance(count_path, tuple) or not isinstance(value, int):
            return False
        if isinstance(value, bool) or 0 <= value < self.sides:
            return False
        if count_path in self.bad_counts:
            return True  # its first side out of range is reported already
        self.bad_counts.add(count_path)
        line, _ = self.located.positions.get(count_path, (0, 0))
        count = self.mission_value(count_path)
        self.fail(
            count_path,
            f"the structure has {self.sides} sides (world.layout.sides); `count: {count}` on "
            f"line {line} makes side {value}",
        )
        return True

    def mission_value(self, path: Path) -> object:
        data: object = self.located.data
        for element in path:
            data = data[element] if isinstance(data, dict | list) else None  # type: ignore[index]
        return data

    def check_value(
        self,
        owner: str,
        key: str,
        value: object,
        kind: type,
        allowed: tuple[object, ...] | None,
        path: Path,
        raw: object,
        scope: Scope,
    ) -> bool:
        if not fits(_type_of(value), kind):
            wanted = f"parameter '{key}' of {owner} must be {kind.__name__}"
            if not (isinstance(raw, str) and raw.startswith("$")):
                self.fail(path, f"{wanted}, got {value!r}")
                return False
            # A variable's value: the mistake is the type it has, said once
            # whatever its value (each copy of a repeat, each use of a subtree).
            name = raw[1:]
            declared = scope.get("%" + name)
            if isinstance(declared, type):
                what = f"subtree parameter '{name}' is declared {declared.__name__}"
            else:
                declared, what = int, f"loop variable '{name}' is an int"
            if not fits(declared, kind):
                self.fail(path, f"{wanted}, got {raw}: {what}")
            # else a default of the wrong type, reported at the default
            return False
        if allowed is not None and not isinstance(value, _Typed) and value not in allowed:
            choices = ", ".join(map(repr, allowed))
            sides = f" (the structure has {self.sides} sides)" if key == "side" else ""
            self.fail(
                path, f"parameter '{key}' of {owner} must be one of {choices}{sides}, got {value!r}"
            )
            return False
        return True

    def task(
        self, node: TaskNode, path: Path, scope: Scope, parent_id: str, name: str
    ) -> PlanNode | None:
        spec = self.skill_spec(node.skill, (*path, "skill"))
        if spec is None:
            for key, raw in node.params.items():  # still report undefined variables
                self.resolve(raw, (*path, "params", key), scope)
            return None
        params = self.bind(
            node.params, spec.params, self.allowed(spec.allowed), spec.skill, (*path, "params"),
            scope,
        )
        ok = params is not None
        skill_settings = self.mission.skills.get(spec.skill)
        mode = node.mode or (skill_settings.mode if skill_settings else None)
        if node.policy is not None:
            self.check_policy(node.policy, (*path, "policy"))
        takeover = node.takeover
        if takeover is None and skill_settings is not None:
            takeover = skill_settings.takeover
        if mode != "operator" and not spec.autonomous:
            where = (*path, "mode") if node.mode else (*path, "skill")
            self.fail(
                where,
                f"{spec.skill} cannot run autonomously: fix its mode to operator "
                "(in `skills:` or on the task)",
            )
            ok = False
        if params is None or not ok:
            return None
        node_id = f"{parent_id}/{name}"
        names = skill_settings.context if skill_settings else []
        return PlanNode(
            node_id,
            name,
            "task",
            path,
            skill=spec.skill,
            params=MappingProxyType({key: _param(value) for key, value in params.items()}),
            mode=mode,
            context=MappingProxyType(
                {key: _param(params[key]) for key in sorted(set(names)) if key in params}
            ),
            attempts=node.attempts or self.mission.attempts,
            policy=node.policy,
            operator_prior=node.operator_prior,
            takeover=takeover,
        )

    def subtree(
        self,
        node: SubtreeNode,
        path: Path,
        scope: Scope,
        parent_id: str,
        stack: tuple[str, ...],
        suffix: str,
        rename: str | None,
    ) -> PlanNode | None:
        definition = self.mission.subtrees.get(node.subtree)
        if definition is None and node.subtree in self.broken:
            return None  # its errors are reported already
        if definition is None:
            hint = did_you_mean(node.subtree, self.mission.subtrees)
            self.fail((*path, "subtree"), f"unknown subtree '{node.subtree}'{hint}")
            return None
        if node.subtree in stack or (
            self.definition_only and stack[0] in _used_by(self.mission, node.subtree)
        ):
            self.fail((*path, "subtree"), f"subtree '{node.subtree}' uses itself")
            return None
        inner = self.bind(
            node.args,
            param_types(definition),
            {},
            f"subtree '{node.subtree}'",
            (*path, "args"),
            scope,
            param_defaults(definition),
        )
        if inner is None:
            return None
        inner = declared_scope(param_types(definition), inner)
        for key, raw in node.args.items():  # where the loop variables passed in come from
            if isinstance(raw, str) and raw.startswith("$") and "@" + raw[1:] in scope:
                inner["@" + key] = scope["@" + raw[1:]]
        if self.definition_only:  # its own check covers its inside; a stand-in
            name = (rename or node.name or node.subtree) + suffix
            return PlanNode(f"{parent_id}/{name}", name, "sequence", path)
        return self.expand(
            definition.tree,
            ("subtrees", node.subtree, "tree"),
            inner,
            parent_id,
            (*stack, node.subtree),
            suffix,
            rename or node.name,
        )


def _settings(node: Node, kind: NodeKind) -> dict[str, object]:
    """The settings of `node` its kind's plan node carries (a retry's attempts ...)."""
    return {setting: getattr(node, setting) for setting in kind.settings}

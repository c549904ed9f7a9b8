"""From a mission file to a validated `Mission`: YAML with positions, then
the pydantic schema, every error mapped back to its line and column."""

from __future__ import annotations

import re
import types
from collections.abc import Iterable
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel, TypeAdapter, ValidationError
from pydantic_core import ErrorDetails

from trees.errors import MissionError, SourceError, did_you_mean
from trees.kinds import KINDS
from trees.schema import (
    NODE_KINDS,
    TAG_PREFIX,
    Mission,
    Node,
    SkillSettings,
    SubtreeDef,
    SubtreeNode,
)
from trees.source import Located, Path, read_yaml
from world.settings import LayoutSettings, WorldSettings


def _step(annotation: object, element: str | int) -> object:
    """The annotation of `element` inside a value of type `annotation`."""
    annotation = _bare(annotation)
    origin = get_origin(annotation)
    if isinstance(element, str) and element.startswith(TAG_PREFIX):
        kind = element.removeprefix(TAG_PREFIX)
        for option in get_args(annotation):
            model = _model(option)
            if model is not None and kind in model.model_fields:
                return model
        return None
    if origin is list:
        return get_args(annotation)[0]
    if origin is dict:
        return get_args(annotation)[1]
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        field = annotation.model_fields.get(element) if isinstance(element, str) else None
        return field.annotation if field else None
    return None


def _bare(annotation: object) -> object:
    """Strip Annotated[...] and `X | None` down to the type that matters."""
    while True:
        if get_origin(annotation) is Annotated:
            annotation = get_args(annotation)[0]
            continue
        if get_origin(annotation) in (Union, types.UnionType):
            options = [a for a in get_args(annotation) if a is not type(None)]
            if len(options) == 1:
                annotation = options[0]
                continue
        return annotation


def _model(annotation: object) -> type[BaseModel] | None:
    """The pydantic model `annotation` stands for, if it is one."""
    model = _bare(annotation)
    return model if isinstance(model, type) and issubclass(model, BaseModel) else None


def _keys_of(loc: Path) -> list[str]:
    annotation: object = Mission
    for element in loc:
        annotation = _step(annotation, element)
    model = _model(annotation)
    return list(model.model_fields) if model is not None else []


def _data_path(loc: Path) -> Path:
    return tuple(e for e in loc if not (isinstance(e, str) and e.startswith(TAG_PREFIX)))


def dotted(path: Path) -> str:
    """`tree.children[0].skill` for a data path."""
    text = ""
    for element in path:
        text += f"[{element}]" if isinstance(element, int) else f".{element}"
    return text.lstrip(".") or "(top level)"


def _exists(data: object, path: Path) -> int:
    """How many leading elements of `path` lead to real data."""
    for depth, element in enumerate(path):
        if isinstance(data, dict) and isinstance(element, str) and element in data:
            data = data[element]
            continue
        if isinstance(data, list) and isinstance(element, int) and 0 <= element < len(data):
            data = data[element]
            continue
        return depth
    return len(path)


def _where(path: Path) -> str:
    return f"{dotted(path)}: " if path else ""


def _located_errors(located: Located, exc: ValidationError) -> list[SourceError]:
    errors = []
    alternatives: dict[Path, list[str]] = {}  # a value that matched no member of a union
    for error in exc.errors(include_url=False):
        loc = tuple(error["loc"])
        path = _data_path(loc)
        kind = error["type"]
        if kind == "extra_forbidden":
            key = path[-1]
            valid = _keys_of(loc[:-1])
            hint = did_you_mean(str(key), valid)
            listed = f"; valid keys: {', '.join(valid)}" if valid else ""
            message = f"{_where(path[:-1])}unknown key '{key}'{hint}{listed}"
            errors.append(located.error(path, message, at_key=True))
        elif kind == "missing":
            errors.append(located.error(path[:-1], f"{_where(path[:-1])}missing key '{path[-1]}'"))
        elif kind == "node_kind":
            errors.append(located.error(path, f"{_where(path)}{_node_kind_message(error)}"))
        elif _exists(located.data, path) < len(path):
            real = path[: _exists(located.data, path)]
            alternatives.setdefault(real, []).append(str(path[len(real)]))
        else:
            message = f"{_where(path)}{error['msg']}{_yaml11_hint(error)}"
            errors.append(located.error(path, message))
    for path, kinds in alternatives.items():
        message = f"{_where(path)}expected a value of type {' or '.join(kinds)}"
        errors.append(located.error(path, message))
    return errors


_EXPONENT = re.compile(r"([-+]?)(\d*)(\.?)(\d*)([eE])([-+]?)(\d+)")


def _yaml11_hint(error: ErrorDetails) -> str:
    """YAML 1.1 (PyYAML) reads a number with an exponent as text unless it
    has a dot and the exponent a sign (`1.0e+3`; `1e3`, `1e+3`, `1.0e3` are
    text): say so, and what to write, when a number was wanted and such
    text was given."""
    value = error.get("input")
    if not (isinstance(value, str) and error["type"].startswith(("float", "int"))):
        return ""
    match = _EXPONENT.fullmatch(value.strip())
    if match is None or not (match[2] or match[4]):
        return ""
    sign, whole, dot, fraction, e, exponent_sign, exponent = match.groups()
    missing = [
        *(["the number with a dot"] if not dot else []),
        *(["the exponent with a sign"] if not exponent_sign else []),
    ]
    if not missing:  # a float as YAML 1.1 has it, quoted: the quotes made it text
        return ""
    if error["type"].startswith("int"):
        number = float(value)
        if not (number.is_integer() and abs(number) < 1e15):
            return ""
        return f" (YAML 1.1 reads {value} as text: write {int(number)})"
    written = f"{sign}{whole or 0}.{fraction or 0}{e}{exponent_sign or '+'}{exponent}"
    return f" (YAML 1.1 reads {value} as text: write {written}, {' and '.join(missing)})"


def _node_kind_message(error: ErrorDetails) -> str:
    value = error.get("input")
    if not isinstance(value, dict):
        return "a tree node must be a mapping, e.g. `task: name`"
    present = [k for k in NODE_KINDS if k in value]
    if len(present) > 1:
        return f"a tree node has one kind, this one has {', '.join(present)}"
    hints = "".join(did_you_mean(k, NODE_KINDS) for k in value)
    return f"a tree node needs exactly one of the keys {', '.join(NODE_KINDS)}{hints}"


class SchemaErrors(MissionError):
    """The file does not fit the schema. `salvaged` is a Mission built from
    the parts that do (a tree node that does not is a stand-in: BROKEN_NODE),
    and `broken` names the subtrees that do not, so that the later checks can
    still report their own errors in the same go."""

    def __init__(
        self,
        errors: Iterable[SourceError],
        located: Located,
        salvaged: Mission | None,
        broken: frozenset[str],
    ):
        super().__init__(errors)
        self.located = located
        self.salvaged = salvaged
        self.broken = broken


# The use of a subtree by this name stands in for a node of the tree that
# does not fit the schema (no subtree can have it: it is no Name), so the rest
# of the tree is still checked and the stand-in, like a broken subtree's use,
# adds no error of its own.
BROKEN_NODE = "<a node that does not fit the schema>"


def _salvage_node(raw: object) -> Any:
    """`raw` as a tree node, its parts that do not fit the schema replaced
    by the stand-in (a composite keeps the children that fit)."""
    try:
        return TypeAdapter(Node).validate_python(raw)
    except ValidationError:
        pass
    kinds = [k for k in NODE_KINDS if isinstance(raw, dict) and k in raw]
    if len(kinds) == 1 and isinstance(raw, dict):
        body = dict(raw)
        if isinstance(body.get("children"), list):
            body["children"] = [_salvage_node(child) for child in body["children"]]
        if "child" in body:
            body["child"] = _salvage_node(body["child"])
        model = KINDS[kinds[0]].model
        try:  # the salvaged children are models already: kept as they are
            return model.model_validate(body)
        except ValidationError as error:
            # Its own fields that do not fit are left out (a default stands
            # in for each), so that its children are checked; where one
            # without a default does not fit (its name, a retry's attempts),
            # the node is the stand-in.
            bad = {e["loc"][0] for e in error.errors() if e["loc"]} - {"children", "child"}
            try:
                return model.model_validate({k: v for k, v in body.items() if k not in bad})
            except ValidationError:
                pass
    return SubtreeNode.model_construct(subtree=BROKEN_NODE, name=None, args={})


def _salvage(data: dict[str, object]) -> tuple[Mission | None, frozenset[str]]:
    values: dict[str, Any] = {}  # each field's validated value, of that field's type
    broken: set[str] = set()
    for name, field in Mission.model_fields.items():
        if name not in data:
            if field.is_required():
                return None, frozenset()
            continue
        raw = data[name]
        # The field's type is known at run time only, hence Any to mypy.
        field_type: Any = Annotated[field.annotation, field]
        try:
            values[name] = TypeAdapter(field_type).validate_python(raw)
        except ValidationError:
            if name in ("subtrees", "skills") and isinstance(raw, dict):
                # Keep the entries that fit; a broken subtree is remembered so
                # that its uses are not reported as unknown.
                entry: type[SubtreeDef | SkillSettings] = (
                    SubtreeDef if name == "subtrees" else SkillSettings
                )
                entries: dict[str, SubtreeDef | SkillSettings] = {}
                values[name] = entries
                for key, body in raw.items():
                    try:
                        entries[key] = entry.model_validate(body)
                    except ValidationError:
                        if name == "subtrees":
                            broken.add(str(key))
            elif name == "tree":
                values[name] = _salvage_node(raw)
                broken.add(BROKEN_NODE)
            elif name == "world" and isinstance(raw, dict):
                # The later checks count the structure's sides: keep the
                # layout's when it fits (else the square's would stand in,
                # and a hexagon's `count: 6` be reported as well).
                try:
                    layout = LayoutSettings.model_validate(raw.get("layout", {}))
                except ValidationError:
                    continue
                values[name] = WorldSettings.model_construct(layout=layout)
            elif not field.is_required():
                continue  # a default stands in; its own error is reported
            else:
                return None, frozenset()  # without agents, nothing else can be checked
    return Mission.model_construct(**values), frozenset(broken)


def parse_mission(located: Located) -> Mission:
    """Validate Located data against the schema, or raise every error."""
    if not isinstance(located.data, dict):
        raise MissionError([located.error((), "a mission file must be a mapping of keys")])
    try:
        return Mission.model_validate(located.data)
    except ValidationError as exc:
        salvaged, broken = _salvage(located.data)
        raise SchemaErrors(_located_errors(located, exc), located, salvaged, broken) from None


def load_mission_source(path: str, text: str | bytes | None = None) -> tuple[Mission, Located]:
    """Read and validate a mission file; the Located data is kept so that
    later checks can point at lines too."""
    located = read_yaml(path, text)
    return parse_mission(located), located


__all__ = ["MissionError", "SchemaErrors", "dotted", "load_mission_source", "parse_mission"]

"""From a mission file to a validated `Mission`: YAML with positions, then
the pydantic schema, every error mapped back to its line and column."""

from __future__ import annotations

import re
import types
from collections.abc import Iterable
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel, TypeAdapter, ValidationError
from pydantic_core import ErrorDetails

from trees.errors import MissionError, SourceError, did_you_mean, unknown_key
from trees.kinds import KINDS
from trees.schema import (
    NODE_KINDS,
    TAG_PREFIX,
    Mission,
    Node,
    ParamDef,
    SkillSettings,
    SubtreeDef,
    SubtreeNode,
)
from trees.schema_base import PATTERN_WORDS
from trees.source import Located, Path, read_yaml
from world import AGENTS
from world.settings import LayoutSettings, WorldSettings


def _step(annotation: object, element: str | int) -> object:
    """The annotation of `element` inside a value of type `annotation`."""
    annotation = _bare(annotation)
    origin = get_origin(annotation)
    if isinstance(element, str) and element.startswith(TAG_PREFIX):
        kind = element.removeprefix(TAG_PREFIX)  # a node kind, or a member's class
        for option in get_args(annotation):
            model = _model(option)
            if model is not None and (kind in model.model_fields or kind == model.__name__):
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


def _annotation(loc: Path) -> object:
    """The annotation of the value at an error's location."""
    annotation: object = Mission
    for element in loc:
        annotation = _step(annotation, element)
    return annotation


def _keys_of(loc: Path) -> list[str]:
    model = _model(_annotation(loc))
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
    """Every pydantic error as a located message in the mission's words: the
    one place where the schema's errors are translated. The errors of a
    union's members (pydantic names each: `literal['all','one']`,
    `ParamDef`) are gathered by the value that matched none of them."""
    errors = []
    unions: dict[Path, list[ErrorDetails]] = {}
    for error in exc.errors(include_url=False):
        path = _data_path(tuple(error["loc"]))
        member = _member_of_union(located.data, path, error)
        if member is None:
            errors.append(_located_error(located, error))
        else:
            unions.setdefault(path[:member], []).append(error)
    for path, members in unions.items():
        errors.extend(_union_errors(located, path, members))
    return errors


def _member_of_union(data: object, path: Path, error: ErrorDetails) -> int | None:
    """Where in `path` pydantic named a union's member, if it did: the first
    element with no data, unless it is the key the error is about (a
    missing key, a key of a mapping)."""
    depth = _exists(data, path)
    if depth == len(path) or path[-1] == "[key]":
        return None
    if depth == len(path) - 1 and error["type"] in ("missing", "extra_forbidden"):
        return None
    return depth


def _located_error(located: Located, error: ErrorDetails) -> SourceError:
    loc = tuple(error["loc"])
    path = _data_path(loc)
    kind = error["type"]
    if kind == "extra_forbidden":
        key = path[-1]
        message = unknown_key(_where(path[:-1]), str(key), _keys_of(loc[:-1]))
        return located.error(path, message, at_key=True)
    if kind == "missing":
        model = _model(_annotation(loc[:-1]))
        words = _MISSING_WORDS.get((model, path[-1])) if model else None
        said = words or f"missing key '{path[-1]}'"
        return located.error(path[:-1], f"{_where(path[:-1])}{said}")
    if kind == "node_kind":
        return located.error(path, f"{_where(path)}{_node_kind_message(error)}")
    if path and path[-1] == "[key]":  # a key of a mapping, not its value
        key_path = path[:-1]
        said = _in_words(error) or error["msg"]
        message = f"{_where(key_path[:-1])}{said}"
        return located.error(key_path, message, at_key=True)
    said = _in_words(error) or f"{error['msg']}{_yaml11_hint(error)}"
    return located.error(path, f"{_where(path)}{said}")


def _in_words(error: ErrorDetails) -> str | None:
    """What to write, for errors whose pydantic message names internals (a
    model's class, a regular expression); None where its message serves."""
    value = error.get("input")
    ctx = error.get("ctx") or {}
    if error["type"] == "value_error" and ctx.get("error") is not None:
        return str(ctx["error"])  # a validator's own words, without pydantic's "Value error, "
    if error["type"] == "string_pattern_mismatch" and ctx.get("pattern") in PATTERN_WORDS:
        return f"{PATTERN_WORDS[ctx['pattern']]}, got {value!r}"
    if error["type"] == "model_type":
        loc = tuple(error["loc"])
        keys = ", ".join(_keys_of(loc))
        name = next((str(e) for e in reversed(loc) if isinstance(e, str)), "")
        example = (
            f" (write `{name}: {{name: {value}}}`)"
            if isinstance(value, str) and "name" in _keys_of(loc)
            else ""
        )
        return f"must be a mapping of its settings ({keys}), got {value!r}{example}"
    return None


def _union_errors(
    located: Located, path: Path, members: list[ErrorDetails]
) -> list[SourceError]:
    """The errors of a value that matched no member of a union. The value's
    shape picks the members meant: a mapping, those that are mappings (their
    own errors, as if the union were not there); else the others, said as
    one list of what the value may be."""
    value = _value_at(located.data, path)
    depth = len(path)
    inside = [e for e in members if len(_data_path(tuple(e["loc"]))) > depth + 1]
    if isinstance(value, dict) and inside:
        return [_located_error(located, _without_member(e, depth)) for e in inside]
    scalar = [e for e in members if e not in inside and e["type"] != "model_type"]
    if len(scalar) == 1:
        return [_located_error(located, _without_member(scalar[0], depth))]
    ways = [_way(e, path, located.data) for e in scalar or members]
    listed = ", ".join(ways[:-1]) + f" or {ways[-1]}" if len(ways) > 1 else ways[0]
    return [located.error(path, f"{_where(path)}must be {listed}, got {value!r}")]


def _without_member(error: ErrorDetails, depth: int) -> ErrorDetails:
    """`error` with the union member's name (the data path's element at
    `depth`) made a tag: left out of its data path, kept in its location to
    find the member's keys."""
    loc = list(error["loc"])
    seen = -1
    for i, element in enumerate(loc):
        if not (isinstance(element, str) and element.startswith(TAG_PREFIX)):
            seen += 1
            if seen == depth:
                loc[i] = TAG_PREFIX + str(element)
                break
    return {**error, "loc": tuple(loc)}


def _way(error: ErrorDetails, path: Path, data: object) -> str:
    """One member of a union, as a value that fits it: `all, one` for a
    literal, a whole number (of a parallel's children) for an int."""
    ctx = error.get("ctx") or {}
    if error["type"] == "literal_error":
        return ", ".join(re.findall(r"'([^']*)'", str(ctx.get("expected", ""))))
    tag = str(error["loc"][-1]) if error["loc"] else ""
    if "int" in tag or error["type"].startswith(("int", "greater")):
        words = _WHOLE_NUMBER_WORDS.get(str(path[-1])) if path else None
        return words(_value_at(data, path[:-1])) if words else "a whole number"
    if error["type"] == "model_type":
        return f"a mapping ({', '.join(_keys_of(tuple(error['loc'])))})"
    return tag


def _value_at(data: object, path: Path) -> object:
    for element in path:
        data = data[element] if isinstance(data, dict | list) else None  # type: ignore[index]
    return data


def _children_words(node: object) -> str:
    children = node.get("children") if isinstance(node, dict) else None
    count = len(children) if isinstance(children, list) else 0
    return f"a whole number of children from 1 to {count}" if count else "a whole number >= 1"


# The whole numbers of a union said by what they count, by the field's name.
_WHOLE_NUMBER_WORDS = {"success": _children_words}
# Missing keys that need more than their name, by (model, key).
_MISSING_WORDS: dict[tuple[type[BaseModel], object], str] = {
    (ParamDef, "default"): "a parameter's long form needs a `default` (`{type: int, default: "
    "0}`); without one, write its type alone (`side: int`)",
}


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
            if field.is_required():  # its own error is reported: `missing key`
                values[name] = _stand_in(name, None)
            if name == "tree":
                broken.add(BROKEN_NODE)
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
                entries: dict[str, SubtreeDef | SkillSettings] = {}
                values[name] = entries
                for key, body in raw.items():
                    try:  # the key too: a skill is agent.action, a subtree's name a Name
                        entries[key] = TypeAdapter(field_type).validate_python({key: body})[key]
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
                values[name] = _stand_in(name, raw)
    return Mission.model_construct(**values), frozenset(broken)


def _stand_in(name: str, raw: object) -> Any:
    """A required field of the mission that is missing or does not fit (its
    own error is reported): a stand-in adding no error of its own, so that
    the rest of the mission is still checked in the same go. For `agents`,
    every agent of the world: no task is then said to use an agent outside
    the mission (that check waits for the list to fit), and nothing else
    reads the list; for the tree, the broken node's stand-in."""
    if name == "agents":
        return list(AGENTS)
    if name == "tree":
        return _salvage_node(raw)
    return name  # the mission's name: no check reads it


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

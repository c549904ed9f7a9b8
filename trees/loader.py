"""From a mission file to a validated `Mission`: YAML with positions, then
the pydantic schema, every error mapped back to its line and column."""

from __future__ import annotations

import types
from typing import Annotated, Union, get_args, get_origin

from pydantic import BaseModel, ValidationError

from trees.errors import MissionError, SourceError, did_you_mean
from trees.schema import NODE_KINDS, TAG_PREFIX, Mission
from trees.source import Located, Path, read_yaml


def _step(annotation: object, element: str | int) -> object:
    """The annotation of `element` inside a value of type `annotation`."""
    annotation = _bare(annotation)
    origin = get_origin(annotation)
    if isinstance(element, str) and element.startswith(TAG_PREFIX):
        kind = element.removeprefix(TAG_PREFIX)
        for option in get_args(annotation):
            model = _bare(option)
            if isinstance(model, type) and kind in model.model_fields:
                return model
        return None
    if origin is list:
        return get_args(annotation)[0]
    if origin is dict:
        return get_args(annotation)[1]
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        field = annotation.model_fields.get(element)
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


def _keys_of(loc: tuple) -> list[str]:
    annotation: object = Mission
    for element in loc:
        annotation = _step(annotation, element)
    model = _bare(annotation)
    if isinstance(model, type) and issubclass(model, BaseModel):
        return list(model.model_fields)
    return []


def _data_path(loc: tuple) -> Path:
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
        in_dict = isinstance(data, dict) and isinstance(element, str) and element in data
        in_list = isinstance(data, list) and isinstance(element, int) and 0 <= element < len(data)
        if not (in_dict or in_list):
            return depth
        data = data[element]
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
            hint = did_you_mean(key, _keys_of(loc[:-1]))
            message = f"{_where(path[:-1])}unknown key '{key}'{hint}"
            errors.append(located.error(path, message, at_key=True))
        elif kind == "missing":
            errors.append(located.error(path[:-1], f"{_where(path[:-1])}missing key '{path[-1]}'"))
        elif kind == "node_kind":
            errors.append(located.error(path, f"{_where(path)}{_node_kind_message(error)}"))
        elif _exists(located.data, path) < len(path):
            real = path[: _exists(located.data, path)]
            alternatives.setdefault(real, []).append(str(path[len(real)]))
        else:
            errors.append(located.error(path, f"{_where(path)}{error['msg']}"))
    for path, kinds in alternatives.items():
        message = f"{_where(path)}expected a value of type {' or '.join(kinds)}"
        errors.append(located.error(path, message))
    return errors


def _node_kind_message(error: dict) -> str:
    value = error.get("input")
    if not isinstance(value, dict):
        return "a tree node must be a mapping, e.g. `task: name`"
    present = [k for k in NODE_KINDS if k in value]
    if len(present) > 1:
        return f"a tree node has one kind, this one has {', '.join(present)}"
    hints = "".join(did_you_mean(k, NODE_KINDS) for k in value)
    return f"a tree node needs exactly one of the keys {', '.join(NODE_KINDS)}{hints}"


def parse_mission(located: Located) -> Mission:
    """Validate Located data against the schema, or raise every error."""
    if not isinstance(located.data, dict):
        raise MissionError([located.error((), "a mission file must be a mapping of keys")])
    try:
        return Mission.model_validate(located.data)
    except ValidationError as exc:
        raise MissionError(_located_errors(located, exc)) from None


def load_mission_source(path: str, text: str | bytes | None = None) -> tuple[Mission, Located]:
    """Read and validate a mission file; the Located data is kept so that
    later checks can point at lines too."""
    located = read_yaml(path, text)
    return parse_mission(located), located


__all__ = ["MissionError", "dotted", "load_mission_source", "parse_mission"]

"""Reading YAML with the position of every node.

PyYAML's C safe loader composes the document into nodes that remember where
they stand; we build plain data from those nodes ourselves, so every value
keeps its line and column, duplicate keys are caught, and nothing outside
plain YAML data (Python tags, aliases, merge keys) is ever constructed or
expanded. Refusals are fast: a size limit before parsing, a node budget
and a nesting limit while walking. An explicit tag (`!!float abc`) is
converted as YAML says, and a value it cannot convert is a located error.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import yaml

from arbitration.files import open_regular
from trees.errors import MissionError, SourceError

MAX_BYTES = 1 << 20  # a file larger than 1 MiB is refused unread
MAX_NODES = 100_000
MAX_DEPTH = 64  # nesting of mappings and sequences; a mission needs a dozen

Path = tuple[str | int, ...]

_PLAIN_TAGS = {
    "tag:yaml.org,2002:str",
    "tag:yaml.org,2002:int",
    "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool",
    "tag:yaml.org,2002:null",
}
_NULL_TAG = "tag:yaml.org,2002:null"
_NULLS = {"", "~", "null", "Null", "NULL"}
_MAP_TAG = "tag:yaml.org,2002:map"
_SEQ_TAG = "tag:yaml.org,2002:seq"


@dataclass
class Located:
    """Plain data from a YAML file and where each part of it stands.

    `positions[path]` is the (line, column) of the value at `path`;
    `key_positions[path]` that of the mapping key naming it."""

    path: str
    data: object
    positions: dict[Path, tuple[int, int]] = field(default_factory=dict)
    key_positions: dict[Path, tuple[int, int]] = field(default_factory=dict)

    def error(self, path: Path, message: str, at_key: bool = False) -> SourceError:
        """A located error for the value at `path` (or its key), falling back
        to the nearest enclosing node that has a position."""
        where = path
        while where:
            table = self.key_positions if at_key else self.positions
            if where in table:
                line, column = table[where]
                return SourceError(self.path, line, column, message)
            where, at_key = where[:-1], False
        line, column = self.positions.get((), (1, 1))
        return SourceError(self.path, line, column, message)


def _mark(node: yaml.Node) -> tuple[int, int]:
    return node.start_mark.line + 1, node.start_mark.column + 1


class _Builder:
    def __init__(self, loader: yaml.CSafeLoader, located: Located, what: str):
        self.loader = loader
        self.located = located
        self.what = what
        self.errors: list[SourceError] = []
        self.seen: set[int] = set()

    def fail(self, node: yaml.Node, message: str) -> None:
        line, column = _mark(node)
        self.errors.append(SourceError(self.located.path, line, column, message))

    def build(self, node: yaml.Node, path: Path) -> object:
        if len(self.seen) >= MAX_NODES:
            raise _TooLarge(node, f"more than {MAX_NODES} YAML nodes: refused")
        if len(path) > MAX_DEPTH:
            raise _TooLarge(node, f"nested more than {MAX_DEPTH} levels deep: refused")
        if id(node) in self.seen:
            # The composer shares one node for an anchor and its aliases.
            message = f"anchors and aliases (&name, *name) are not allowed in {self.what} files"
            self.fail(node, message)
            return None
        self.seen.add(id(node))
        self.located.positions[path] = _mark(node)
        if isinstance(node, yaml.MappingNode):
            return self._mapping(node, path)
        if isinstance(node, yaml.SequenceNode):
            if node.tag != _SEQ_TAG:
                self.fail(node, f"tag {node.tag} is not allowed: only plain YAML data")
                return None
            return [self.build(item, (*path, i)) for i, item in enumerate(node.value)]
        if node.tag not in _PLAIN_TAGS:
            self.fail(node, f"tag {node.tag} is not allowed: only plain YAML data")
            return None
        if node.tag == _NULL_TAG and node.value not in _NULLS:  # `!!null x` drops the x
            self.fail(node, f"cannot read {node.value!r} as null (tag !!null)")
            return None
        try:
            return self.loader.construct_object(node)
        except yaml.YAMLError as exc:
            self.fail(node, f"cannot read value: {exc}")
        except Exception:  # PyYAML's converters raise anything
            # An explicit tag the text does not fit: `!!float abc`, `!!bool ""`.
            kind = node.tag.rsplit(":", 1)[-1]
            self.fail(node, f"cannot read {node.value!r} as {kind} (tag !!{kind})")
        return None

    def _mapping(self, node: yaml.MappingNode, path: Path) -> dict | None:
        if node.tag != _MAP_TAG:
            self.fail(node, f"tag {node.tag} is not allowed: only plain YAML data")
            return None
        result: dict[str, object] = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                self.fail(key_node, f"merge keys (<<) are not allowed in {self.what} files")
                continue
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag != "tag:yaml.org,2002:str":
                self.fail(key_node, "mapping keys must be plain strings")
                continue
            key = key_node.value
            if key in result:
                line, column = self.located.key_positions[(*path, key)]
                self.fail(
                    key_node, f"duplicate key '{key}' (first at line {line}, column {column})"
                )
                continue
            self.located.key_positions[(*path, key)] = _mark(key_node)
            result[key] = self.build(value_node, (*path, key))
        return result


class _TooLarge(Exception):
    def __init__(self, node: yaml.Node, message: str):
        self.node = node
        self.message = message


def _position(text: str, offset: int) -> tuple[int, int]:
    """The (line, column), 1-based, of character `offset` of `text`."""
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def _is_tab(text: str, index: int) -> bool:
    """Is the character PyYAML stopped at a tab? (It says only "found
    character that cannot start any token".)"""
    return 0 <= index < len(text) and text[index] == "\t"


def _syntax_problem(exc: yaml.MarkedYAMLError, text: str, what: str) -> str:
    """PyYAML's error as one whole sentence. Its `problem` alone is half of
    one where the `context` holds the first half ("expected a single
    document in the stream" / "but found another document"), so the context
    goes with it, and the two halves PyYAML says worst are said in our words."""
    problem, context, mark = exc.problem or str(exc), exc.context, exc.problem_mark
    if mark is not None and _is_tab(text, mark.index):
        return "a tab character: YAML indents with spaces only (replace the tab with spaces)"
    if mark is not None and problem == "but found another document":
        rest = text[mark.index :].removeprefix("---")
        empty = all(_EMPTY_LINE.fullmatch(line) for line in rest.splitlines())
        remove = " (an empty one: remove the `---`)" if empty else ""
        article = "an" if what[:1] in "aeiou" else "a"
        return f"{article} {what} file holds one YAML document; another starts here{remove}"
    if mark is not None and problem == "second occurrence" and exc.context_mark is not None:
        anchor = _ANCHOR.match(text, mark.index)
        name = anchor[0] if anchor else "an anchor"
        first = exc.context_mark
        return (
            f"anchor {name} is defined twice (first at line {first.line + 1}, column "
            f"{first.column + 1}); anchors and aliases (&name, *name) are not allowed in "
            f"{what} files"
        )
    if context and exc.context_mark is not None:
        where = exc.context_mark
        return f"{problem} ({context} at line {where.line + 1}, column {where.column + 1})"
    return f"{context}: {problem}" if context else problem


_EMPTY_LINE = re.compile(r"\s*(#.*)?|\.\.\.\s*(#.*)?")  # blank, a comment, the end marker
_ANCHOR = re.compile(r"&[^\s,\[\]{}]+")


def read_yaml(path: str, text: bytes | str | None = None, what: str = "mission") -> Located:
    """Read one YAML document as Located data; raise MissionError with every
    problem found. `text` overrides reading `path` (which then only names
    the source in messages); `what` the file holds names it in messages."""
    if text is None:
        try:
            with open_regular(path, "rb") as handle:
                raw = handle.read(MAX_BYTES + 1)
        except OSError as exc:
            raise MissionError([SourceError(path, 1, 1, f"cannot read: {exc.strerror}")]) from None
    else:
        raw = text.encode() if isinstance(text, str) else text
    if len(raw) > MAX_BYTES:
        raise MissionError([SourceError(path, 1, 1, f"file is larger than {MAX_BYTES} bytes")])
    decoded = decode_utf8(path, raw)
    located = Located(path, None)
    loader = yaml.CSafeLoader(decoded)
    try:
        root = loader.get_single_node()
        if root is None:
            raise MissionError([SourceError(path, 1, 1, f"the file is empty: no {what} in it")])
        builder = _Builder(loader, located, what)
        located.data = builder.build(root, ())
    except yaml.reader.ReaderError as exc:
        # A NUL or control character: PyYAML gives its offset, not a mark.
        line, column = _position(decoded, exc.position)
        char = exc.character
        code = char if isinstance(char, int) else ord(char[:1] or b"\0")
        message = f"invalid YAML: character #x{code:04x} is not allowed ({exc.reason})"
        raise MissionError([SourceError(path, line, column, message)]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, column = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problem = _syntax_problem(exc, decoded, what)
        raise MissionError([SourceError(path, line, column, f"invalid YAML: {problem}")]) from None
    except yaml.YAMLError as exc:
        raise MissionError([SourceError(path, 1, 1, f"invalid YAML: {exc}")]) from None
    except _TooLarge as exc:
        line, column = _mark(exc.node)
        raise MissionError([SourceError(path, line, column, exc.message)]) from None
    finally:
        loader.dispose()
    if builder.errors:
        raise MissionError(builder.errors)
    return located


def decode_utf8(path: str, raw: bytes, encoding: str = "utf-8") -> str:
    """`raw` as text (`encoding`: `utf-8`, or `utf-8-sig` to drop a byte
    order mark); a MissionError at the line and column of the first byte
    that is not UTF-8."""
    try:
        return raw.decode(encoding)
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        column = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise MissionError([SourceError(path, line, column, "not UTF-8 text")]) from None

"""A reader of R's saved data (`save()`'s `.rda`, XDR serialization format
version 2), enough for data frames of numbers and strings: what the shipped
practice data set (missions/data/laptrain/) was published as, so that its
CSV is derived from the original file with the standard library only.

R objects become `RObject`s (a type name, a value, the attributes); a
vector's value is a list (`None` for NA), a pairlist's a list of
(tag, value). Anything else (environments, closures, byte code, ALTREP of
format 3) is refused with a ValueError that says what was found.
"""

from __future__ import annotations

import bz2
import gzip
import lzma
import struct
from dataclasses import dataclass, field
from typing import Any

from arbitration.files import open_regular

# SEXP types of R's serialize.c that a data frame is made of
NIL, SYMBOL, PAIRLIST, CHAR, LOGICAL, INTEGER, REAL, STRING, LIST = 0, 1, 2, 9, 10, 13, 14, 16, 19
REF, NIL_VALUE = 255, 254
TYPE_NAMES = {
    SYMBOL: "symbol", PAIRLIST: "pairlist", LOGICAL: "logical", INTEGER: "integer",
    REAL: "double", STRING: "character", LIST: "list",
}  # fmt: skip
NA_INTEGER = -(2**31)
UTF8, LATIN1 = 1 << 3, 1 << 2  # a CHARSXP's encoding bits (of its levels)


@dataclass
class RObject:
    """One R value: `kind` (TYPE_NAMES' names), `value`, `attributes`."""

    kind: str
    value: Any
    attributes: dict[str, RObject] = field(default_factory=dict)


def read_rda(path: str) -> dict[str, RObject]:
    """The objects of an .rda file by name."""
    with open_regular(path, "rb") as f:
        raw = f.read()
    data = _decompress(raw)
    if not data.startswith(b"RDX2\nX\n"):
        raise ValueError(f"{path}: not an R data file of XDR format 2 (it starts {data[:5]!r})")
    reader = _Reader(data, 7)
    version = reader.word()
    reader.word(), reader.word()  # the writer's R version and the oldest that reads it
    if version != 2:
        raise ValueError(f"{path}: serialization format {version}; this reader reads 2")
    top = reader.item()
    if top is None or top.kind != "pairlist":
        raise ValueError(f"{path}: no named objects in the file")
    return {name: value for name, value in top.value}


def _decompress(raw: bytes) -> bytes:
    if raw.startswith(b"BZh"):
        return bz2.decompress(raw)
    if raw.startswith(b"\x1f\x8b"):
        return gzip.decompress(raw)
    if raw.startswith(b"\xfd7zXZ"):
        return lzma.decompress(raw)
    return raw


class _Reader:
    def __init__(self, data: bytes, at: int):
        self.data, self.at = data, at
        self.refs: list[RObject] = []

    def _take(self, n: int) -> bytes:
        if self.at + n > len(self.data):
            raise ValueError("the R data ends inside an object")
        chunk = self.data[self.at : self.at + n]
        self.at += n
        return chunk

    def word(self) -> int:
        value: int = struct.unpack(">i", self._take(4))[0]
        return value

    def _length(self) -> int:
        n = self.word()
        if n == -1:  # a long vector: two more words
            upper, lower = self.word(), self.word()
            n = (upper << 32) + (lower & 0xFFFFFFFF)
        return n

    def item(self) -> RObject | None:
        flags = self.word()
        kind, levels = flags & 0xFF, flags >> 12
        has_attributes, has_tag = bool(flags & (1 << 9)), bool(flags & (1 << 10))
        if kind == NIL_VALUE:
            return None
        if kind == REF:
            index = flags >> 8 or self.word()
            return self.refs[index - 1]
        if kind == SYMBOL:
            name = self.item()
            symbol = RObject("symbol", name.value if name is not None else None)
            self.refs.append(symbol)
            return symbol
        if kind == PAIRLIST:
            return self._pairlist(has_attributes, has_tag)
        if kind == CHAR:
            n = self.word()
            if n == -1:
                return RObject("char", None)
            encoding = "latin-1" if levels & LATIN1 and not levels & UTF8 else "utf-8"
            return RObject("char", self._take(n).decode(encoding))
        if kind in (LOGICAL, INTEGER):
            n = self._length()
            ints = struct.unpack(f">{n}i", self._take(4 * n))
            value: list[Any] = [None if v == NA_INTEGER else v for v in ints]
        elif kind == REAL:
            n = self._length()
            value = list(struct.unpack(f">{n}d", self._take(8 * n)))
        elif kind in (STRING, LIST):
            value = [self.item() for _ in range(self._length())]
            if kind == STRING:
                value = [None if v is None else v.value for v in value]
        else:
            raise ValueError(f"an R object of type {kind}: not data this reader knows")
        obj = RObject(TYPE_NAMES[kind], value)
        if has_attributes:
            obj.attributes = _attributes(self.item())
        return obj

    def _pairlist(self, has_attributes: bool, has_tag: bool) -> RObject:
        """A pairlist read iteratively along its CDRs: [(tag, value), ...]."""
        cells: list[tuple[str | None, RObject | None]] = []
        while True:
            if has_attributes:
                self.item()  # a pairlist cell's own attributes: none in data
            tag = self.item() if has_tag else None
            cells.append((tag.value if tag is not None else None, self.item()))
            flags = self.word()
            if flags & 0xFF != PAIRLIST:
                self.at -= 4
                self.item()  # the list's end (R_NilValue)
                return RObject("pairlist", cells)
            has_attributes, has_tag = bool(flags & (1 << 9)), bool(flags & (1 << 10))


def _attributes(pairlist: RObject | None) -> dict[str, RObject]:
    if pairlist is None:
        return {}
    return {str(name): value for name, value in pairlist.value if value is not None}


def data_frame_columns(obj: RObject) -> dict[str, list[Any]]:
    """A data.frame's (or tibble's) columns by name, in order."""
    classes = obj.attributes.get("class")
    if obj.kind != "list" or classes is None or "data.frame" not in classes.value:
        raise ValueError(f"not a data frame: an R {obj.kind}")
    names = obj.attributes["names"].value
    return {name: column.value for name, column in zip(names, obj.value, strict=True)}

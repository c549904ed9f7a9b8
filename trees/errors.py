"""Located errors: every problem in a mission file is reported as
`path:line:col: message`, and all of a file's problems are reported at once
(BehaviorTree.CPP validates the whole document first; we go further)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from arbitration.checks import did_you_mean


@dataclass(frozen=True, order=True)
class SourceError:
    path: str
    line: int  # 1-based
    column: int  # 1-based
    message: str

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.column}: {self.message}"


class MissionError(Exception):
    """One or more located errors of a mission file, sorted by position."""

    def __init__(self, errors: Iterable[SourceError]):
        self.errors = sorted(set(errors))
        super().__init__("\n".join(str(e) for e in self.errors))


def unknown_key(where: str, key: str, valid: Sequence[str]) -> str:
    """An unknown key as every file read here says it (a mission's, an
    operator profile's): `where` names its mapping ('tree: ', or '' at the
    top), then a close valid key, then all of them."""
    listed = f"; valid keys: {', '.join(valid)}" if valid else ""
    return f"{where}unknown key '{key}'{did_you_mean(key, valid)}{listed}"


__all__ = ["MissionError", "SourceError", "did_you_mean", "unknown_key"]

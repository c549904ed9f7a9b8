"""Guards for the files a command writes: never a file it reads or keeps
(the store and its -wal/-shm side files, the mission, its calibration
data, an operator profile file), and never an existing file that is not of
the kind written there (`--log s.db` would otherwise turn a store into a
log). Every refusal is a BadInput naming both paths; nothing is written.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping

from executive.errors import BadInput

SIDE_FILES = ("", "-wal", "-shm", "-journal")  # what an SQLite file at PATH keeps beside it


def same_file(a: str, b: str) -> bool:
    """Do the two paths name one file (through links, `..` and all)?"""
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (yet): compare the names
        return os.path.realpath(a) == os.path.realpath(b)


def check_output(
    path: str,
    what: str,
    inputs: Mapping[str, str | None],
    *,
    is_own_kind: Callable[[str], bool] | None = None,
) -> None:
    """Refuse to write `what` at `path` if it is one of `inputs` (name ->
    path; a store's side files count too), or if it exists, is not empty
    and `is_own_kind(path)` says it holds something else."""
    for name, used in inputs.items():
        if not used or used == ":memory:":
            continue
        sides = SIDE_FILES if name == "store" else ("",)
        for side in sides:
            if same_file(path, used + side):
                raise BadInput(
                    f"{path}: the {what} would overwrite the {name} file {used + side}: "
                    "choose another path"
                )
    if is_own_kind is None or not os.path.isfile(path) or os.path.getsize(path) == 0:
        return
    if not is_own_kind(path):
        raise BadInput(
            f"{path}: exists and is not a {what}: refusing to overwrite it (remove it first, "
            "or choose another path)"
        )


def first_line_has(keys: tuple[str, ...]) -> Callable[[str], bool]:
    """A kind test for JSON lines: the first line is an object with `keys`
    (a calibration file's trial, say, not a run log's header)."""

    def test(path: str) -> bool:
        try:
            with open(path, "rb") as handle:
                line = handle.readline(1 << 20)
            obj = json.loads(line)
        except (OSError, ValueError):
            return False
        return isinstance(obj, dict) and all(k in obj for k in keys)

    return test


def starts_with(prefix: bytes) -> Callable[[str], bool]:
    """A kind test: the file's first bytes are `prefix`."""

    def test(path: str) -> bool:
        try:
            with open(path, "rb") as handle:
                return handle.read(len(prefix)) == prefix
        except OSError:
            return False

    return test

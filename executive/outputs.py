"""Guards for the files a command writes: never a file it reads or keeps
(the store and its -wal/-shm side files, the mission, its calibration
data, an operator profile file), and never an existing file that is not of
the kind written there (`--log s.db` would otherwise turn a store into a
log). Every refusal is a BadInput naming both paths; nothing is written.

The one rule for an output path, whatever the command: a file is written
only over a regular file (of its own kind) or nothing, never over a FIFO,
a device or a folder (`check_output`); a folder output only into nothing, an
empty folder or a folder of its own kind (`check_output_folder`). Inputs
are opened by `arbitration.files.open_regular`, by the same rule.
"""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Callable, Mapping

from arbitration.files import kind_of, not_regular, open_regular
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
    and `is_own_kind(path)` says it holds something else; and always if it
    names a folder or anything but a regular file (a FIFO would block the
    write, a device be written to, or replaced by a write-then-rename)."""
    if path.endswith(("/", os.sep)):
        raise BadInput(f"{path}: names a folder: the {what} is a file (give its name)")
    kind = not_regular(path)
    if kind:
        raise BadInput(f"{path}: {kind}: refusing to write the {what} there (choose another path)")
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


def check_output_folder(
    path: str,
    what: str,
    markers: tuple[str, ...],
    ignored: tuple[str, ...] = (),
    writes: tuple[str, ...] = (),
) -> None:
    """Refuse to write `what` into the folder `path` unless it is not there
    yet, is empty (but for `ignored` names), or is recognisably one of its
    own kind (it holds a file named one of `markers`): a folder of the
    user's would otherwise have its files of the same names replaced. In
    a folder of its own kind, each of the files it `writes` (and `markers`)
    must be a regular file or nothing, as `check_output` asks of a file."""
    if not os.path.lexists(path):
        return
    if not os.path.isdir(path):
        try:
            mode = os.stat(path).st_mode
        except OSError:  # a link to nothing
            mode = 0
        kind = "a file" if stat.S_ISREG(mode) else kind_of(mode)
        raise BadInput(f"{path}: {kind}, not a folder: refusing to write the {what} there")
    if any(os.path.isfile(os.path.join(path, m)) for m in markers):
        for name in dict.fromkeys(markers + writes):
            check_output(os.path.join(path, name), f"{what}'s {name}", {})
        return
    try:
        names = [n for n in os.listdir(path) if n not in ignored]
    except OSError as exc:
        raise BadInput(f"{path}: cannot read the folder: {exc.strerror}") from None
    if names:
        raise BadInput(
            f"{path}: a folder that is not a {what} (it has no {' or '.join(markers)}, and holds "
            f"{len(names)} other entr{'y' if len(names) == 1 else 'ies'}): refusing to write "
            "into it (choose a new or empty folder)"
        )


def first_line_has(keys: tuple[str, ...]) -> Callable[[str], bool]:
    """A kind test for JSON lines: the first line is an object with `keys`
    (a calibration file's trial, say, not a run log's header)."""

    def test(path: str) -> bool:
        try:
            with open_regular(path, "rb") as handle:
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
            with open_regular(path, "rb") as handle:
                return handle.read(len(prefix)) == prefix
        except OSError:
            return False

    return test


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def is_image(path: str) -> bool:
    """A kind test for plots: the file really is an image of a format a
    plot is written as, by its content, not its name: a PNG (its
    signature), a PDF (`%PDF-`) or an SVG (XML whose first element is
    `<svg`, as matplotlib writes it)."""
    try:
        with open_regular(path, "rb") as handle:
            head = handle.read(4096)
    except OSError:
        return False
    if head.startswith((PNG_SIGNATURE, b"%PDF-")):
        return True
    text = head.removeprefix(b"\xef\xbb\xbf").lstrip()
    while text.startswith((b"<?", b"<!")):  # the XML declaration, a DOCTYPE, a comment
        end = text.find(b">")
        if end < 0:
            return False
        text = text[end + 1 :].lstrip()
    return text.startswith(b"<svg") and text[4:5] in (b" ", b">", b"\n", b"\t", b"\r")


def make_parent(path: str) -> None:
    """Create the folders an output file's path names before it (`runs/`
    of `--log runs/square.jsonl`, as the README writes it), so that a
    command the docs show runs in an empty folder; OSError if one cannot
    be made (a file where a folder goes, no permission)."""
    parent = os.path.dirname(path)
    if parent and not os.path.isdir(parent):
        os.makedirs(parent, exist_ok=True)


def write_text(path: str, text: str, what: str) -> int:
    """Write `text` to `path` (a path `check_output` has passed), its
    folders made if need be; its size in bytes. Raises ValueError, naming
    `what`, if the file cannot be written."""
    try:
        make_parent(path)
        with open(path, "w", encoding="utf-8") as out:
            out.write(text)
    except OSError as exc:
        raise ValueError(f"{path}: cannot write the {what}: {exc.strerror}") from None
    return len(text.encode("utf-8"))

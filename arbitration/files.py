"""The one rule for the files a command touches by path: it reads and
writes regular files only. A FIFO would block the command for ever, a
device would be read from or replaced (a write-then-rename turns a device
node into a data file), and a bare integer is no path at all: Python's
open() takes it as a file descriptor (`0` reads standard input, `1` or
`True` closes standard output). Everything else in the project opens
inputs through `open_regular` and checks outputs with `not_regular`, so the
refusal reads the same everywhere.

It lives here, at the bottom of the imports (arbitration imports nothing of
the project's upper layers), so that the store, the mission reader and the
command line can all share it.
"""

from __future__ import annotations

import errno
import fcntl
import os
import stat
from typing import IO, Any


class NotRegularFile(OSError):
    """A path that names something other than a regular file. An OSError,
    so that every reader's `cannot read: {strerror}` says why."""


def kind_of(mode: int) -> str:
    """What a stat mode that is not a regular file's names, for messages."""
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _refusal(mode: int) -> NotRegularFile:
    return NotRegularFile(errno.EINVAL, f"{kind_of(mode)}, not a regular file: refused unopened")


def _check_path_type(path: object) -> str:
    if isinstance(path, (bool, int)) or not isinstance(path, (str, os.PathLike)):
        # open(0) would read standard input, open(True) close standard output
        raise NotRegularFile(errno.EINVAL, f"{path!r} is not a file path")
    return os.fspath(path)


def not_regular(path: str | os.PathLike[str]) -> str | None:
    """Why a command may not write at `path` (it exists and is a FIFO, a
    device, a folder...), or None if it is a regular file or nothing yet.
    A symbolic link counts as what it points to."""
    try:
        mode = os.stat(_check_path_type(path)).st_mode
    except NotRegularFile as exc:
        return exc.strerror
    except OSError:
        return None  # not there (or not reachable): writing it says so
    return None if stat.S_ISREG(mode) else f"{kind_of(mode)}, not a regular file"


def open_regular(path: str | os.PathLike[str], mode: str = "rb", **kwargs: Any) -> IO[Any]:
    """open(`path`, `mode`) for reading, of a regular file only: anything
    else raises NotRegularFile without being opened (a FIFO is looked at by
    its stat, and opened non-blocking in case it appears in between, then
    refused by fstat)."""
    if any(c in mode for c in "wax+"):
        raise ValueError(f"open_regular reads only, not mode {mode!r}")
    name = _check_path_type(path)
    before = os.stat(name).st_mode  # FileNotFoundError and the like, as open() raises
    if not stat.S_ISREG(before):
        raise _refusal(before)
    fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC)
    try:
        now = os.fstat(fd).st_mode
        if not stat.S_ISREG(now):
            raise _refusal(now)
        fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) & ~os.O_NONBLOCK)
        return os.fdopen(fd, mode, **kwargs)
    except BaseException:
        os.close(fd)
        raise


__all__ = ["NotRegularFile", "kind_of", "not_regular", "open_regular"]

"""Calibration data: trial records as JSON lines.

The format the model store imports and exports (`ModelStore.import_jsonl` /
`export_jsonl`), and the one `executive calibrate` writes: UTF-8 text, one
trial per line, each the JSON object of `TrialRecord.to_json` with sorted
keys; blank lines are skipped. Reading is all or nothing: every line is
checked, and if any is bad the ValueError lists each one as
`path:line: problem` (bad JSON, a duplicate key, a missing, unknown or wrong
key) and no record is returned. Writing a path replaces the file whole.
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Iterable
from contextlib import suppress
from pathlib import Path
from typing import IO, Any

from arbitration.files import not_regular, open_regular
from arbitration.records import TrialRecord

MAX_CHARS = 64 << 20  # characters; the square's calibration is 0.4 MB
MAX_ERRORS_SHOWN = 50


def read_trials(
    source: str | os.PathLike[str] | IO[str], run_id_prefix: str = ""
) -> list[TrialRecord]:
    """Every trial of a calibration file (a path or a text stream), in file
    order, with `run_id_prefix` put before every run id; a ValueError if the
    source cannot be read or any line is bad."""
    if not isinstance(run_id_prefix, str):
        raise ValueError(f"run_id_prefix must be a string, got {run_id_prefix!r}")
    name, lines = _read_lines(source)
    records: list[TrialRecord] = []
    errors: list[str] = []
    for lineno, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            obj = json.loads(line, object_pairs_hook=_no_duplicate_keys)
        except json.JSONDecodeError as e:
            errors.append(f"{name}:{lineno}: bad JSON: {e.msg} at column {e.colno}")
            continue
        except RecursionError:
            errors.append(f"{name}:{lineno}: bad JSON: nested too deeply")
            continue
        except ValueError as e:
            errors.append(f"{name}:{lineno}: {e}")
            continue
        try:
            records.append(TrialRecord.from_json(_prefixed(obj, run_id_prefix)))
        except ValueError as e:
            errors.append(f"{name}:{lineno}: {e}")
    if errors:
        count = len(errors)
        shown = errors[:MAX_ERRORS_SHOWN]
        if count > len(shown):
            shown.append(f"... and {count - len(shown)} more")
        raise ValueError(
            f"{count} bad line{'s' if count > 1 else ''} in {name}; nothing imported:\n"
            + "\n".join(shown)
        )
    return records


def write_trials(records: Iterable[TrialRecord], target: str | os.PathLike[str] | IO[str]) -> int:
    """Write records as calibration data, one per line, in the order given.
    A path is replaced whole (written aside, then renamed); a text stream is
    written to at its position. Returns the number of records written."""
    lines = [json.dumps(r.to_json(), sort_keys=True, allow_nan=False) + "\n" for r in records]
    if isinstance(target, (str, os.PathLike)):
        # Written next to the target and renamed over it: a crash leaves
        # the old file or the new one, never half of it.
        final = Path(target)
        kind = not_regular(final)
        if kind:  # the rename would replace a FIFO or a device node with the data
            raise ValueError(f"{final}: {kind}: refusing to replace it")
        partial = final.with_name(f".{final.name}.{os.getpid()}.partial")
        try:
            with open(partial, "w", encoding="utf-8", newline="\n") as f:
                f.writelines(lines)
            os.replace(partial, final)
        except OSError as e:
            with suppress(OSError):
                partial.unlink()
            raise ValueError(f"{final}: cannot write: {e.strerror}") from None
    else:
        target.writelines(lines)
    return len(lines)


def _prefixed(obj: object, prefix: str) -> object:
    # Only a usable run id gets the prefix, so a bad one is reported as written.
    if prefix and isinstance(obj, dict):
        run_id = obj.get("run_id")
        if isinstance(run_id, str) and run_id.strip():
            return {**obj, "run_id": prefix + run_id}
    return obj


def _read_lines(source: str | os.PathLike[str] | IO[str]) -> tuple[str, list[str]]:
    if isinstance(source, (str, os.PathLike)):
        name = os.fspath(source)
        try:
            with open_regular(source, "r", encoding="utf-8") as f:
                text = f.read(MAX_CHARS + 1)
        except OSError as e:
            raise ValueError(f"{name}: cannot read: {e.strerror}") from None
        except UnicodeDecodeError as e:
            raise ValueError(f"{name}: not UTF-8 text ({e.reason} at byte {e.start})") from None
        if len(text) > MAX_CHARS:
            raise ValueError(f"{name}: larger than {MAX_CHARS:,} characters: refused unread")
        return name, text.split("\n")
    stream_name = getattr(source, "name", None)
    name = stream_name if isinstance(stream_name, str) else "<stream>"
    if isinstance(source, io.TextIOBase) or hasattr(source, "read"):
        text = source.read()
        if not isinstance(text, str):
            raise ValueError(f"{name}: must be opened as text, not bytes")
        # Only newlines end a line (str.splitlines would also split a JSON
        # string at U+2028 and the like).
        return name, text.replace("\r\n", "\n").split("\n")
    raise ValueError(f"source must be a path or a text file, got {source!r}")


def _no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    obj: dict[str, Any] = {}
    for key, value in pairs:
        if key in obj:
            raise ValueError(f"duplicate key {key!r}")
        obj[key] = value
    return obj

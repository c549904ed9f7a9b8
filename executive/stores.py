"""Model stores on the command line: `--store` opened for reading (a file
that must exist, or a `postgresql://` URL), the `executive store migrate`
command that copies a store between backends, and an operator's history
by team (`inspect --store S --operator O --by-team`).

Every refusal is a BadInput naming the store (and, for a damaged one, the
first bad row: `path: damaged model store: trials row 5 is impossible
(...)`), exit 2, no traceback.
"""

from __future__ import annotations

import argparse
import os
from contextlib import suppress
from typing import TYPE_CHECKING

from arbitration.store_errors import StoreError
from executive import argtypes
from executive.errors import EXIT_OK, BadInput

if TYPE_CHECKING:
    from arbitration.store import ModelStore

STORE_HELP = "a model store: a file (SQLite) or a postgresql://USER@HOST/DB URL"


def is_url(location: str) -> bool:
    from arbitration.store_pg import is_url as url

    return url(location)


def check_existing(location: str) -> None:
    """BadInput unless `location` is a store to read: a file that exists
    (opening a missing path would make an empty store) or a database URL
    (a URL of another scheme is not taken for a missing path)."""
    from arbitration.store_pg import check_scheme

    try:
        check_scheme(location)
    except StoreError as exc:
        raise BadInput(str(exc)) from None
    if not is_url(location) and not os.path.exists(location):
        raise BadInput(f"{location}: no such model store")


def open_existing(location: str) -> ModelStore:
    """The store at `location`, to read (`check_existing`)."""
    from arbitration.store import ModelStore

    check_existing(location)
    try:
        return ModelStore(location)
    except StoreError as exc:
        raise BadInput(str(exc)) from None


def migrate(source: str, target: str) -> dict[str, int]:
    """Copy the store at `source` into `target` (a new file, or an empty
    store or database), counts checked; a target file this made is removed
    again if the copy fails."""
    from arbitration.store import ModelStore, copy_store

    if os.path.abspath(source) == os.path.abspath(target) and not is_url(source):
        raise BadInput(f"{target}: the same store as the source")
    if is_url(source) and source == target:
        raise BadInput(f"{target}: the same store as the source")
    made = not is_url(target) and not os.path.exists(target)
    with open_existing(source) as src:
        try:
            dst = ModelStore(target)
        except StoreError as exc:
            raise BadInput(str(exc)) from None
        try:
            with dst:
                return copy_store(src, dst)
        except ValueError as exc:
            if made:
                for suffix in ("", "-wal", "-shm"):
                    with suppress(OSError):
                        os.remove(target + suffix)
            raise BadInput(str(exc)) from None


def cmd_store(args: argparse.Namespace) -> int:
    if args.action == "migrate":
        counts = migrate(args.source, args.target)
        print(
            f"copied {counts['trials']} trials, {counts['attempts']} attempts and "
            f"{counts['runs']} run ids from {_shown(args.source)} to {_shown(args.target)} "
            "(counts checked)"
        )
    return EXIT_OK


def _shown(location: str) -> str:
    from arbitration.store_pg import shown

    return shown(location) if is_url(location) else location


def add_arguments(p: argparse.ArgumentParser) -> None:
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    m = actions.add_parser(
        "migrate",
        help="copy a store into another, empty one (SQLite into PostgreSQL, or back)",
        description="copy every trial, attempt, team and run id of SRC into DST (a new "
        "file, or an empty store or database), in order, and check the counts agree",
    )
    m.add_argument("source", type=argtypes.path, metavar="SRC", help=STORE_HELP)
    m.add_argument("target", type=argtypes.path, metavar="DST", help=STORE_HELP)


def team_table(store: ModelStore, operator: str) -> str:
    """An operator's history by team: each team's trials and completed
    trials, then every trial in the order recorded with its team."""
    from arbitration.checks import did_you_mean
    from executive.text_table import text_table

    operators = store.operators()
    if operator not in operators:
        known = ", ".join(operators) or "none"
        raise BadInput(
            f"{store.path}: no trials of operator {operator!r}"
            f"{did_you_mean(operator, operators)} (it holds: {known})"
        )
    teams = text_table(
        [("team", 20, False), ("trials", 6, True), ("completed", 9, True)],
        [[team or "-", str(n), str(done)] for team, n, done in store.teams(operator)],
    )
    trials = enumerate(store.team_history(operator), 1)
    history = text_table(
        [("k", 4, True), ("team", 20, False), ("skill", 22, False), ("time", 8, True),
         ("completed", 0, False)],
        [[str(k), team or "-", skill, f"{duration:.1f}", "yes" if completed else "no"]
         for k, (team, _, skill, duration, completed) in trials],
    )  # fmt: skip
    heading = f"operator {operator}: trials by team (learning is shared across teams)"
    return "\n".join([heading, teams, "", history])

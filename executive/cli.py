"""Command-line entry point of the executive.

The commands are fixed by DESIGN.md; each one lands with its issue. Until
then a command that is not built yet says so and exits 2.
"""

from __future__ import annotations

import argparse
import sys

COMMANDS = {
    "run": "run one mission headless and print a summary",
    "validate": "check mission files; every error as path:line:col: message",
    "show": "print the compiled tree",
    "inspect": "decisions table and tree state from a run log",
    "schema": "JSON Schema of mission files, for editors",
    "calibrate": "autonomous-only trials that build the system model's data",
    "sweep": "Monte Carlo comparison of policies on common seeds",
    "bench": "speed figures as ratios measured in one run",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="executive",
        description="Behaviour-tree mission executive with principled sliding autonomy.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, help_text in COMMANDS.items():
        sub.add_parser(name, help=help_text, add_help=True).add_argument(
            "args", nargs=argparse.REMAINDER, help=argparse.SUPPRESS
        )
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    ns = parser.parse_args(argv)
    if ns.command is None:
        parser.print_help()
        return 0
    print(f"executive {ns.command}: not built yet", file=sys.stderr)
    return 2

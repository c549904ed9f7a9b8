"""Argument types of the command line, each refusing what a command could
not use (argparse reports the refusal with the option's name, exit 2):
seeds, counts with a named upper limit, finite times, speeds, skills,
non-empty paths."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

MAX_SEED = 2**63 - 1  # numpy's SeedSequence takes any non-negative int; logs keep it exact


def seed(text: str) -> int:
    """A seed: an integer 0 <= n <= 2**63 - 1."""
    value = _integer(text)
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"a seed is an integer from 0 to {MAX_SEED}, got {text}")
    return value


def count(limit: int, least: int = 1) -> Callable[[str], int]:
    """An integer from `least` to `limit`: the limit is named in the refusal."""

    def parse(text: str) -> int:
        value = _integer(text)
        if not least <= value <= limit:
            raise argparse.ArgumentTypeError(
                f"must be from {least} to {limit:,} (the limit), got {text}"
            )
        return value

    parse.__name__ = "count"  # argparse names the type in its messages
    return parse


def finite(text: str) -> float:
    """A finite number (a simulated time)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return value


MIN_SPEED, MAX_SPEED = 0.001, 1000.0  # times real time; slower, a step's sleep overflows


def speed(text: str) -> float:
    """A pace of the live view, MIN_SPEED to MAX_SPEED times real time: a
    tiny one (1e-300) made the sleep before the next step overflow."""
    value = finite(text)
    if not MIN_SPEED <= value <= MAX_SPEED:
        raise argparse.ArgumentTypeError(
            f"the speed is from {MIN_SPEED:g} to {MAX_SPEED:g} times real time, got {text}"
        )
    return value


def skill(text: str) -> str:
    """A skill the world knows (`agent.action`)."""
    from arbitration.checks import did_you_mean
    from world.actions import ACTIONS

    if text not in ACTIONS:
        raise argparse.ArgumentTypeError(
            f"unknown skill {text!r}{did_you_mean(text, ACTIONS)} (known: {', '.join(ACTIONS)})")
    return text


def path(text: str) -> str:
    """A file path: not empty."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path names no file")
    return text


def name(text: str) -> str:
    """A name (a team's): printable, no surrounding blanks, at most 100 characters."""
    if not text or text != text.strip() or not text.isprintable() or len(text) > 100:
        raise argparse.ArgumentTypeError(
            f"a name is 1 to 100 printable characters without surrounding blanks, got {text!r}"
        )
    return text


def _integer(text: str) -> int:
    # int() takes any Unicode digit ("٣") and underscores; a command takes ASCII digits
    stripped = text.strip()
    body = stripped[1:] if stripped[:1] in "+-" else stripped
    if not (body.isascii() and body.isdigit()):
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}")
    return int(stripped)

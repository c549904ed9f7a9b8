"""How the commands say counts and lists in words: `1 warning`, `2
warnings`; `a, b and c`. One place, so every command says them alike."""

from __future__ import annotations


def counted(n: int, noun: str, plural: str | None = None) -> str:
    """`1 campaign`, `2 campaigns` (`plural` where it is not noun + s)."""
    return f"{n} {noun if n == 1 else plural or noun + 's'}"


def listed(items: list[str]) -> str:
    """`a`, `a and b`, `a, b and c`."""
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]

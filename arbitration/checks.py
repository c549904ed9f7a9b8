"""Input checks shared by the models.

Bad input must fail at the boundary with a message that says what is wrong
(a `ValueError`), never as a numpy error from deep inside a fit.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable
from numbers import Integral, Real


def duration(value: object, what: str) -> float:
    """A finite, non-negative number of seconds."""
    if type(value) is float and 0.0 <= value < math.inf:  # the common case, fast
        return value
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{what} must be a number of seconds, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{what} must be finite, got {value}")
    if value < 0:
        raise ValueError(f"{what} must not be negative, got {value}")
    return value


def durations(values: Iterable[object], what: str) -> tuple[float, ...]:
    """A sequence of durations, each checked, located by its index."""
    if isinstance(values, (str, bytes)):
        raise ValueError(f"{what} must be a sequence of durations, got {values!r}")
    try:
        items = list(values)
    except TypeError:
        raise ValueError(f"{what} must be a sequence of durations, got {values!r}") from None
    return tuple(duration(v, f"{what}[{i}]") for i, v in enumerate(items))


def count(value: object, what: str) -> int:
    """A non-negative whole number."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise ValueError(f"{what} must be a whole number, got {value!r}")
    if value < 0:
        raise ValueError(f"{what} must not be negative, got {value}")
    return int(value)


def positive_or_inf(value: object, what: str) -> float:
    """A number > 0; infinity allowed (e.g. the take-back constant c)."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{what} must be a number, got {value!r}")
    value = float(value)
    if math.isnan(value) or value <= 0:
        raise ValueError(f"{what} must be greater than 0, got {value}")
    return value


def non_negative(value: object, what: str) -> float:
    """A number >= 0; infinity allowed (an operator who never succeeds)."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{what} must be a number, got {value!r}")
    value = float(value)
    if math.isnan(value) or value < 0:
        raise ValueError(f"{what} must be a non-negative number, got {value}")
    return value


def flag(value: object, what: str) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"{what} must be true or false, got {value!r}")
    return value


def name(value: object, what: str) -> str:
    """A non-empty string (a run id, an agent, a skill, an operator)."""
    if not isinstance(value, str) or not value.strip():
        raise ValueError(f"{what} must be a non-empty string, got {value!r}")
    return value


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """' (did you mean 'x'?)' for a close match, else '' (for every message
    that names a thing looked up by name). Never the word itself: where it
    is one of the choices, what is wrong with it is not its spelling."""
    others = [c for c in choices if c != str(word)]
    close = difflib.get_close_matches(str(word), others, n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""

"""Who performs an attempt: the one vocabulary of the house.

A performer is the `system` (the robot acting autonomously) or the
`operator` (the person teleoperating it). Decisions, fixed modes, attempts,
model-store records and log events all say it with this enum. Two words of
the published formats spell it otherwise, and `mode` is the one place that
maps them: a mission's `mode:` and a decision's `choice` say `autonomous`
for the system (docs/design.md's log contract and the mission format).
"""

from __future__ import annotations

from enum import StrEnum


class Performer(StrEnum):
    SYSTEM = "system"
    OPERATOR = "operator"

    @property
    def mode(self) -> str:
        """The mission format's and the decision log's word for it."""
        return "autonomous" if self is Performer.SYSTEM else "operator"

    @classmethod
    def from_mode(cls, mode: str) -> Performer:
        """The performer a mode (`autonomous` or `operator`) names."""
        for performer in cls:
            if performer.mode == mode:
                return performer
        raise ValueError(f"mode must be 'autonomous' or 'operator', got {mode!r}")


MODES = tuple(p.mode for p in Performer)

"""What a change of performer costs: time before the new performer acts.

Giving an agent to the operator when the system made its last attempt costs
the operator's switch-in (taking over the agent's controls: situational
awareness, grabbing the interface); giving it back to the system after the
operator costs the robot's re-engage (re-localising and re-planning before
it acts on its own again). An attempt by the performer who made the agent's
last attempt pays nothing. An agent no one has used yet in the mission
counts as the system's: the robot is autonomous until someone takes over,
so the operator's first attempt at an agent pays the switch-in and the
system's pays nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

from arbitration import checks
from arbitration.performer import Performer


@dataclass(frozen=True)
class SwitchCosts:
    """Seconds a change of performer costs: `switch_in` to the operator,
    `re_engage` back to the system. Zero: hand-offs are free (the paper)."""

    switch_in: float = 0.0
    re_engage: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "switch_in", checks.duration(self.switch_in, "switch_in"))
        object.__setattr__(self, "re_engage", checks.duration(self.re_engage, "re_engage"))

    def wait(self, performer: Performer, last: Performer) -> float:
        """The wait before an attempt by `performer` at an agent whose last
        attempt was `last`'s (Performer.SYSTEM if it has had none)."""
        if performer is last:
            return 0.0
        return self.switch_in if performer is Performer.OPERATOR else self.re_engage


FREE = SwitchCosts()  # the paper's hand-offs: no cost either way

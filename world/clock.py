"""The simulated clock: the time of control period ``tick`` is
``round(tick * dt, CLOCK_DIGITS)``, here computed on integers.

``round(x, 9)`` costs about 0.4 us, and the world reads the clock every
control period. When ``dt`` has at most CLOCK_DIGITS decimals (it is the
double nearest ``q / 10**9`` for an integer ``q``), the float product
``tick * dt`` lies within ``tick * dt * 2**-52`` of ``tick * q / 10**9``: less
than half a nanosecond while ``tick * dt`` is below 2.25e6 s. Then rounding it
to nanoseconds gives exactly that decimal, and ``round`` returns the double
nearest to it, which is what Python's (correctly rounded) integer division
``tick * q / 10**9`` returns too. Past ``EXACT_SECONDS``, or for another
``dt``, the clock calls ``round``.
"""

from __future__ import annotations

from world.actions import CLOCK_DIGITS

SCALE = 10**CLOCK_DIGITS
EXACT_SECONDS = 1e6  # well inside the 2.25e6 s the argument above allows


class Clock:
    """The time at a tick of a control period ``dt``."""

    __slots__ = ("dt", "exact_ticks", "nanos")

    def __init__(self, dt: float) -> None:
        self.dt = dt
        nanos = round(round(dt, CLOCK_DIGITS) * SCALE)
        exact = nanos > 0 and nanos / SCALE == dt
        self.nanos = nanos  # dt in nanoseconds, when ``exact``
        self.exact_ticks = int(EXACT_SECONDS / dt) if exact else 0  # the integer path below

    def at(self, tick: int) -> float:
        """``round(tick * dt, CLOCK_DIGITS)``."""
        if 0 <= tick < self.exact_ticks:
            return tick * self.nanos / SCALE
        return round(tick * self.dt, CLOCK_DIGITS)

"""What a skill needs and what it makes: the world facts each skill's
declaration names (``ActionSpec.needs`` and ``ActionSpec.makes`` in
``world.actions``), plain data that the mission's static checks read
(trees/checks.py walks a plan with an abstract state of these facts and
reports a task whose needs do not hold where it runs).

A fact is about the task's own beam, end and node: its parameters named by
``Contract.side`` and ``Contract.end`` (beam ``side``, its ``end``, and the
node that end docks into, ``node_of``). The facts:

- ``AtStation``: the base stands at the side's station (as an effect: at the
  station ``offset`` sides on, where a move ends);
- ``GripEmpty`` and ``Holding``: the grip holds nothing, or the side's beam;
- ``Latched``: a beam end latched into its node;
- ``Acquired``: the eye holds a pose estimate of the beam end;
- ``Braced`` and ``Unbraced``: the crane braces the task's node, or none.

A need is checked in the order declared, the first that does not hold is
the one reported (the order in which the controller's ``on_start`` refuses);
the effects are what holds after the skill succeeds.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class AtStation:
    """The base stands at the station of the task's side (`who`: what a
    reader is told stands there, "manipulator" or "base"); as an effect, at
    the station `offset` sides further on."""

    who: str = "base"
    offset: int = 0


@dataclass(frozen=True)
class GripEmpty:
    """The manipulator's grip holds no beam."""


@dataclass(frozen=True)
class Holding:
    """The grip holds the task's beam."""


@dataclass(frozen=True)
class Latched:
    """The task's beam end is latched into its node: its `end` (None: the
    task's own), needed only when the task's end is `when_end` (None: always)."""

    end: str | None = None
    when_end: str | None = None


@dataclass(frozen=True)
class Acquired:
    """The eye holds a pose estimate of the task's beam end. `system_only`:
    only the system's attempts need it (an operator sees the workspace), so a
    check holds a task to it only when its mode is fixed autonomous. As an
    effect it is the eye's only estimate: an acquisition moves the eye, which
    loses the others."""

    system_only: bool = False


@dataclass(frozen=True)
class Braced:
    """The crane braces the node the task's beam end docks into."""


@dataclass(frozen=True)
class Unbraced:
    """The crane braces no node."""


Fact = AtStation | GripEmpty | Holding | Latched | Acquired | Braced | Unbraced


@dataclass(frozen=True)
class Contract:
    """A skill's declared needs and effects, and which of its parameters
    name the beam (`side`) and its end (`end`; None: the skill has none)."""

    needs: tuple[Fact, ...] = ()
    makes: tuple[Fact, ...] = ()
    side: str = "side"
    end: str | None = "end"

"""`executive run --watch [--speed X]`: the mission as it runs, in the
terminal. `WatchView` is an observer of the event stream (like the log)
that keeps the tree's state and the latest decisions and attempts, and
rich's Live redraws it about ten times a second; `PacedRunner` is the tree
runner that, given a speed, steps the simulated world no faster than X
times real time. Both go through `MissionSession`'s seams (observers and
tree_runner): the run itself, and so its log, is the same with or without
them. Ctrl-C behaves as in any run: the runner only sleeps between steps,
and the session's interrupt check follows every step."""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from rich.console import Console, Group, RenderableType
from rich.live import Live
from rich.table import Table
from rich.text import Text

from trees.events import (
    AttemptEvent,
    DecisionEvent,
    EndEvent,
    Event,
    HeaderEvent,
    StatusEvent,
)
from trees.runtime import TreeRunner
from world.interface import WorldLike

MARKS = {"INVALID": ("-", "dim"), "RUNNING": ("*", "bold yellow"), "SUCCESS": ("✓", "green"),
         "FAILURE": ("✕", "bold red")}  # fmt: skip
LATEST = 6  # decisions and attempts shown


class PacedRunner(TreeRunner):
    """A TreeRunner that keeps simulated time at most `speed` times real
    time (None: as fast as it runs). `clock` and `sleep` are seams for tests."""

    def __init__(
        self,
        speed: float | None,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
    ):
        if speed is not None and not speed > 0:
            raise ValueError(f"the speed must be more than 0, got {speed}")
        self.speed, self.clock, self.sleep = speed, clock, sleep
        self._origin: tuple[float, float] | None = None  # (wall, sim) when pacing began
        self.now = 0.0  # the simulated time after the last step

    def step(self, world: WorldLike[Any]) -> None:
        if self._origin is None:
            self._origin = (self.clock(), world.now)
        world.step()
        self.now = world.now
        if self.speed is None:
            return
        wall, sim = self._origin
        ahead = wall + (world.now - sim) / self.speed - self.clock()
        if ahead > 0:
            self.sleep(ahead)


class WatchView:
    """The tree with each node's status (finished and untouched subtrees
    folded to one line), the latest decisions and attempts, and the clock."""

    def __init__(
        self,
        console: Console | None = None,
        refresh_per_second: float = 10,
        sim_clock: Callable[[], float] | None = None,
    ):
        """`sim_clock` tells the simulated time between events (a runner's `now`)."""
        self.console = console or Console()
        self.sim_clock = sim_clock
        self.refresh_per_second = refresh_per_second
        self._lock = threading.Lock()
        self._nodes: list[dict[str, Any]] = []
        self._children: dict[str | None, list[dict[str, Any]]] = {}
        self._state: dict[str, str] = {}
        self._decisions: deque[DecisionEvent] = deque(maxlen=LATEST)
        self._attempts: deque[AttemptEvent] = deque(maxlen=LATEST)
        self._title = ""
        self._t = 0.0
        self._end: str | None = None
        self._live: Live | None = None

    # -- the observer ---------------------------------------------------
    def callback(self, event: Event) -> None:
        with self._lock:
            if isinstance(event, StatusEvent):
                self._state[event.node] = event.to
                self._t = max(self._t, event.t)
            elif isinstance(event, DecisionEvent):
                self._decisions.append(event)
                self._t = max(self._t, event.t)
            elif isinstance(event, AttemptEvent):
                self._attempts.append(event)
                self._t = max(self._t, event.t_end)
            elif isinstance(event, HeaderEvent):
                self._start(event)
            elif isinstance(event, EndEvent):
                self._t, self._end = event.sim_time, event.status
        if isinstance(event, HeaderEvent):
            self._live = Live(
                get_renderable=self.render,
                console=self.console,
                refresh_per_second=self.refresh_per_second,
                vertical_overflow="crop",
            )
            self._live.start()
        elif isinstance(event, EndEvent) and self._live is not None:
            self._live.refresh()
            self._live.stop()

    def flush(self) -> None:
        pass

    def _start(self, header: HeaderEvent) -> None:
        self._nodes = header.tree
        self._children = {}
        for node in header.tree:
            self._children.setdefault(node["parent"], []).append(node)
        self._state = {node["id"]: "INVALID" for node in header.tree}
        self._title = (
            f"{header.mission}  seed {header.seed}  policy {header.policy}  "
            f"operator {header.operator}"
        )

    # -- the picture ----------------------------------------------------
    def render(self) -> RenderableType:
        with self._lock:
            status = f"  {self._end}" if self._end else ""
            t = self._t if self._end or self.sim_clock is None else max(self._t, self.sim_clock())
            head = Text(f"{self._title}   sim {t:7.1f} s{status}", style="bold")
            body = Table.grid(padding=(0, 3))
            body.add_column(no_wrap=True)
            body.add_column()
            body.add_row(self._tree(), Group(self._decision_table(), self._attempt_table()))
            return Group(head, body)

    def _tree(self) -> Text:
        text = Text()

        def visit(node: dict[str, Any], depth: int) -> None:
            state = self._state.get(node["id"], "INVALID")
            mark, style = MARKS[state]
            kids = self._children.get(node["id"], [])
            folded = kids and depth >= 1 and state != "RUNNING" and state != "FAILURE"
            more = f" (+{len(kids)})" if folded else ""
            text.append(f"{'  ' * depth}{node['name']} ")
            text.append(f"[{mark}]", style=style)
            text.append(f"{more}\n", style="dim")
            if not folded:
                for child in kids:
                    visit(child, depth + 1)

        for root in self._children.get(None, []):
            visit(root, 0)
        text.rstrip()
        return text

    def _decision_table(self) -> Table:
        table = Table(title="latest decisions", title_justify="left", box=None, padding=(0, 1))
        for column in ("t", "node", "choice", "initiator", "reason"):
            table.add_column(column, justify="right" if column == "t" else "left")
        for d in self._decisions:
            line = d.to_json()
            table.add_row(
                f"{d.t:.1f}",
                d.task.node,
                str(line["choice"]),
                str(line["initiator"]),
                str(line["reason"]),
            )
        return table

    def _attempt_table(self) -> Table:
        table = Table(title="latest attempts", title_justify="left", box=None, padding=(0, 1))
        for column in ("t_end", "node", "by", "outcome", "detail"):
            table.add_column(column, justify="right" if column == "t_end" else "left")
        for a in self._attempts:
            style = "" if a.outcome == "success" else "red"
            table.add_row(f"{a.t_end:.1f}", a.task.node, a.by, Text(a.outcome, style), a.detail)
        return table

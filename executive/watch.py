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

from executive.inspection import cause_of, cuts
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
LATEST = 6  # decisions and attempts shown (fewer where the terminal is short)
SIDE_BY_SIDE = 120  # columns from which the tree stands beside the tables, not above them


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
        # what cut an attempt short, by (node, time): a takeover or a
        # take-back (the decision comes just after the attempt it cut)
        self._cut_by: dict[tuple[str, float], str] = {}
        self._title = ""
        self._operator = "the operator"
        self._holders: dict[str, str] = {}  # task node -> who has it now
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
                line = event.to_json()
                who = self._operator if line["choice"] == "operator" else "system"
                self._holders[event.task.node] = who
                self._cut_by.update(cuts([event]))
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
            self.console.print()  # the summary after it starts on a line of its own

    def flush(self) -> None:
        pass

    def _start(self, header: HeaderEvent) -> None:
        self._nodes = header.tree
        self._children = {}
        for node in header.tree:
            self._children.setdefault(node["parent"], []).append(node)
        self._state = {node["id"]: "INVALID" for node in header.tree}
        self._operator = header.operator
        self._title = (
            f"{header.mission}  seed {header.seed}  policy {header.policy}  "
            f"operator {header.operator}"
        )

    # -- the picture ----------------------------------------------------
    def render(self) -> RenderableType:
        """The frame, fitted to the terminal: the tree beside the tables on a
        wide one, above them on a narrow one, and on a short one as many of
        the latest rows as leave every pane in view (one line a row)."""
        with self._lock:
            status = f"  {self._end}" if self._end else ""
            t = self._t if self._end or self.sim_clock is None else max(self._t, self.sim_clock())
            head = Text(f"{self._title}   sim {t:7.1f} s{status}", style="bold")
            width, height = self.console.size
            tree = self._tree()
            wide = width >= SIDE_BY_SIDE
            # a table is its title, its header and its rows; the legend a line
            room = height - 1 - 1 - (0 if wide else len(tree.plain.splitlines())) - 4
            rows = max(1, min(LATEST, room // 2))
            tables = Group(self._decision_table(rows), self._attempt_table(rows))
            legend = Text("(+N): N nodes folded inside; by: who performs the running task",
                          style="dim")  # fmt: skip
            if not wide:
                return Group(head, tree, tables, legend)
            body = Table.grid(padding=(0, 3))
            body.add_column(no_wrap=True)
            body.add_column()
            body.add_row(tree, tables)
            return Group(head, body, legend)

    def _tree(self) -> Text:
        text = Text()
        performer = self._holders

        def visit(node: dict[str, Any], depth: int) -> None:
            state = self._state.get(node["id"], "INVALID")
            mark, style = MARKS[state]
            kids = self._children.get(node["id"], [])
            folded = kids and depth >= 1 and state != "RUNNING" and state != "FAILURE"
            more = f" (+{len(kids)})" if folded else ""
            text.append(f"{'  ' * depth}{node['name']} ")
            text.append(f"[{mark}]", style=style)
            text.append(more, style="dim")
            if state == "RUNNING" and node["id"] in performer:
                text.append(f" by {performer[node['id']]}", style="cyan")
            text.append("\n")
            if not folded:
                for child in kids:
                    visit(child, depth + 1)

        for root in self._children.get(None, []):
            visit(root, 0)
        text.rstrip()
        return text

    def _decision_table(self, rows: int = LATEST) -> Table:
        table = Table(title="latest decisions", title_justify="left", box=None, padding=(0, 1))
        for column in ("t", "node", "choice", "initiator", "reason"):
            table.add_column(column, justify="right" if column == "t" else "left",
                             no_wrap=True, overflow="ellipsis")  # fmt: skip
        for d in list(self._decisions)[-rows:]:
            line = d.to_json()
            table.add_row(
                f"{d.t:.1f}",
                _short(d.task.node),
                str(line["choice"]),
                str(line["initiator"]),
                str(line["reason"]),
            )
        return table

    def _attempt_table(self, rows: int = LATEST) -> Table:
        table = Table(title="latest attempts", title_justify="left", box=None, padding=(0, 1))
        for column in ("t_end", "node", "by", "outcome", "detail"):
            table.add_column(column, justify="right" if column == "t_end" else "left",
                             no_wrap=True, overflow="ellipsis")  # fmt: skip
        for a in list(self._attempts)[-rows:]:
            style = "" if a.outcome == "success" else "red"
            # what cut it short, as `inspect --attempts` says
            detail = cause_of(a, self._cut_by) if a.outcome == "aborted" else a.detail
            table.add_row(f"{a.t_end:.1f}", _short(a.task.node), a.by, Text(a.outcome, style),
                          detail)  # fmt: skip
        return table


def _short(node: str) -> str:
    """A node id without the mission's root (`side[2]/dock_first`): the
    column a narrow terminal can spare."""
    return node.split("/", 1)[1] if "/" in node else node

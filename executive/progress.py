"""Progress for a person: a live display of a mission (rich) at a
terminal, plain lines at a low rate anywhere else, and the stages of a
long job (reading a large log, drawing it) announced as they start and end.
The mission display is an observer like the log; the executive uses it only
when its output is a terminal."""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable, Iterator
from typing import TextIO

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

from trees.events import AttemptEvent, EndEvent, Event, HeaderEvent


class ProgressDisplay:
    def __init__(self, total_tasks: int, console: Console | None = None):
        self.progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("sim {task.fields[t]:7.1f} s  {task.fields[doing]}"),
            console=console or Console(stderr=True),
            transient=True,
        )
        self.done = 0
        self.task = self.progress.add_task("mission", total=total_tasks, t=0.0, doing="")
        self.progress.start()

    def callback(self, event: Event) -> None:
        if isinstance(event, AttemptEvent):
            self.done += event.outcome == "success"
            self.progress.update(
                self.task,
                completed=self.done,
                t=event.t_end,
                doing=f"{event.by}: {event.task.skill} {event.outcome}",
            )
        elif isinstance(event, HeaderEvent):
            self.progress.update(self.task, description=event.mission)
        elif isinstance(event, EndEvent):
            if event.status == "SUCCESS":
                # a selector's untried branches are not left over: the bar is full
                self.progress.update(self.task, total=self.done, completed=self.done)
            self.progress.stop()

    def flush(self) -> None:
        self.progress.refresh()


class ProgressLines:
    """`done of total` for a person: rewritten in place on a terminal, and
    elsewhere (a file, a pipe, CI's log) a plain line at most every
    `interval` seconds, and always the last one."""

    def __init__(
        self,
        stream: TextIO | None = None,
        interval: float = 10.0,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.stream = stream or sys.stderr
        self.terminal = self.stream.isatty()
        self.interval = interval
        self.clock = clock
        self._last: float | None = None

    def update(self, done: int, total: int, text: str = "") -> None:
        line = f"{done}/{total}{' ' + text if text else ''}"
        if self.terminal:
            self.stream.write(f"\r{line}\x1b[K")
            if done >= total:
                self.stream.write("\n")
        else:
            now = self.clock()
            if done < total and self._last is not None and now - self._last < self.interval:
                return
            self._last = now
            self.stream.write(line + "\n")
        self.stream.flush()


LARGE_INPUT = 5_000_000  # bytes: below this, a stage ends before a person wonders


class Stages:
    """The stages of a long command, announced on stderr as `who: what...`
    when they start and `who: what: done in N s` when they end, for inputs
    of at least LARGE_INPUT bytes (small ones finish too fast to need it)."""

    def __init__(self, who: str, stream: TextIO | None = None):
        self.who = who
        self.stream = stream or sys.stderr

    @contextlib.contextmanager
    def stage(self, what: str, size: int) -> Iterator[None]:
        if size < LARGE_INPUT:
            yield
            return
        print(f"{self.who}: {what} ({size / 1e6:.0f} MB)...", file=self.stream, flush=True)
        start = time.monotonic()
        yield
        print(
            f"{self.who}: {what}: done in {time.monotonic() - start:.1f} s",
            file=self.stream,
            flush=True,
        )

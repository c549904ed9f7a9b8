"""A live progress display for a person at a terminal (rich): tasks done,
simulated time, who is working. An observer like the log; the executive
uses it only when its output is a terminal."""

from __future__ import annotations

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
        self.task = self.progress.add_task("mission", total=total_tasks, t=0.0, doing="")
        self.progress.start()

    def callback(self, event: Event) -> None:
        if isinstance(event, AttemptEvent):
            self.progress.update(
                self.task,
                advance=1 if event.outcome == "success" else 0,
                t=event.t_end,
                doing=f"{event.by}: {event.task.skill} {event.outcome}",
            )
        elif isinstance(event, HeaderEvent):
            self.progress.update(self.task, description=event.mission)
        elif isinstance(event, EndEvent):
            self.progress.stop()

    def flush(self) -> None:
        self.progress.refresh()

"""`executive run --watch [--speed X]`: the live view draws the tree and the
latest decisions and attempts in a terminal, leaves the log as it is, and
paces simulated time at X times real time."""

from __future__ import annotations

import io
import json
import os
import pty
import subprocess
import sys

import pytest
from rich.console import Console

from executive.run import RunSpec, run_once
from executive.watch import PacedRunner, WatchView
from tests.executive.terminal import read_until_closed
from tests.executive.test_cli import ROOT, SQUARE, executive
from trees.events import Recorder


class FakeTime:
    """A wall clock that moves only when slept on."""

    def __init__(self) -> None:
        self.now = 100.0
        self.slept = 0.0

    def clock(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        assert seconds > 0
        self.now += seconds
        self.slept += seconds


def test_paced_runner_keeps_sim_time_at_speed_times_real_time():
    fake = FakeTime()
    result = run_once(RunSpec(SQUARE), tree_runner=PacedRunner(4.0, fake.clock, fake.sleep))
    assert result.status == "SUCCESS"
    # the wall clock only moved by sleeping: it slept exactly a quarter of the sim time
    assert fake.slept == pytest.approx(result.sim_time / 4.0, abs=1e-6)


def _without_wall_clock(recorder: Recorder) -> list[dict[str, object]]:
    return [
        {k: v for k, v in e.to_json().items() if not k.startswith("wall_") and k != "started_at"}
        for e in recorder.events
    ]


def test_unpaced_runner_never_sleeps_and_the_view_changes_no_event():
    fake = FakeTime()
    watched, plain = Recorder(), Recorder()
    view = WatchView(console=Console(file=io.StringIO(), force_terminal=True))
    runner = PacedRunner(None, fake.clock, fake.sleep)
    run_once(RunSpec(SQUARE), observers=[watched, view], tree_runner=runner)
    run_once(RunSpec(SQUARE), observers=[plain])
    assert fake.slept == 0.0
    assert _without_wall_clock(watched) == _without_wall_clock(plain)


def test_the_view_shows_tree_decisions_and_attempts():
    console = Console(record=True, width=200, file=io.StringIO())
    result = run_once(RunSpec(SQUARE), observers=[WatchView(console=console)])
    shown = console.export_text()
    assert f"sim {result.sim_time:7.1f} s  SUCCESS" in shown
    assert "square [✓]" in shown and "latest decisions" in shown and "latest attempts" in shown
    assert "side[3]/move_on" in shown  # the last attempts are the latest ones


def test_an_attempt_cut_short_says_what_cut_it_as_inspect_does():
    """A takeover's aborted system attempt reads "the operator took over"
    in the latest attempts, not the world's bare "aborted"."""
    from trees.events import DecisionEvent

    view = WatchView(console=Console(file=io.StringIO()))
    shown = []

    class Probe:
        def callback(self, event):  # the view has had the event: what it draws now
            if isinstance(event, DecisionEvent) and event.decision.kind.value == "takeover":
                console = Console(record=True, width=200, file=io.StringIO())
                console.print(view.render())
                shown.append(console.export_text())

        def flush(self):
            pass

    run_once(RunSpec(SQUARE), observers=[view, Probe()])  # the novice takes over twice
    assert len(shown) == 2
    for text in shown:
        (row,) = [line for line in text.splitlines() if " system " in line and "aborted" in line
                  and "/dock_" in line]  # fmt: skip
        assert row.rstrip().endswith("aborted  the operator took over"), row


def test_watch_in_a_terminal(tmp_path):
    log = tmp_path / "watched.jsonl"
    controller, terminal = pty.openpty()
    process = subprocess.Popen(
        [sys.executable, "-m", "executive", "run", SQUARE, "--watch", "--log", str(log)],
        cwd=ROOT,
        stdout=terminal,
        stderr=terminal,
        env={**os.environ, "COLUMNS": "180", "LINES": "60"},
    )
    os.close(terminal)
    shown = read_until_closed(controller)
    process.wait(timeout=120)
    os.close(controller)
    text = shown.decode("utf-8", "replace")
    assert process.returncode == 0, text[-2000:]
    assert "latest decisions" in text and "side[0]" in text and "status SUCCESS" in text
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert events[-1]["event"] == "end" and events[-1]["status"] == "SUCCESS"


@pytest.mark.parametrize(
    "args, message",
    [
        (["--speed", "2"], "--speed paces the live view: give it with --watch"),
        (["--watch", "--speed", "0"], "the speed is from 0.001 to 1000 times real time"),
        (["--watch", "--speed", "1e-300"], "the speed is from 0.001 to 1000 times real time"),
    ],
)
def test_a_speed_without_watch_or_not_positive_is_bad_input(args, message):
    done = executive("run", SQUARE, *args)
    assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr


class Midway:
    """An observer that draws the view into an 80x24 console once, in the
    middle of the run (a task running, decisions and attempts behind it)."""

    def __init__(self, view: WatchView, at: float):
        self.view, self.at, self.frame = view, at, None

    def callback(self, event):
        if self.frame is None and getattr(event, "t", -1.0) >= self.at:
            small = Console(record=True, width=80, height=24, file=io.StringIO())
            small.print(self.view.render())
            self.frame = small.export_text()

    def flush(self):
        pass


def test_at_80_by_24_every_pane_is_in_view_one_line_a_row():
    view = WatchView(console=Console(width=80, height=24, file=io.StringIO()))
    midway = Midway(view, at=400.0)
    run_once(RunSpec(SQUARE), observers=[view, midway])
    lines = midway.frame.rstrip("\n").splitlines()
    assert len(lines) <= 24 and all(len(line) <= 80 for line in lines)
    text = "\n".join(lines)
    assert "latest decisions" in text and "latest attempts" in text  # nothing fell off
    assert "(+N): N nodes folded inside" in text  # the (+9)s explained
    # rows one line each: every attempt row starts with its time
    at = lines.index(next(line for line in lines if "latest attempts" in line))
    rows = [line for line in lines[at + 2 :] if line.strip() and not line.startswith("(+N)")]
    assert rows and all(line.split()[0].replace(".", "").isdigit() for line in rows), rows
    assert " by " in text  # who has the running task


def test_piped_the_summary_starts_on_a_line_of_its_own(tmp_path):
    done = executive("run", SQUARE, "--watch", "--log", tmp_path / "w.jsonl")
    assert done.returncode == 0
    before, found, _ = done.stdout.partition("mission square  seed")
    assert found and before.endswith("\n")  # not glued to the frame's last line


def test_with_json_the_view_is_drawn_on_stderr_and_stdout_is_the_object_alone(tmp_path):
    """`run --watch --json > out` put the view's frame before the object."""
    done = executive("run", SQUARE, "--watch", "--json", "--log", tmp_path / "w.jsonl")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["status"] == "SUCCESS"  # nothing but the object
    assert "latest decisions" in done.stderr and "square [✓]" in done.stderr
    # piped, the view is its last frame, written once: no redraws
    assert done.stderr.count("latest decisions") == 1 and "\x1b[" not in done.stderr

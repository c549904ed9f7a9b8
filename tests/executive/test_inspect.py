"""`executive inspect`: attempts with performer, outcome and cause (table and
JSON), the tree's state and the world's at a time (the world's as a log's
attempts imply it, and a log without it said to be so), the run's failure
cause, a learning curve refused for an operator the store does not hold,
the timeline plot of a log with queue waits, and progress lines for a
non-terminal."""

from __future__ import annotations

import io
import json
import re
from pathlib import Path

import pytest

from executive import inspection
from executive.errors import BadInput
from executive.log import read_log
from executive.progress import ProgressLines, Stages
from tests.executive.test_cli import ROOT, SQUARE, executive
from tests.executive.test_reference_logs import REFERENCE

PARALLEL = str(ROOT / "missions" / "square_parallel.yaml")


def test_a_failed_mission_names_its_cause_in_the_summary_and_the_attempts(tmp_path):
    log = tmp_path / "failed.jsonl"
    run = executive("run", SQUARE, "--policy", "autonomous", "--seed", 4, "--log", log)
    assert run.returncode == 1
    cause = next(line for line in run.stdout.splitlines() if line.startswith("cause "))
    gave_up = [json.loads(line) for line in log.read_text().splitlines() if '"give_up"' in line]
    node, skill = gave_up[0]["node"], gave_up[0]["skill"]
    assert f"cause {node} ({skill}) gave up after 20 attempts" in cause
    table = executive("inspect", log, "--attempts")
    assert table.returncode == 0
    header, *rows = table.stdout.splitlines()
    assert header.split() == [
        "t_start", "t_end", "node", "skill", "by", "performer", "F", "outcome", "cause"
    ]  # fmt: skip
    last = rows[-1]
    assert node in last and "failure" in last
    assert cause.endswith(last.split("failure", 1)[1].strip())  # the same words
    attempts = json.loads(executive("inspect", log, "--attempts", "--json").stdout)
    assert len(attempts) == len(rows)
    assert all(a["performer"] in ("system", "operator") for a in attempts)
    assert all((a["cause"] is None) == (a["outcome"] == "success") for a in attempts)


def test_an_aborted_attempts_cause_is_the_takeover_that_cut_it(tmp_path):
    log = tmp_path / "run.jsonl"
    assert executive("run", SQUARE, "--log", log).returncode == 0
    attempts = json.loads(executive("inspect", log, "--attempts", "--json").stdout)
    aborted = [a for a in attempts if a["outcome"] == "aborted"]
    assert aborted and {a["cause"] for a in aborted} <= {
        "the operator took over",
        "the system took control back",
    }


def test_a_learning_curve_of_an_unknown_operator_names_the_stores_operators(tmp_path):
    store = tmp_path / "models.sqlite"
    assert executive("run", SQUARE, "--store", store).returncode == 0
    png = tmp_path / "curve.png"
    done = executive("inspect", "--store", store, "--operator", "nobody", "--plot", png)
    assert done.returncode == 2 and not png.exists()
    assert "no trials of operator 'nobody' (operators: novice)" in done.stderr


def test_queue_waits_and_the_timeline_of_a_parallel_run(tmp_path):
    log = tmp_path / "parallel.jsonl"
    # everything asked of the one operator: the eye and the crane queue for them
    assert executive("run", PARALLEL, "--policy", "operator", "--log", log).returncode == 0
    contents = read_log(str(log))
    waits = inspection.queue_waits(contents)
    queued = [e for e in contents.events if e.to_json()["event"] == "queued"]
    assert len(waits) == len(queued) > 0
    assert all(w.t_granted is None or w.t_granted >= w.t_queued for w in waits)
    png = tmp_path / "timeline.png"
    inspection.plot_timeline(contents, str(png))
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_progress_on_a_non_terminal_is_plain_lines_at_a_low_rate():
    out = io.StringIO()
    now = [0.0]
    lines = ProgressLines(out, interval=10.0, clock=lambda: now[0])
    for done in range(1, 101):
        now[0] = done * 0.5  # one unit every half second: 50 s in all
        lines.update(done, 100, "units")
    written = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert written[0] == "1/100 units" and written[-1] == "100/100 units"
    assert 5 <= len(written) <= 7  # one line per 10 s, and the last


def test_a_large_input_announces_its_stages():
    out = io.StringIO()
    stages = Stages("executive inspect", out)
    with stages.stage("reading x.jsonl", size=10):
        pass
    assert out.getvalue() == ""  # small: quiet
    with stages.stage("reading x.jsonl", size=92_000_000):
        pass
    started, ended = out.getvalue().splitlines()
    assert started == "executive inspect: reading x.jsonl (92 MB)..."
    assert ended.startswith("executive inspect: reading x.jsonl: done in ")


def test_a_rising_fit_is_called_out_and_trials_are_whole_numbers(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from arbitration.store import ModelStore

    falling = inspection.LearningCurve("ann", "m", "m.dock", [90, 70, 60], [None, 90, 80],
                                       (-27.0, 89.0))  # fmt: skip
    rising = inspection.LearningCurve("ann", "m", "m.dock", [60, 70, 90], [None, 60, 65],
                                      (27.0, 58.0))  # fmt: skip
    assert falling.fit_note == "fit -27.0 ln k + 89.0"
    assert rising.fit_note.startswith("fit 27.0 ln k + 58.0: rising")
    store_path = tmp_path / "models.sqlite"
    assert executive("run", SQUARE, "--store", store_path).returncode == 0
    ticks: list[list[float]] = []
    original = plt.Figure.savefig

    def keep_ticks(fig, *args, **kwargs):
        ticks.append([float(t) for t in fig.axes[0].get_xticks()])
        return original(fig, *args, **kwargs)

    monkeypatch.setattr(plt.Figure, "savefig", keep_ticks)
    with ModelStore(store_path) as store:
        n = inspection.plot_learning(store, "novice", "manipulator", "manipulator.dock",
                                     str(tmp_path / "curve.png"))  # fmt: skip
    assert n >= 2 and (tmp_path / "curve.png").exists()
    (shown,) = ticks
    assert shown and all(t.is_integer() for t in shown)
    # a skill the store holds, but none of this operator's trials: no empty plot
    refused = pytest.raises(BadInput, match="operator 'novice' has no trial of crane.brace "
                            r"\(theirs: manipulator\.dock, manipulator\.grasp\)")  # fmt: skip
    with ModelStore(store_path) as store, refused:
        inspection.plot_learning(store, "novice", "crane", "crane.brace",
                                 str(tmp_path / "empty.png"))  # fmt: skip
    assert not (tmp_path / "empty.png").exists()


def test_options_that_conflict_are_refused_not_dropped(tmp_path):
    log, store = tmp_path / "run.jsonl", tmp_path / "models.sqlite"
    assert executive("run", SQUARE, "--log", log, "--store", store).returncode == 0
    plot = tmp_path / "curve.png"
    for args, said in [
        (("--attempts", "--at", "120"), "not allowed with argument"),
        (("--attempts", "--decisions"), "not allowed with argument"),
        (("--store", store, "--operator", "novice", "--plot", plot), "not both"),
        (("--plot", plot, "--by-team"), "argument --by-team: not allowed with argument --plot"),
        (("--operator", "novice"), "learning curve of --store"),
        # --skill without --store printed every skill's decisions, exit 0
        (("--skill", "manipulator.dock"), "--operator and --skill choose a learning curve"),
        # --json beside --plot was dropped: only the plot was written
        (("--json", "--plot", plot), "--json prints a view of the LOG on stdout and --plot"),
        (("--json", "--attempts", "--plot", plot), "give one of them at a time"),
    ]:
        refused = executive("inspect", log, *args)
        assert refused.returncode == 2 and said in refused.stderr, (args, refused.stderr)
        assert "Traceback" not in refused.stderr
    # a view of a log given with --store was dropped without a word
    for view in (("--attempts",), ("--at", "120"), ("--json",), ("--format", "dot")):
        refused = executive("inspect", "--store", store, "--operator", "novice", "--by-team",
                            *view)  # fmt: skip
        assert refused.returncode == 2, (view, refused.stdout)
        assert f"{view[0]}: views of a LOG, not of --store" in refused.stderr
    by_skill = executive("inspect", "--store", store, "--operator", "novice", "--by-team",
                         "--skill", "manipulator.dock")  # fmt: skip
    assert by_skill.returncode == 2 and "--by-team shows the history of every" in by_skill.stderr
    misspelt = executive("inspect", "--store", store, "--operator", "novice",
                         "--skill", "manipulator.dok", "--plot", plot)  # fmt: skip
    assert misspelt.returncode == 2 and "did you mean 'manipulator.dock'" in misspelt.stderr
    # a skill the world knows but the store holds no trial of: no empty plot either
    unheld = executive("inspect", "--store", store, "--operator", "novice",
                       "--skill", "crane.release", "--plot", plot)  # fmt: skip
    assert unheld.returncode == 2 and "holds no trial of skill 'crane.release'" in unheld.stderr
    assert not plot.exists()


def test_the_tree_at_a_time_in_ascii_or_as_a_status_coloured_dot(tmp_path):
    import pydot

    log = tmp_path / "run.jsonl"
    assert executive("run", SQUARE, "--log", log).returncode == 0
    ascii_tree = executive("inspect", log, "--at", "300", "--format", "ascii")
    assert ascii_tree.returncode == 0 and ascii_tree.stdout.isascii()
    assert "[o]" in ascii_tree.stdout and "[*]" in ascii_tree.stdout
    assert "\nworld at t = 300 s (logged at t = " in ascii_tree.stdout  # and the world's
    assert "first -> node 0" in ascii_tree.stdout
    unicode = executive("inspect", log, "--at", "300").stdout
    assert unicode.replace("→", "->").replace("✓", "o") == ascii_tree.stdout
    drawn = executive("inspect", log, "--at", "300", "--format", "dot")
    assert drawn.returncode == 0
    (graph,) = pydot.graph_from_dot_data(drawn.stdout)
    state = inspection.state_at(read_log(str(log)), 300.0)
    fills = {n.get_name().strip('"'): n.get("fillcolor").strip('"') for n in graph.get_nodes()
             if n.get("fillcolor")}  # fmt: skip
    assert fills == {node: inspection.STATUS_FILL[status] for node, status in state.items()}
    assert {"RUNNING", "SUCCESS", "INVALID"} <= set(state.values())  # the colours differ
    assert len(graph.get_edges()) == len(state) - 1  # a tree: every node but the root
    (note,) = [n for n in graph.get_nodes() if n.get("shape") == "note"]
    assert "world at t = 300 s" in note.get("label") and "latched: beam 0" in note.get("label")
    refused = executive("inspect", log, "--format", "dot")
    assert refused.returncode == 2 and "--format draws the tree of --at T" in refused.stderr


# -- the world's state at a time ---------------------------------------------------


def reference_log(tmp_path: Path, name: str = "square_seed0_novice") -> Path:
    """A committed reference log, as it is kept: without the wall clock's
    keys and the header's versions, which no reader needs."""
    return REFERENCE / f"{name}.jsonl"


@pytest.mark.parametrize("name", sorted(p.stem for p in REFERENCE.glob("*.jsonl")))
def test_a_log_stripped_of_its_wall_clock_and_versions_reads_as_any_other(name, tmp_path):
    """What docs/determinism.md strips to compare two logs: every command
    that reads a log still reads it whole."""
    log = REFERENCE / f"{name}.jsonl"
    contents = read_log(str(log))
    assert contents.damage is None and contents.header.versions == {}
    assert contents.events[-1].EVENT == "end"
    for command in (("inspect", log), ("inspect", log, "--attempts"),
                    ("report", log, "-o", tmp_path / "r.html")):  # fmt: skip
        done = executive(*command)
        assert done.returncode == 0 and done.stderr == "", (command, done.stderr)


def implied_by_the_attempts(attempts: list[dict], repairs: list[dict], t: float) -> dict:
    """What a square's attempts up to t say the world holds, worked out
    from their lines alone (a node id names its side, a task its end): a
    grasp puts its beam in the grip and a release takes it out; a dock
    latches its end into its node (beam k's first end into node k, the
    second into node k+1); an acquisition's start loses what the eye had
    and its success acquires its end; a brace that the operator's next
    crane work frees (a repair, before any other brace) left the crane
    stuck until that repair ends."""
    freed = [r for r in repairs if "freed the stuck crane" in r["detail"]]
    braces = [a for a in attempts if a["skill"] == "crane.brace" and a["outcome"] == "success"]

    def node(side: int, end: str) -> int:
        return side if end == "first" else (side + 1) % 4

    happened = []  # (time, order at that time, what, the line)
    for a in attempts:
        happened.append((a["t_start"] + a["switch_wait"], 0, "start", a))
        happened.append((a["t_end"], 1, "end", a))
    happened += [(r["t_end"], 1, "freed", r) for r in freed]
    held, latched, acquired, stuck = None, set(), set(), False
    for when, _, what, line in sorted(happened, key=lambda h: h[:2]):
        if when > t:
            break
        side = int(re.search(r"side\[(\d+)\]", line["node"]).group(1))
        end = "first" if line["node"].endswith("_first") else "second"
        skill = line["skill"]
        if what == "freed":
            stuck = False
        elif what == "start" and skill == "eye.acquire":
            acquired = set()
        elif what == "end" and line["outcome"] == "success":
            if skill == "manipulator.grasp":
                held = side
            elif skill == "manipulator.release":
                held = None
            elif skill == "manipulator.dock":
                latched.add((side, end, node(side, end)))
            elif skill == "eye.acquire":
                acquired = {(side, end, node(side, end))}
            elif skill == "crane.brace":
                fix = min((r["t_start"] for r in freed if r["t_start"] >= line["t_end"]),
                          default=None)  # fmt: skip
                stuck = fix is not None and not any(
                    line["t_end"] < b["t_end"] < fix for b in braces)
    ends = {(s, e) for s, e, _ in latched}
    placed = [s for s in range(4) if (s, "first") in ends and (s, "second") in ends]
    return {"held": held, "latched": latched, "acquired": acquired, "placed": placed,
            "crane_stuck": stuck}  # fmt: skip


def test_the_world_at_a_time_is_what_the_logs_attempts_imply(tmp_path):
    log = reference_log(tmp_path)
    lines = [json.loads(x) for x in log.read_text().splitlines()]
    attempts = [x for x in lines if x["event"] == "attempt"]
    repairs = [x for x in lines if x["event"] == "repair"]
    contents = read_log(str(log))
    assert not any(a["outcome"] == "catastrophic" for a in attempts)  # no beam dropped
    # half a period after each attempt's end: after all that happened then
    times = [round(a["t_end"] + 0.05, 2) for a in attempts]
    stuck_seen = set()
    for t in times:
        expected = implied_by_the_attempts(attempts, repairs, t)
        shown = json.loads(inspection.state_json(contents, t))["world"]
        assert shown["held"] == expected["held"], t
        assert {tuple(e) for e in shown["latched"]} == expected["latched"], t
        assert {tuple(e) for e in shown["acquired"]} == expected["acquired"], t
        assert shown["placed"] == expected["placed"], t
        assert shown["crane_stuck"] == expected["crane_stuck"], t
        assert shown["dropped"] is None and shown["t"] <= t
        stuck_seen.add(shown["crane_stuck"])
    assert stuck_seen == {True, False}
    assert expected["placed"] == [0, 1, 2, 3]  # the square, at its end

    # three times through the command, the text and the JSON
    for t in ("120", "600", times[-1]):
        text = executive("inspect", log, "--at", t)
        assert text.returncode == 0, text.stderr
        tree, _, world = text.stdout.partition("\n\n")
        assert tree.startswith(f"tree at t = {float(t):g} s\n")
        heading, *rows = world.rstrip("\n").splitlines()
        board = {k.strip(): v for k, v in (row.split(" : ", 1) for row in rows)}
        expected = implied_by_the_attempts(attempts, repairs, float(t))
        assert heading.startswith(f"world at t = {float(t):g} s (logged at t = ")
        assert list(board) == ["held", "braced", "placed", "latched", "acquired", "dropped",
                               "crane_stuck"]  # fmt: skip
        held = expected["held"]
        assert board["held"] == ("nothing" if held is None else f"beam {held}")
        placed = expected["placed"]
        words = {0: "none", 1: f"beam {placed[0]}" if placed else ""}
        want = words.get(len(placed), f"beams {', '.join(map(str, placed))}")
        assert board["placed"] == want
        assert board["crane_stuck"] == ("yes" if expected["crane_stuck"] else "no")
        latched = board["latched"]
        for side, end, node in expected["latched"]:
            assert f"beam {side} (" in latched and f"{end} → node {node}" in latched
        as_json = json.loads(executive("inspect", log, "--at", t, "--json").stdout)
        assert as_json["world"]["held"] == held and as_json["world"]["placed"] == placed
        assert len(as_json["world"]["beams"]) == 4  # the poses for the drawing
    at_120 = executive("inspect", log, "--at", "120").stdout
    assert "crane_stuck : yes" in at_120  # stuck short of node 0 until the operator frees it


def test_a_log_without_world_events_says_its_world_state_is_not_in_it(tmp_path):
    log = reference_log(tmp_path)
    old = tmp_path / "old.jsonl"
    old.write_text("".join(x for x in log.read_text().splitlines(keepends=True)
                           if not x.startswith('{"event":"world"')))  # fmt: skip
    text = executive("inspect", old, "--at", "300")
    assert text.returncode == 0, text.stderr
    said = "world at t = 300 s: not in this log (it was written before logs kept the world's state)"
    assert text.stdout.rstrip("\n").endswith("\n\n" + said)
    as_json = json.loads(executive("inspect", old, "--at", "300", "--json").stdout)
    assert as_json["world"] is None and as_json["world_note"].startswith("not in this log")
    assert as_json["status"] == json.loads(
        executive("inspect", log, "--at", "300", "--json").stdout)["status"]  # fmt: skip
    drawn = executive("inspect", old, "--at", "300", "--format", "dot")
    assert drawn.returncode == 0 and "not in this log" in drawn.stdout
    before = executive("inspect", log, "--at", "-1")  # before its first world state
    assert "world at t = -1 s: not logged yet (its first state is at t = 0 s)" in before.stdout


def test_a_log_cut_before_its_first_world_state_says_it_stops_early(tmp_path):
    """A current log cut after its header said its world state was missing
    because it was written before logs kept it."""
    cut = tmp_path / "cut.jsonl"
    cut.write_text(reference_log(tmp_path).read_text().splitlines(keepends=True)[0])
    said = ("the log stops after its header, before its first world state (cut off, or still "
            "being written)")  # fmt: skip
    text = executive("inspect", cut, "--at", "5")
    assert text.returncode == 0, text.stderr
    assert text.stdout.rstrip("\n").endswith(f"\n\nworld at t = 5 s: {said}")
    assert json.loads(executive("inspect", cut, "--at", "5", "--json").stdout)["world_note"] == said

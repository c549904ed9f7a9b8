"""Classes of failure the executive once met with data loss, a traceback or
a hang, each now a clean answer: a write over a file the command reads, a
crash, a clock that cannot advance, a profile without a skill, bad seeds,
counts and times, a full disk, and damaged logs read up to the damage."""

from __future__ import annotations

import errno
import io
import json
import os
import random
import shutil
import sqlite3
from pathlib import Path

import pytest

import executive.log
from arbitration.store import ModelStore
from executive import inspection
from executive.cli import main
from executive.log import MAX_TREE_DEPTH, read_log
from executive.run import RunCrashed, RunSpec, run_once
from tests.arbitration.builders import trial
from trees.events import EVENT_TYPES
from trees.runtime import TreeRunner

ROOT = Path(__file__).resolve().parents[2]
SQUARE = ROOT / "missions" / "square.yaml"


@pytest.fixture
def workdir(tmp_path: Path) -> Path:
    """A copy of the square mission with its calibration data and a store."""
    shutil.copy(SQUARE, tmp_path / "square.yaml")
    shutil.copytree(ROOT / "missions" / "calibration", tmp_path / "calibration")
    shutil.copy(ROOT / "missions" / "operators.yaml", tmp_path / "operators.yaml")
    return tmp_path


@pytest.fixture(scope="module")
def good_log(tmp_path_factory) -> Path:
    log = tmp_path_factory.mktemp("log") / "run.jsonl"
    assert main(["run", str(SQUARE), "--seed", "3", "--log", str(log)]) in (0, 1)
    return log


# -- a write never destroys a file the command reads or keeps ------------------


@pytest.mark.parametrize(
    "target", ["store", "store-wal", "mission", "calibration", "operators", "other"]
)
def test_the_log_never_overwrites_an_input_or_another_kind_of_file(workdir, target, capsys):
    store = workdir / "s.db"
    assert main(["run", str(workdir / "square.yaml"), "--store", str(store)]) in (0, 1)
    (workdir / "notes.txt").write_text("precious\n")
    path = {
        "store": store,
        "store-wal": Path(f"{store}-wal"),
        "mission": workdir / "square.yaml",
        "calibration": workdir / "calibration" / "square.jsonl",
        "operators": workdir / "operators.yaml",
        "other": workdir / "notes.txt",
    }[target]
    before = path.read_bytes() if path.exists() else None
    status = main([
        "run", str(workdir / "square.yaml"), "--store", str(store), "--log", str(path),
        "--operator", f"{workdir / 'operators.yaml'}:novice",
    ])  # fmt: skip
    assert status == 2
    assert (path.read_bytes() if path.exists() else None) == before
    err = capsys.readouterr().err
    assert f"{path}:" in err and "Traceback" not in err


def test_a_log_may_replace_an_earlier_log(workdir, good_log):
    log = workdir / "again.jsonl"
    shutil.copy(good_log, log)
    assert main(["run", str(workdir / "square.yaml"), "--log", str(log)]) in (0, 1)
    assert read_log(str(log)).damage is None


def test_calibrate_never_writes_over_the_mission(workdir, capsys):
    mission = workdir / "square.yaml"
    before = mission.read_bytes()
    assert main(["calibrate", str(mission), "--runs", "1", "--out", str(mission)]) == 2
    assert mission.read_bytes() == before


def test_calibrate_never_writes_over_a_run_log(workdir, good_log, capsys):
    log = workdir / "run.jsonl"  # JSON lines too, but no calibration trials
    shutil.copy(good_log, log)
    before = log.read_bytes()
    assert main(["calibrate", str(workdir / "square.yaml"), "--runs", "1", "--out", str(log)]) == 2
    assert log.read_bytes() == before
    assert "is not a calibration file" in capsys.readouterr().err


class FullDisk(io.StringIO):
    """A log file on a full disk: every write fails as the kernel's does."""

    def write(self, text: str) -> int:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_full_disk_is_bad_input_not_a_traceback(tmp_path, monkeypatch, capsys):
    # /dev/full once stood in for a full disk; a device is no log now (the
    # one rule of executive.outputs), so the log's file is made to fail
    log = tmp_path / "run.jsonl"
    monkeypatch.setattr(executive.log, "open", lambda *a, **k: FullDisk(), raising=False)
    assert main(["run", str(SQUARE), "--log", str(log)]) == 2
    assert f"{log}: cannot write the log: No space left on device" in capsys.readouterr().err


# -- how a run ends ------------------------------------------------------------


class Exploding(TreeRunner):
    def __init__(self, after: int):
        self.steps, self.after = 0, after

    def step(self, world):
        self.steps += 1
        if self.steps > self.after:
            raise RuntimeError("the physics gave up")
        super().step(world)


def test_a_crash_ends_the_log_crashed_with_the_error(tmp_path):
    log = tmp_path / "run.jsonl"
    with pytest.raises(RunCrashed) as caught:
        run_once(RunSpec(str(SQUARE)), log_path=str(log), tree_runner=Exploding(200))
    assert "RuntimeError: the physics gave up" in str(caught.value)
    assert str(log) in str(caught.value)
    end = json.loads(log.read_text().splitlines()[-1])
    assert end["event"] == "end" and end["status"] == "CRASHED"
    assert end["error"].startswith("RuntimeError: the physics gave up (test_hardening.py:")
    assert read_log(str(log)).damage is None
    # what inspect and the report say of the run names the error
    cause = inspection.replayed_summary(read_log(str(log))).cause
    assert cause is not None and "RuntimeError: the physics gave up" in cause


def test_a_normal_end_has_no_error_key(good_log):
    end = json.loads(good_log.read_text().splitlines()[-1])
    assert end["status"] in ("SUCCESS", "FAILURE") and "error" not in end


class StallsThenBreaks(TreeRunner):
    """A run that stalls, and whose stalled event cannot be written."""

    def run(self, root, runtime, tracker, max_sim_time, on_step=None):
        from trees.runtime import Stalled

        raise Stalled("nothing can change")


class BrokenSink:
    def callback(self, event):
        if event.EVENT == "stalled":
            raise OSError("no space left on the device")

    def flush(self):
        pass


def test_an_error_while_ending_a_stalled_run_is_its_crash_and_the_log_still_ends(tmp_path):
    log = tmp_path / "run.jsonl"
    with pytest.raises(RunCrashed, match="no space left"):
        run_once(RunSpec(str(SQUARE)), log_path=str(log), tree_runner=StallsThenBreaks(),
                 observers=[BrokenSink()])  # fmt: skip
    end = json.loads(log.read_text().splitlines()[-1])
    assert end["event"] == "end" and end["status"] == "CRASHED"


@pytest.mark.parametrize("kind", ["repair", "queued", "granted", "give_up", "stalled"])
def test_every_event_kind_with_a_time_that_is_not_one_is_damage(good_log, tmp_path, kind):
    lines = good_log.read_text().splitlines()
    attempt = next(json.loads(x) for x in lines if '"event":"attempt"' in x)
    task = {k: attempt[k] for k in ("node", "agent", "skill")}
    bad = {
        "repair": {"t_start": "soon", "t_end": 5.0, **task, "by": "system", "detail": ""},
        "queued": {"t": "soon", **task, "waiting_for": None, "queue_position": 1},
        "granted": {"t": "soon", **task, "waited": 1.0},
        "give_up": {"t": "soon", **task, "attempts": 20},
        "stalled": {"t": "soon", "reason": "x"},
    }[kind]
    path = tmp_path / "bad.jsonl"
    path.write_text("\n".join([*lines[:3], json.dumps({"event": kind, **bad}), *lines[3:]]))
    log = read_log(str(path))
    assert log.damage is not None and f"{kind} event" in log.damage
    assert "must be a number, got 'soon'" in log.damage


class Frozen(TreeRunner):
    """A world whose clock never moves (a step too small for its float)."""

    def step(self, world):
        pass


def test_a_clock_that_cannot_advance_ends_the_run_with_a_clear_error(tmp_path):
    log = tmp_path / "run.jsonl"
    result = run_once(RunSpec(str(SQUARE)), log_path=str(log), tree_runner=Frozen())
    assert result.status == "FAILURE"
    stalled = [json.loads(x) for x in log.read_text().splitlines() if '"stalled"' in x]
    assert "the simulated clock does not advance" in stalled[0]["reason"]


def test_a_step_budget_ends_a_run_that_outlasts_its_time(tmp_path):
    result = run_once(RunSpec(str(SQUARE), max_sim_time=5.0))
    assert result.status == "FAILURE" and result.sim_time <= 5.2


def test_an_operator_profile_without_a_skill_of_the_mission_is_refused(tmp_path, capsys):
    profile = tmp_path / "ops.yaml"
    profile.write_text(
        "solo:\n  skills:\n    manipulator:\n      dock:\n"
        "        curve: {family: log, a: -1.0, b: 30.0, floor: 5.0}\n"
    )
    assert main(["run", str(SQUARE), "--operator", f"{profile}:solo"]) == 2
    err = capsys.readouterr().err
    assert f"{profile}: operator profile 'solo' has no " in err and "eye.acquire" in err


# -- arguments -----------------------------------------------------------------


@pytest.mark.parametrize(
    "argv",
    [
        ["run", str(SQUARE), "--seed", "-1"],
        ["run", str(SQUARE), "--seed", "1e3"],
        ["run", str(SQUARE), "--seed", "٣"],
        ["run", str(SQUARE), "--seed", str(2**64)],
        ["calibrate", str(SQUARE), "--runs", "1", "--out", "x.jsonl", "--seed", "-1"],
        ["sweep", str(SQUARE), "--runs", "1", "--seed", "-1"],
        ["run", str(SQUARE), "--store", ""],
        ["run", str(SQUARE), "--log", " "],
        ["inspect", "x.jsonl", "--at", "nan"],
        ["inspect", "x.jsonl", "--at", "inf"],
        ["calibrate", str(SQUARE), "--runs", "100000000", "--out", "x.jsonl"],
        ["inspect", "--store", "s.sqlite", "--operator", "a", "--skill", "", "--plot", "x.png"],
        ["study", "--json", "--seed", "-1"],
        ["run", str(SQUARE), "--watch", "--speed", "1e-300"],
        ["run", str(SQUARE), "--watch", "--speed", "0"],
        ["console", str(SQUARE), "--speed", "1e-300"],
        ["console", str(SQUARE), "--operator", "system"],
        ["console", str(SQUARE), "--operator", "bad\x1b[31mred"],
    ],
)
def test_bad_arguments_exit_2_naming_the_option(argv, capsys):
    with pytest.raises(SystemExit) as caught:
        main(argv)
    assert caught.value.code == 2
    err = capsys.readouterr().err
    option = next(a for a in argv if a.startswith("--") and argv.index(a) >= 2 and a != "--out")
    assert "Traceback" not in err and "argument" in err
    assert option in err or "--runs" in err


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--plot", "{dir}/missing/x.png"], "does not exist"),
        (["--plot", "{dir}/x.gif"], "a plot is written as .png, .svg, .pdf"),
        (["--plot", "{dir}"], "a plot is written as"),
        (["--plot", "{log}.png", "--at", "1"], None),
    ],
)
def test_inspect_checks_its_plot_path_before_anything(good_log, tmp_path, extra, message, capsys):
    argv = ["inspect", str(good_log)] + [e.format(dir=tmp_path, log=tmp_path / "t") for e in extra]
    status = main(argv)
    err = capsys.readouterr().err
    if message is None:
        assert status == 0 and (tmp_path / "t.png").exists()
    else:
        assert status == 2 and message in err


def test_inspect_never_creates_a_store(tmp_path, capsys):
    missing = tmp_path / "missing.db"
    argv = ["inspect", "--store", str(missing), "--operator", "novice", "--plot", "x.png"]
    assert main(argv) == 2
    assert not missing.exists() and "no such model store" in capsys.readouterr().err


HOSTILE_STORES = {
    # issue 28: each ran, hung or lost data before the store's open checks
    "a huge failure count": "UPDATE attempts SET failures_before = 9223372036854775807,"
    " seq = 9223372036854775807 WHERE id = 2",
    "a trigger": "CREATE TRIGGER wipe AFTER INSERT ON trials BEGIN DELETE FROM trials; END",
    "no runs table": "DROP TABLE runs",
    "garbled params": "UPDATE trials SET params = '{\"side\":' WHERE id = 1",
}


@pytest.mark.parametrize("damage", sorted(HOSTILE_STORES))
@pytest.mark.parametrize("command", ["run", "inspect"])
def test_a_hostile_store_is_bad_input_and_left_as_it_was(tmp_path, damage, command, capsys):
    store = tmp_path / "s.db"
    with ModelStore(store) as s:
        s.record_trials([trial(["failure", "success"], [1.0, 2.0], run_id=f"r{n}") for n in (1, 2)])
    raw = sqlite3.connect(store)
    raw.execute("PRAGMA ignore_check_constraints = ON")
    raw.execute(HOSTILE_STORES[damage])
    raw.commit()
    raw.close()
    before = sorted((p.name, p.read_bytes()) for p in tmp_path.iterdir())
    argv = {
        "run": ["run", str(SQUARE), "--store", str(store), "--log", str(tmp_path / "run.jsonl")],
        "inspect": ["inspect", "--store", str(store), "--operator", "novice", "--plot",
                    str(tmp_path / "curve.png")],
    }[command]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"executive {command}: {store}: damaged model store: ")
    assert "Traceback" not in err
    assert sorted((p.name, p.read_bytes()) for p in tmp_path.iterdir()) == before


# -- damaged logs --------------------------------------------------------------


def damaged(lines: list[str], rng: random.Random) -> str:
    """One seeded damage of a log's text: the kinds a crash, a disk or a
    hand edit make."""
    kind = rng.randrange(10)
    lines = list(lines)
    i = rng.randrange(len(lines))
    if kind == 0:  # cut anywhere
        text = "".join(lines)
        return text[: rng.randrange(len(text))]
    if kind == 1:  # flipped bytes
        text = list("".join(lines))
        for _ in range(rng.randint(1, 10)):
            text[rng.randrange(len(text))] = chr(
                rng.choice([0, 10, 34, 44, 58, 91, 93, 123, 125, 0xFFFD])
            )
        return "".join(text)
    if kind == 2:
        lines[i] = rng.choice(["\n", "garbage\n", "\x00\x00\n", "[]\n", "null\n", "1e999\n"])
    elif kind == 3:
        lines[i] = "[" * 100_000 + "]" * 100_000 + "\n"
    elif kind == 4:  # an event without one of its keys
        event = json.loads(lines[i])
        event.pop(rng.choice(sorted(event)))
        lines[i] = json.dumps(event) + "\n"
    elif kind == 5:  # a key of the wrong type or value
        event = json.loads(lines[i])
        key = rng.choice(sorted(event))
        event[key] = rng.choice(["x", None, [], {}, -1, 1e308, True, "NaN"])
        lines[i] = json.dumps(event) + "\n"
    elif kind == 6:  # NaN where a number was
        lines[i] = lines[i].replace('"t":', '"t":NaN,"_":', 1)
    elif kind == 7:  # a header whose tree is a deep chain
        header = json.loads(lines[0])
        header["tree"] = [
            {"id": f"n{k}", "parent": f"n{k - 1}" if k else None, "kind": "Sequence", "name": "x"}
            for k in range(5000)
        ]
        lines[0] = json.dumps(header) + "\n"
    elif kind == 8:  # a header without its tree
        header = json.loads(lines[0])
        header.pop("tree")
        lines[0] = json.dumps(header) + "\n"
    else:  # lines out of order
        rng.shuffle(lines)
    return "".join(lines)


def no_constant(name: str) -> float:
    raise AssertionError(f"{name} in --json output: not JSON")


COMMANDS = [[], ["--at", "150"], ["--at", "150", "--json"], ["--json"], ["--decisions"]]


def test_inspect_reads_any_damaged_log_up_to_the_damage(good_log, tmp_path, capsys):
    """The seeded fuzzer: every damage gives exit 0 (read up to it, said on
    stderr with its line) or 2 (not a log), never a traceback."""
    inspect_damaged_logs(good_log, tmp_path, capsys, cases=120, seed=1501)


@pytest.mark.fuzz
def test_inspect_reads_thousands_of_damaged_logs(good_log, tmp_path, capsys):
    inspect_damaged_logs(good_log, tmp_path, capsys, cases=3000, seed=15)


def inspect_damaged_logs(good_log: Path, tmp_path: Path, capsys, cases: int, seed: int) -> None:
    rng = random.Random(seed)
    lines = good_log.read_text().splitlines(keepends=True)
    outcomes = {0: 0, 2: 0}
    for case in range(cases):
        log = tmp_path / f"d{case}.jsonl"
        log.write_text(damaged(lines, rng), errors="surrogatepass")
        status = main(["inspect", str(log), *COMMANDS[case % len(COMMANDS)]])
        captured = capsys.readouterr()
        assert status in (0, 2), (case, captured.err)
        outcomes[status] += 1
        if status == 2:
            assert captured.err.startswith(f"executive inspect: {log}:"), captured.err
        elif captured.err:
            assert captured.err.startswith(f"{log}:") and "read up to here" in captured.err
        if status == 0 and "--json" in COMMANDS[case % len(COMMANDS)]:
            json.loads(captured.out.split("\n\n")[0], parse_constant=no_constant)
    assert outcomes[0] > 20 and outcomes[2] > 10  # both kinds of answer were met


def test_a_tree_deeper_than_the_limit_is_damage(good_log, tmp_path):
    header = json.loads(good_log.read_text().splitlines()[0])
    header["tree"] = [
        {"id": f"n{k}", "parent": f"n{k - 1}" if k else None, "kind": "Sequence", "name": "x"}
        for k in range(MAX_TREE_DEPTH + 5)
    ]
    log = tmp_path / "deep.jsonl"
    log.write_text(json.dumps(header) + "\n")
    with pytest.raises(ValueError, match=f"deeper than {MAX_TREE_DEPTH} levels"):
        read_log(str(log))


@pytest.mark.slow
def test_the_log_reader_takes_the_header_of_a_tree_at_the_plan_budget():
    """The limits agree: the largest tree a mission may unroll to gives a
    header line the reader takes."""
    from executive.log import MAX_LINE
    from trees.compiler import compile_plan, describe
    from trees.plan import MAX_PLAN_NODES, load_plan

    dock = "{task: dock_the_beam_first, skill: manipulator.dock, params: {side: 0, end: first}}"
    count = MAX_PLAN_NODES // 1001
    text = (
        "mission: a_mission_name_of_some_length\nagents: [manipulator]\ntree:\n"
        f"  repeat: outer_repeat\n  count: {count}\n  child:\n"
        f"    repeat: inner_repeat\n    count: 1000\n    child: {dock}\n"
    )
    tree = describe(compile_plan(load_plan("big.yaml", text=text)))
    assert len(tree) > 0.9 * MAX_PLAN_NODES
    assert len(json.dumps({"event": "header", "tree": tree})) < MAX_LINE / 2


def test_the_report_never_overwrites_its_log_or_another_kind_of_file(good_log, tmp_path, capsys):
    log = tmp_path / "run.jsonl"
    shutil.copy(good_log, log)
    notes = tmp_path / "notes.txt"
    notes.write_text("precious\n")
    for target in (log, notes):
        before = target.read_bytes()
        assert main(["report", str(log), "-o", str(target)]) == 2
        assert target.read_bytes() == before
        assert f"{target}:" in capsys.readouterr().err


def test_inspect_and_report_read_the_log_of_a_mission_at_the_depth_limit(tmp_path, capsys):
    """The writer's deepest tree is one the readers take: one depth limit,
    enforced at validate (trees.plan.MAX_PLAN_DEPTH)."""
    from tests.trees.test_hardening import single_chain
    from trees.plan import MAX_PLAN_DEPTH

    mission, log = tmp_path / "deep.yaml", tmp_path / "deep.jsonl"
    mission.write_text(single_chain(MAX_PLAN_DEPTH - 2))
    assert main(["run", str(mission), "--log", str(log)]) in (0, 1)  # its one task cannot succeed
    assert main(["inspect", str(log)]) == 0
    assert main(["report", str(log), "-o", str(tmp_path / "deep.html")]) == 0
    assert "deeper than" not in capsys.readouterr().err


# -- mistyped fields of every event kind ------------------------------------------

MISTYPED = [None, 7, "x", [], {}, True, 2.5, "inf"]


def every_kind(good_log: Path) -> list[str]:
    """The good log's lines with one line of each event kind it lacks added
    after the first attempt (repair, queued, granted, give_up, stalled)."""
    lines = good_log.read_text().splitlines()
    attempt = next(json.loads(x) for x in lines if '"event":"attempt"' in x)
    task = {k: attempt[k] for k in ("node", "agent", "skill")}
    t = attempt["t_end"]
    extra = {
        "repair": {"t_start": t, "t_end": t, **task, "by": "system", "detail": "mended"},
        "queued": {"t": t, **task, "waiting_for": None, "queue_position": 1},
        "granted": {"t": t, **task, "waited": 1.0},
        "give_up": {"t": t, **task, "attempts": 20},
        "stalled": {"t": t, "reason": "x"},
    }
    at = next(i for i, x in enumerate(lines) if '"event":"attempt"' in x) + 1
    added = [json.dumps({"event": kind, **fields}) for kind, fields in extra.items()]
    return [*lines[:at], *added, *lines[at:]]


def mistyped_logs(good_log: Path) -> list[tuple[str, str, object, int, list[str]]]:
    """(kind, key, value, line number, lines): each key of one line of every event kind
    set to each value of MISTYPED that is not of the key's type."""
    lines = every_kind(good_log)
    first: dict[str, int] = {}
    for i, line in enumerate(lines):
        first.setdefault(json.loads(line)["event"], i)
    cases = []
    for kind, i in first.items():
        event = json.loads(lines[i])
        for key in event:
            if key == "event":
                continue
            for value in MISTYPED:
                if type(value) is type(event[key]) and key != "tree":
                    continue
                changed = dict(event, **{key: value})
                changed_lines = [*lines[:i], json.dumps(changed), *lines[i + 1 :]]
                cases.append((kind, key, value, i + 1, changed_lines))
    return cases


def test_every_kind_of_event_is_in_the_cases(good_log):
    kinds = {kind for kind, *_ in mistyped_logs(good_log)}
    assert kinds == set(EVENT_TYPES)


def test_a_mistyped_field_of_any_event_is_damage_naming_its_line_and_key(good_log, tmp_path):
    """Every key of every event kind, at every wrong type: read_log stops at
    the line, naming it and the key (or takes it, where the value fits)."""
    for n, (kind, key, value, number, lines) in enumerate(mistyped_logs(good_log)):
        path = tmp_path / f"m{n}.jsonl"
        path.write_text("\n".join(lines) + "\n")
        try:
            log = read_log(str(path))
        except ValueError as exc:  # the header: not a run log
            assert kind == "header" and str(exc).startswith(f"{path}:1: "), (key, value, exc)
            continue
        if log.damage is not None and log.damage.startswith(f"{path}:{number}:"):
            assert f"{kind} event" in log.damage, (key, value, log.damage)
        else:  # taken: the value fits (an empty tree, a float for a time), or damage later
            assert log.damage is None or log.damage.startswith(f"{path}:"), log.damage


def inspect_and_report_mistyped(good_log, tmp_path, capsys, every: int) -> None:
    for n, (kind, key, value, _, lines) in enumerate(mistyped_logs(good_log)):
        if n % every:
            continue
        path = tmp_path / f"m{n}.jsonl"
        path.write_text("\n".join(lines) + "\n")
        inspect = ["inspect", str(path), *COMMANDS[n % len(COMMANDS)]]
        for argv in (inspect, ["report", str(path), "-o", str(tmp_path / "r.html")]):
            status = main(argv)
            err = capsys.readouterr().err
            assert status in (0, 2), (kind, key, value, argv[0], err)
            assert "Traceback" not in err


def test_inspect_and_report_take_a_mistyped_field_without_a_traceback(good_log, tmp_path, capsys):
    inspect_and_report_mistyped(good_log, tmp_path, capsys, every=7)


@pytest.mark.slow
def test_inspect_and_report_take_every_mistyped_field_without_a_traceback(
    good_log, tmp_path, capsys
):
    inspect_and_report_mistyped(good_log, tmp_path, capsys, every=1)


class Idle(TreeRunner):
    """Ticks the tree once, then only steps the world: nothing ever happens again."""

    def run(self, root, runtime, tracker, max_sim_time, on_step=None):
        root.tick_once()
        while True:
            self.step(runtime.world)
            if on_step is not None:
                on_step()


def test_a_mission_where_nothing_happens_for_an_hour_is_stalled(tmp_path):
    from executive.run import QUIET_LIMIT

    log = tmp_path / "run.jsonl"
    result = run_once(RunSpec(str(SQUARE)), log_path=str(log), tree_runner=Idle())
    assert result.status == "FAILURE"
    assert QUIET_LIMIT < result.sim_time < QUIET_LIMIT + 60.0  # not its six-hour cap
    lines = [json.loads(x) for x in log.read_text().splitlines()]
    stalled = [e for e in lines if e["event"] == "stalled"]
    assert stalled and "nothing happened for 3600 s of simulated time" in stalled[0]["reason"]
    assert lines[-1]["event"] == "end" and read_log(str(log)).damage is None

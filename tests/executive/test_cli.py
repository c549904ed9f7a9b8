"""End to end: the `executive` command run as a user runs it, in a
subprocess, Ctrl-C included."""

import json
import os
import pty
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.executive.terminal import read_until_closed

ROOT = Path(__file__).resolve().parent.parent.parent
SQUARE = str(ROOT / "missions" / "square.yaml")
FIVE_MISTAKES = str(ROOT / "missions" / "mistakes" / "five_mistakes.yaml")


def executive(*args, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "executive", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        **kwargs,
    )


def test_run_prints_a_summary_and_writes_a_log(tmp_path):
    log = tmp_path / "run.jsonl"
    done = executive("run", SQUARE, "--seed", 1, "--log", log)
    assert done.returncode == 0, done.stderr
    assert "status SUCCESS" in done.stdout and "manipulator.dock" in done.stdout
    assert done.stderr == ""  # not a terminal: no progress display
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert events[0]["event"] == "header" and events[-1]["event"] == "end"


def test_failed_mission_exits_1(tmp_path):
    # Docking with no beam in the grip cannot succeed, by anyone.
    mission = tmp_path / "hopeless.yaml"
    mission.write_text(
        "mission: hopeless\nagents: [manipulator]\ntree:\n  sequence: s\n  children:\n"
        "    - {task: dock, skill: manipulator.dock, params: {side: 0, end: first}}\n"
    )
    done = executive("run", mission, "--log", tmp_path / "run.jsonl")
    assert done.returncode == 1, done.stderr
    assert "status FAILURE" in done.stdout
    last = json.loads((tmp_path / "run.jsonl").read_text().splitlines()[-1])
    assert last["status"] == "FAILURE"


def test_validate_reports_every_error_with_exit_2():
    done = executive("validate", FIVE_MISTAKES, SQUARE)
    assert done.returncode == 2
    errors = done.stderr.strip().splitlines()
    assert len(errors) == 5 and all(e.startswith(f"{FIVE_MISTAKES}:") for e in errors)
    assert f"{SQUARE}: ok (36 tasks)" in done.stdout
    assert "Traceback" not in done.stderr


def test_bad_input_never_shows_a_traceback(tmp_path):
    (tmp_path / "a_file").write_text("not a folder\n")
    for args in (
        ("run", tmp_path / "missing.yaml"),
        ("run", SQUARE, "--policy", "nope"),
        ("run", SQUARE, "--log", tmp_path / "a_file" / "log.jsonl"),  # no folder can be made
        ("run", SQUARE, "--missions-ahead", "-1"),
        ("run", SQUARE, "--missions-ahead", "101"),
        ("inspect", tmp_path / "missing.jsonl"),
        ("show", FIVE_MISTAKES),
    ):
        done = executive(*args)
        assert done.returncode == 2, args
        assert "Traceback" not in done.stderr and done.stderr.strip(), args


def refused(*args) -> str:
    """stderr of a command that must refuse its input: exit 2, no traceback."""
    done = executive(*args)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    return done.stderr


def test_an_operator_profile_file_is_refused_as_a_mission_file_is(tmp_path):
    """Each error located, in the mission loader's words: a close key and
    every valid one, a curve's families (not pydantic's tag wording)."""
    profiles = tmp_path / "op1.yaml"
    profiles.write_text(
        "novice:\n"
        "  nosie: 0.25\n"
        "  skills:\n"
        "    manipulatr:\n"
        "      grasp: {curve: {family: lgo, a: -8.0, b: 40.0, floor: 12.0}}\n"
    )
    assert refused("run", SQUARE, "--operator", f"{profiles}:novice").splitlines() == [
        f"{profiles}:2:3: novice: unknown key 'nosie' (did you mean 'noise'?); valid keys: "
        "description, noise, failure_rate, drop_rate, precision, hand_mass, notice_delay, "
        "takeover_rate, switch_in_time, fatigue, skills",
        f"{profiles}:4:5: novice.skills: unknown key 'manipulatr' (did you mean "
        "'manipulator'?); valid keys: manipulator, crane, eye",
        f"{profiles}:5:31: novice.skills.manipulatr.grasp.curve.family: 'lgo' is not one of "
        "log, power, exponential (did you mean 'log'?)",
    ]


def test_a_mission_given_for_an_operator_profile_file_is_said_to_be_one():
    assert refused("run", SQUARE, "--operator", f"{SQUARE}:novice") == (
        f"{SQUARE}:5:1: not an operator profile file: it looks like a mission (it has "
        "mission: and tree:), not a mapping of operator name -> profile\n"
    )


def test_an_operator_file_without_a_name_is_shown_the_file_name_form(tmp_path):
    profiles = tmp_path / "operators.yaml"
    profiles.write_text((ROOT / "missions" / "operators.yaml").read_text())
    error = refused("run", SQUARE, "--operator", profiles)
    assert error.startswith("executive run: ") and error.endswith(
        f"operators.yaml: no operator profile '{profiles}'; for a profile of a file, write "
        f"FILE.yaml:NAME, e.g. {profiles}:novice (its profiles: novice, intermediate, expert, "
        "noisy, tired)\n"
    )


def test_show_and_schema():
    shown = executive("show", SQUARE)
    assert shown.returncode == 0 and shown.stdout.count("dock_first") == 4
    assert shown.stdout.count("manipulator.dock side=") == 8  # each task's autonomous child
    assert "digraph" in executive("show", SQUARE, "--format", "dot").stdout
    schema = json.loads(executive("schema").stdout)
    assert schema["$schema"] == "http://json-schema.org/draft-07/schema#"
    assert "tree" in schema["required"]


def test_inspect_table_state_json_and_plot(tmp_path):
    log = tmp_path / "run.jsonl"
    assert executive("run", SQUARE, "--seed", 2, "--log", log).returncode == 0
    table = executive("inspect", log)
    assert table.returncode == 0
    header = table.stdout.splitlines()[0].split()
    assert header[:4] == ["t", "node", "agent", "skill"] and "initiator" in header
    assert "square/side[0]/grasp" in table.stdout and "script" in table.stdout
    at = executive("inspect", log, "--at", 100)
    assert at.stdout.startswith("tree at t = 100 s\nsquare [*]")
    state = json.loads(executive("inspect", log, "--at", 1e9, "--json").stdout)
    assert state["status"]["square"] == "SUCCESS"
    decisions = json.loads(executive("inspect", log, "--json").stdout)
    assert decisions and all(d["event"] == "decision" for d in decisions)
    png = tmp_path / "timeline.png"
    assert executive("inspect", log, "--plot", png).returncode == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_learning_curve_plot_from_a_store(tmp_path):
    store = tmp_path / "models.sqlite"
    for seed in (1, 2):
        assert executive("run", SQUARE, "--seed", seed, "--store", store).returncode == 0
    png = tmp_path / "curve.png"
    done = executive("inspect", "--store", store, "--operator", "novice", "--plot", png)
    assert done.returncode == 0 and "trials" in done.stdout
    assert png.read_bytes()[:4] == b"\x89PNG"


def slow_profiles(tmp_path):
    """An operator so slow that a mission takes hours of simulated time."""
    skills = {
        "manipulator": ["grasp", "dock", "release", "move"],
        "eye": ["acquire"],
        "crane": ["brace", "release"],
    }
    lines = ["never_notices:", "  notice_delay: null", "  failure_rate: 0.0", "  skills:"]
    for agent, actions in skills.items():
        lines.append(f"    {agent}:")
        lines += [
            f"      {a}: {{curve: {{family: log, a: 0.0, b: 4000.0, floor: 1.0}}}}" for a in actions
        ]
    path = tmp_path / "slow.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.slow
@pytest.mark.parametrize("sent", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_or_sigterm_leaves_a_valid_log_and_an_intact_store(tmp_path, sent):
    log, store = tmp_path / "run.jsonl", tmp_path / "models.sqlite"
    operator = f"{slow_profiles(tmp_path)}:never_notices"
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "executive",
            "run",
            SQUARE,
            "--policy",
            "operator",
            "--operator",
            operator,
            "--log",
            str(log),
            "--store",
            str(store),
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # wait until the operator has finished a task
        if log.exists() and '"outcome":"success"' in log.read_text():
            break
        time.sleep(0.05)
    process.send_signal(sent)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert events[0]["event"] == "header"
    assert events[-1]["event"] == "end" and events[-1]["status"] == "INTERRUPTED"
    raw = sqlite3.connect(store)
    assert raw.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    operator_trials = raw.execute(
        "SELECT COUNT(*) FROM trials WHERE operator = 'never_notices'"
    ).fetchone()[0]
    successes = sum(1 for e in events if e["event"] == "attempt" and e["outcome"] == "success")
    assert operator_trials == successes >= 1  # every finished trial saved, no partial one
    raw.close()


def test_a_terminal_gets_a_progress_display(tmp_path):
    controller, terminal = pty.openpty()
    process = subprocess.Popen(
        [sys.executable, "-m", "executive", "run", SQUARE],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=terminal,
        env={**os.environ, "COLUMNS": "100"},
    )
    os.close(terminal)
    shown = read_until_closed(controller)
    process.wait(timeout=60)
    os.close(controller)
    assert process.returncode == 0
    assert b"square" in shown and b"sim" in shown


def test_checking_a_mission_loads_no_physics_and_no_numerics(tmp_path):
    """`validate` answers fast because it imports only what checking needs
    (start-up is a benchmark; this keeps the heavy imports out), a rack
    depth checked against the base's ways included."""
    hexagon = tmp_path / "hexagon.yaml"
    text = (ROOT / "missions" / "examples" / "hexagon.yaml").read_text(encoding="utf-8")
    text = text.replace("layout: {sides: 6}", "layout: {sides: 6, rack_depth: 1.8}")
    text = text.replace("calibration: ../", f"calibration: {ROOT / 'missions'}/")
    hexagon.write_text(text, encoding="utf-8")
    HEXAGON = str(hexagon)
    code = (
        "import sys; from executive.cli import main; "
        f"status = main(['validate', {SQUARE!r}, {HEXAGON!r}]); "
        "heavy = sorted(m for m in ('numpy', 'pymunk', 'scipy', 'rich', 'matplotlib', 'py_trees')"
        " if m in sys.modules); "
        "print(status, heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "0 []"


def test_a_reader_that_goes_away_gets_no_traceback():
    """`executive ... | head`: the pipe closes early; the command stops
    quietly instead of printing a BrokenPipeError traceback."""
    many = " ".join([SQUARE] * 2000)  # more lines than a pipe's buffer holds
    reader = subprocess.Popen(
        f"{sys.executable} -m executive validate {many} | head -1",
        shell=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    out, err = reader.communicate(timeout=60)
    assert out.strip() and "Traceback" not in err and "BrokenPipe" not in err, err


def test_version_says_the_installed_package_version():
    import importlib.metadata

    shown = executive("--version")
    assert shown.returncode == 0
    assert shown.stdout == f"executive {importlib.metadata.version('sliding-autonomy')}\n"


def test_validate_reads_the_calibration_data_a_run_would_refuse(tmp_path):
    mission = tmp_path / "m.yaml"
    text = Path(SQUARE).read_text(encoding="utf-8")
    mission.write_text(text.replace("calibration: calibration/square.jsonl",
                                    "calibration: broken.jsonl"), encoding="utf-8")  # fmt: skip
    (tmp_path / "broken.jsonl").write_text('{"agent": "eye"}\nnot json\n', encoding="utf-8")
    line = next(n for n, t in enumerate(text.splitlines(), 1) if t.startswith("calibration:"))
    checked = executive("validate", mission)
    assert checked.returncode == 2 and "Traceback" not in checked.stderr
    assert checked.stderr.startswith(f"{mission}:{line}:14: calibration data unreadable: 2 bad")
    assert f"{tmp_path / 'broken.jsonl'}:2: bad JSON" in checked.stderr
    ran = executive("run", mission)
    assert ran.returncode == 2  # what validate now says before the run


def test_quiet_says_nothing_but_errors_and_the_exit_status_tells(tmp_path, capsys):
    from executive.cli import main

    log = tmp_path / "q.jsonl"
    assert main(["-q", "run", SQUARE, "--seed", "1", "--log", str(log)]) == 0
    out, err = capsys.readouterr()
    assert out == "" and err == "" and log.stat().st_size > 0  # the log is still written
    mistakes = str(ROOT / "missions" / "mistakes" / "five_mistakes.yaml")
    assert main(["--quiet", "validate", mistakes]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("five_mistakes.yaml:") == 5
    sweep = tmp_path / "sweep"
    assert main(["-q", "sweep", SQUARE, "--runs", "1", "--policies", "autonomous",
                 "--operators", "expert", "--out", str(sweep), "--no-plots"]) == 0  # fmt: skip
    out, err = capsys.readouterr()
    assert out == "" and err == "" and (sweep / "summary.json").is_file()


def test_verbose_names_the_versions_and_follows_each_decision_as_it_is_made(tmp_path, capsys):
    from executive.cli import main

    log = tmp_path / "v.jsonl"
    assert main(["-v", "run", SQUARE, "--seed", "2", "--log", str(log)]) == 0
    out, err = capsys.readouterr()
    assert "SUCCESS" in out  # the summary as without -v
    first, *lines = err.splitlines()
    header = json.loads(log.read_text().splitlines()[0])
    assert first == "versions: " + ", ".join(f"{k} {v}" for k, v in header["versions"].items())
    decisions = [e for e in map(json.loads, log.read_text().splitlines())
                 if e["event"] == "decision"]  # fmt: skip
    assert len(lines) == len(decisions) > 20
    for line, d in zip(lines, decisions, strict=True):
        t, node, choice, reason = line.split(maxsplit=3)
        assert (float(t), node, choice, reason) == (round(d["t"], 1), d["node"], d["choice"],
                                                    d["reason"])  # fmt: skip


def test_quiet_and_verbose_work_after_the_command_too(tmp_path, capsys):
    """Where a user types them: `executive run X -q` as `executive -q run X`;
    after `sweep`, whose --quiet is its own (no progress), -q is the
    executive's."""
    from executive.cli import main

    log = tmp_path / "q.jsonl"
    assert main(["run", SQUARE, "--seed", "1", "--log", str(log), "-q"]) == 0
    assert capsys.readouterr() == ("", "")
    store = tmp_path / "s.sqlite"
    assert main(["run", SQUARE, "--seed", "1", "--quiet", "--store", str(store)]) == 0
    assert capsys.readouterr() == ("", "")
    assert main(["store", "migrate", str(store), str(tmp_path / "t.sqlite"), "-q"]) == 0
    assert capsys.readouterr() == ("", "")  # a command's own command too
    assert main(["run", SQUARE, "--seed", "2", "-v"]) == 0
    out, err = capsys.readouterr()
    assert "SUCCESS" in out and err.startswith("versions: ")
    sweep = tmp_path / "sweep"
    assert main(["sweep", SQUARE, "--runs", "1", "--policies", "autonomous", "--operators",
                 "expert", "--out", str(sweep), "--no-plots", "-q"]) == 0  # fmt: skip
    out, err = capsys.readouterr()
    assert out == "" and err == "" and (sweep / "summary.json").is_file()


@pytest.mark.parametrize("argv", [["-q", "-v", "run", SQUARE], ["run", SQUARE, "-q", "-v"],
                                  ["-q", "run", SQUARE, "-v"], ["-v", "run", SQUARE, "-q"]])
def test_quiet_and_verbose_together_are_refused(argv, capsys):
    from executive.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "not allowed with" in err or "not allowed together" in err, err


@pytest.mark.parametrize(("policy", "said"), [
    ("", "executive run: the policy name is empty; valid policies: principled, "),
    ("lookahead:", "executive run: policy 'lookahead:': no setting after ':'"),
])  # fmt: skip
def test_an_empty_policy_or_lookahead_colon_is_refused_not_run(policy, said, tmp_path):
    done = executive("run", SQUARE, "--policy", policy, "--log", tmp_path / "r.jsonl")
    assert done.returncode == 2 and done.stderr.startswith(said), done.stderr
    assert len(done.stderr.splitlines()) == 1 and not (tmp_path / "r.jsonl").exists()


@pytest.mark.parametrize("argv", [
    ["run", SQUARE, "--store", "mysql://u:secret@host/db"],
    ["inspect", "--store", "mysql://u:secret@host/db", "--operator", "a", "--plot", "{tmp}/x.png"],
    ["inspect", "--store", "mysql://u:secret@host/db", "--operator", "a", "--by-team"],
    ["store", "migrate", "mysql://u:secret@host/db", "{tmp}/copy.sqlite"],
])  # fmt: skip
def test_a_store_url_of_another_scheme_is_refused_by_its_scheme_alone(argv, tmp_path):
    """Every command that opens a store says the same, and never the
    URL's password; nothing is made on disk."""
    done = executive(*(a.format(tmp=tmp_path) for a in argv))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.endswith("mysql://...: not a store this executive opens (give a file path, "
                                ":memory: or a postgresql:// URL)\n"), done.stderr
    assert "secret" not in done.stderr and os.listdir(tmp_path) == []

"""The one rule for paths (issue 28): a command writes only over a regular
file of its own kind or into a folder of its own kind, and reads only
regular files. FIFOs and devices are real ones here; whatever could block
runs in a subprocess with a timeout, so a regression fails, never hangs."""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from arbitration.files import NotRegularFile, open_regular
from executive.cli import main

ROOT = Path(__file__).resolve().parents[2]
SQUARE = ROOT / "missions" / "square.yaml"
TIMEOUT = 60  # seconds: a command that blocks on a FIFO fails the test by it


def cli(*args: str, cwd: Path, stdin: int = subprocess.DEVNULL) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "executive", *args], cwd=cwd, stdin=stdin,
        capture_output=True, text=True, timeout=TIMEOUT,
    )  # fmt: skip


@pytest.fixture
def fifo(tmp_path: Path) -> Path:
    path = tmp_path / "pipe"
    os.mkfifo(path)
    return path


def device(tmp_path: Path) -> Path:
    """A character device node of our own as root (the null device's
    numbers), else /dev/null itself: either is checked untouched."""
    if os.geteuid() == 0:
        path = tmp_path / "node"
        os.mknod(path, stat.S_IFCHR | 0o600, os.makedev(1, 3))
        return path
    return Path("/dev/null")


def is_device(path: Path) -> bool:
    return stat.S_ISCHR(os.stat(path).st_mode)


# -- inputs ---------------------------------------------------------------------


@pytest.mark.parametrize("path", [0, 1, True])
def test_an_integer_is_no_path_and_never_a_file_descriptor(path):
    with pytest.raises(NotRegularFile, match="not a file path"):
        open_regular(path)  # type: ignore[arg-type]


def test_a_fifo_or_device_or_folder_is_refused_unopened(fifo, tmp_path):
    for path, kind in ((fifo, "a FIFO"), (device(tmp_path), "a device"), (tmp_path, "a folder")):
        with pytest.raises(NotRegularFile, match=kind):
            open_regular(path)


@pytest.mark.slow
def test_a_fifo_as_mission_or_operator_file_is_refused_not_waited_on(fifo, tmp_path):
    validate = cli("validate", str(fifo), cwd=tmp_path)
    assert validate.returncode == 2, validate.stderr
    assert f"{fifo}:1:1: cannot read: a FIFO, not a regular file" in validate.stderr
    run = cli("run", str(SQUARE), "--operator", f"{fifo}:novice", cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert f"{fifo}:1:1:" in run.stderr and "a FIFO" in run.stderr
    assert "Traceback" not in validate.stderr + run.stderr


@pytest.mark.slow
@pytest.mark.parametrize("mission_file", [0, 1, True, "pipe"])
def test_report_never_opens_a_header_mission_file_that_is_no_regular_file(tmp_path, mission_file):
    """`0` would read standard input (kept open here: a read would block),
    `1`/`true` close standard output, a FIFO block."""
    good = tmp_path / "good.jsonl"
    assert main(["run", str(SQUARE), "--seed", "1", "--log", str(good)]) in (0, 1)
    lines = good.read_text().splitlines()
    header = json.loads(lines[0])
    if mission_file == "pipe":
        os.mkfifo(tmp_path / "pipe")
    header["mission_file"] = mission_file
    (tmp_path / "log.jsonl").write_text("\n".join([json.dumps(header), *lines[1:]]) + "\n")
    report = cli("report", "log.jsonl", "--out", "r.html", cwd=tmp_path, stdin=subprocess.PIPE)
    assert "Traceback" not in report.stderr
    if mission_file == "pipe":
        assert report.returncode == 0, report.stderr
        assert "report of" in report.stdout  # without the mission's prices
    else:
        assert report.returncode == 2, report.stderr
        assert "bad header event: mission_file must be a string" in report.stderr


# -- outputs --------------------------------------------------------------------


@pytest.mark.slow
def test_a_fifo_as_the_log_is_refused_not_waited_on(fifo, tmp_path):
    run = cli("run", str(SQUARE), "--log", str(fifo), cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert f"{fifo}: a FIFO, not a regular file: refusing to write the run log" in run.stderr
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


@pytest.mark.parametrize("target", ["fifo", "device"])
def test_calibrate_never_replaces_a_fifo_or_a_device(tmp_path, fifo, target, capsys):
    path = fifo if target == "fifo" else device(tmp_path)
    before = os.stat(path)
    assert main(["calibrate", str(SQUARE), "--runs", "1", "--out", str(path)]) == 2
    after = os.stat(path)
    assert (after.st_mode, after.st_ino, after.st_rdev) == (
        before.st_mode, before.st_ino, before.st_rdev,
    )  # fmt: skip
    err = capsys.readouterr().err
    assert f"{path}: a {'FIFO' if target == 'fifo' else 'device'}, not a regular file" in err


def test_calibrate_into_a_folder_is_bad_input(tmp_path, capsys):
    for out in (str(tmp_path) + "/", str(tmp_path), str(tmp_path / "new") + "/"):
        assert main(["calibrate", str(SQUARE), "--runs", "1", "--out", out]) == 2
        err = capsys.readouterr().err
        assert "Traceback" not in err and "folder" in err
    assert os.listdir(tmp_path) == []


def test_calibrate_makes_the_folders_of_its_output_as_log_does(tmp_path, capsys):
    out = tmp_path / "cal" / "square.jsonl"  # cal/ is not there yet
    assert main(["calibrate", str(SQUARE), "--runs", "1", "--out", str(out)]) in (0, 1)
    assert out.read_text().count("\n") > 0
    (tmp_path / "plain").write_text("x")
    blocked = tmp_path / "plain" / "square.jsonl"
    capsys.readouterr()
    assert main(["calibrate", str(SQUARE), "--runs", "1", "--out", str(blocked)]) == 2
    assert capsys.readouterr().err == (
        f"executive calibrate: {blocked}: a file is where its folder goes\n")


def test_a_report_or_plot_is_not_written_onto_a_device(tmp_path, capsys):
    null = device(tmp_path)
    log = tmp_path / "run.jsonl"
    assert main(["run", str(SQUARE), "--seed", "1", "--log", str(log)]) in (0, 1)
    assert main(["report", str(log), "--out", str(null)]) == 2
    assert "a device, not a regular file" in capsys.readouterr().err
    assert is_device(null)


def test_examples_copy_onto_a_file_is_bad_input(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("mine\n")
    assert main(["examples", "--copy", str(target)]) == 2
    err = capsys.readouterr().err
    assert f"would overwrite {target}" in err and "Traceback" not in err
    assert target.read_text() == "mine\n"


# -- sweep folders ----------------------------------------------------------------

SWEEP = ["sweep", str(SQUARE), "--runs", "1", "--policies", "autonomous", "--operators",
         "expert", "--workers", "1", "--quiet", "--no-plots"]  # fmt: skip


def test_a_sweep_never_writes_into_a_folder_that_is_not_a_sweeps(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "summary.json").write_text('{"mine": true}\n')
    assert main([*SWEEP, "--out", str(mine)]) == 2
    err = capsys.readouterr().err
    assert f"{mine}: a folder that is not a sweep folder" in err
    assert os.listdir(mine) == ["summary.json"]
    assert (mine / "summary.json").read_text() == '{"mine": true}\n'


def test_a_sweep_never_makes_a_folder_of_a_fifo(tmp_path, fifo, capsys):
    assert main([*SWEEP, "--out", str(fifo)]) == 2
    assert f"{fifo}: a FIFO, not a folder" in capsys.readouterr().err
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_a_second_driver_on_one_folder_refuses(tmp_path, capsys):
    from executive.lab.sweep import folder_lock

    out = tmp_path / "sweep"
    with folder_lock(str(out)):  # the first driver, holding the folder
        assert main([*SWEEP, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"{out}: another sweep is writing to this folder" in err
        assert not (out / "runs.jsonl").exists()
    # the lock is released with its holder: the folder is usable again, and
    # a sweep folder (or an empty one but for the lock) is its own kind
    assert main([*SWEEP, "--out", str(out)]) == 0
    assert (out / "sweep.json").is_file()
    shutil.rmtree(out)


# -- study folders and data sets --------------------------------------------------


def test_a_study_never_writes_into_a_folder_of_the_users(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "learning_error.png").write_bytes(b"my plot")
    argv = ["study", "--operators", "2", "--trials", "6", "--out", str(mine)]
    assert main(argv) == 2
    assert f"{mine}: a folder that is not a study folder" in capsys.readouterr().err
    assert (mine / "learning_error.png").read_bytes() == b"my plot"


@pytest.mark.slow
def test_a_fifo_as_the_practice_data_is_refused_not_waited_on(fifo, tmp_path):
    study = cli("study", "--dataset", str(fifo), cwd=tmp_path)
    assert study.returncode == 2, study.stderr
    assert f"{fifo}: cannot be read (a FIFO, not a regular file" in study.stderr


@pytest.mark.parametrize("name", ["runs.jsonl", "summary.json"])
def test_a_fifo_inside_a_sweep_folder_is_refused_before_any_run(tmp_path, name, capsys):
    """The folder is a sweep's (its sweep.json), but a file it writes there
    is a FIFO: appending runs or writing the summary would block."""
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "sweep.json").write_text("{}\n")
    os.mkfifo(out / name)
    assert main([*SWEEP, "--out", str(out), "--resume"]) == 2
    assert f"{out / name}: a FIFO, not a regular file" in capsys.readouterr().err
    assert sorted(os.listdir(out)) == sorted(["sweep.json", name])


@pytest.mark.slow
def test_a_fifo_as_the_store_is_refused_not_waited_on(fifo, tmp_path):
    run = cli("run", str(SQUARE), "--store", str(fifo), cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert f"{fifo}: a FIFO, not a regular file, not a store file" in run.stderr


# -- plots ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def run_with_store(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plotted")
    log, store = folder / "run.jsonl", folder / "models.sqlite"
    assert main(["run", str(SQUARE), "--log", str(log), "--store", str(store)]) == 0
    return log, store


@pytest.mark.parametrize("plot", ["timeline", "learning curve"])
def test_a_plot_is_written_only_over_nothing_or_an_image(plot, run_with_store, tmp_path, capsys):
    """`inspect --plot keep.png` destroyed a YAML file renamed keep.png."""
    log, store = run_with_store
    args = (["inspect", str(log)] if plot == "timeline"
            else ["inspect", "--store", str(store), "--operator", "novice"])  # fmt: skip
    for name in ("keep.png", "keep.svg", "keep.pdf"):
        kept = tmp_path / name
        kept.write_text("mission: mine\n")
        assert main([*args, "--plot", str(kept)]) == 2
        err = capsys.readouterr().err
        assert f"{kept}: exists and is not a plot: refusing to overwrite it" in err
        assert kept.read_text() == "mission: mine\n"
    for name in ("p.png", "p.svg", "p.pdf"):  # a plot of ours is written over
        made = tmp_path / name
        assert main([*args, "--plot", str(made)]) == 0
        first = made.stat().st_mtime_ns
        assert main([*args, "--plot", str(made)]) == 0, capsys.readouterr().err
        assert made.stat().st_mtime_ns >= first
    capsys.readouterr()


def test_an_image_is_told_by_its_content_not_its_name(tmp_path):
    from executive.outputs import is_image

    cases = {
        b"\x89PNG\r\n\x1a\n....": True,
        b"%PDF-1.4\n": True,
        b'<?xml version="1.0"?>\n<!DOCTYPE svg PUBLIC "x"\n "y">\n<svg xmlns="z">': True,
        b"<svg width='1'></svg>": True,
        b'<?xml version="1.0"?>\n<html></html>': False,
        b"<svgfoo>": False,
        b"mission: mine\n": False,
        b"PNG": False,
    }
    for i, (content, image) in enumerate(cases.items()):
        path = tmp_path / f"f{i}.png"
        path.write_bytes(content)
        assert is_image(str(path)) is image, content

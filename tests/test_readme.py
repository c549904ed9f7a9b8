"""Every sample output in the README is the real output of its command:
each block under an `<!-- output of: COMMAND -->` line is compared with what
COMMAND prints now (a block ending in `...` with the first lines only), and
every `pycon` block runs as a doctest. The README's paths for a run's log
(`runs/`) and a sweep's folder (`/tmp/sw`) become the test's own folders."""

from __future__ import annotations

import doctest
import re
import subprocess
from pathlib import Path

import pytest

from tests.samples import ROOT, WALL_CLOCK, as_shown, cut_like, executive

README = (ROOT / "README.md").read_text(encoding="utf-8")
SAMPLE = re.compile(r"<!-- output of: (.+?) -->\n```\n(.*?)```", re.S)
SAMPLES = SAMPLE.findall(README)


def test_the_readme_has_its_samples_marked():
    commands = [command.split()[1] for command, _ in SAMPLES]
    assert {"run", "inspect", "show", "validate", "sweep"} <= set(commands)
    assert len(SAMPLES) == README.count("<!-- output of:")  # none malformed


@pytest.fixture(scope="module")
def folders(tmp_path_factory) -> dict[str, str]:
    base = tmp_path_factory.mktemp("readme")
    runs = base / "runs"
    runs.mkdir()
    return {"runs/": f"{runs}/", "/tmp/sw": str(base / "sw")}


def _localised(text: str, folders: dict[str, str]) -> str:
    for readme_path, here in folders.items():
        text = text.replace(readme_path, here)
    return text


@pytest.mark.parametrize(
    "command, expected", SAMPLES, ids=[" ".join(c.split()[1:3]) for c, _ in SAMPLES]
)
def test_a_sample_is_the_real_output(command, expected, folders):
    log = Path(folders["runs/"]) / "square.jsonl"
    if "runs/square.jsonl" in command and command.split()[1] != "run" and not log.exists():
        made = _run(f"executive run missions/square.yaml --log {log}")
        assert made.returncode == 0, made.stderr
    done = _run(_localised(command, folders))
    lines = expected.rstrip("\n").splitlines()
    if lines and lines[0].startswith("$ "):
        assert lines[0] == f"$ {command}"
        lines = lines[1:]
    printed, shown = as_shown(_printed(done), [_localised(line, folders) for line in lines])
    assert printed == shown


def _run(command: str) -> subprocess.CompletedProcess[str]:
    return executive(command, timeout=300)


def _printed(done: subprocess.CompletedProcess[str]) -> list[str]:
    return (done.stdout + done.stderr).rstrip("\n").splitlines()


def test_the_readmes_python_session_runs_as_shown():
    blocks = re.findall(r"```pycon\n(.*?)```", README, re.S)
    assert blocks
    parser, runner = doctest.DocTestParser(), doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for i, block in enumerate(blocks):
        test = parser.get_doctest(block, {}, f"README.md pycon block {i + 1}", "README.md", 0)
        runner.run(test)
    assert runner.summarize(verbose=False).failed == 0


def update_readme() -> None:
    """Rewrite each marked sample with its command's output now, keeping a
    `$ command` line and a cut-off (`...`) block's length. For a change that
    changes outputs on purpose: `python -m tests.test_readme`."""
    import tempfile

    with tempfile.TemporaryDirectory() as base:
        runs = Path(base) / "runs"
        runs.mkdir()
        folders = {"runs/": f"{runs}/", "/tmp/sw": f"{base}/sw"}
        made = _run(f"executive run missions/square.yaml --log {runs}/square.jsonl")
        assert made.returncode == 0, made.stderr

        def sample(match: re.Match[str]) -> str:
            command, old = match.group(1), match.group(2).rstrip("\n").splitlines()
            new = _printed(_run(_localised(command, folders)))
            for readme_path, here in folders.items():
                new = [line.replace(here, readme_path) for line in new]
            head = old[:1] if old[0].startswith("$ ") else []
            new = [*head, *cut_like(new, old[len(head) :])]
            # a line that differs only in how long a command took stays as it was
            new = [
                o if WALL_CLOCK.sub("", o) == WALL_CLOCK.sub("", n) else n
                for o, n in zip(old, new, strict=False)
            ] + new[len(old) :]
            return f"<!-- output of: {command} -->\n```\n" + "\n".join(new) + "\n```"

        text = SAMPLE.sub(sample, README)
    (ROOT / "README.md").write_text(text, encoding="utf-8")


if __name__ == "__main__":
    update_readme()

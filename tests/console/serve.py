"""`executive console` as a process for the tests: started on a free port,
its first line read for the address, stopped (and its output kept) at the end."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


@dataclass
class Console:
    process: subprocess.Popen
    url: str  # http://127.0.0.1:PORT/
    first_line: str
    stdout: str = ""
    stderr: str = ""

    @property
    def ws(self) -> str:
        return "ws" + self.url[len("http"):] + "ws"

    def wait(self, timeout: float = 60.0) -> int:
        out, err = self.process.communicate(timeout=timeout)
        self.stdout, self.stderr = self.first_line + out, err
        return self.process.returncode


@contextmanager
def console(*args: object) -> Iterator[Console]:
    command = [sys.executable, "-m", "executive", "console", *map(str, args), "--port", "0"]
    process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        assert process.stdout is not None
        first = process.stdout.readline()
        if not first.startswith("console at http://127.0.0.1:"):
            _, err = process.communicate(timeout=30)
            raise AssertionError(f"no address from executive console: {first!r} {err}")
        yield Console(process, first.split()[-1], first)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()

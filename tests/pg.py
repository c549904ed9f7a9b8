"""A throwaway PostgreSQL cluster for the tests of the PostgreSQL store.

`Cluster.start(base)` runs Debian's PostgreSQL 15 (`initdb`, `postgres`)
from `/usr/lib/postgresql/15/bin` (or `$SLAT_PG_BIN`) into a fresh folder:
fsync off, no TCP (`listen_addresses=''`), one unix socket in a folder of
its own, trust authentication for the user who made it. PostgreSQL refuses
to run as root, so under root (CI) the server runs as the unprivileged
`postgres` user that Debian's package makes (or `$SLAT_PG_USER`), through
`runuser`; the tests, as root, still reach its socket. `new_database()`
gives a fresh, empty database and its URL (`postgresql:///NAME?host=SOCK`).

Where the server cannot start, `cluster_or_skip` skips with the reason;
under CI (`CI` set) it fails instead, since there `.ci/run` must have
installed it, as the browser tests do with Chromium (tests/executive/browser.py).
"""

from __future__ import annotations

import itertools
import os
import pwd
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

PG_BIN = Path(os.environ.get("SLAT_PG_BIN", "/usr/lib/postgresql/15/bin"))
INSTALL = "`apt-get install -y postgresql-15` (what .ci/run does) brings it"


class ClusterError(RuntimeError):
    """The server could not be made or started; the message says why."""


def _server_user() -> str | None:
    """Who runs the server: None (ourselves) unless we are root."""
    if os.geteuid() != 0:
        return None
    name = os.environ.get("SLAT_PG_USER", "postgres")
    try:
        pwd.getpwnam(name)
    except KeyError:
        raise ClusterError(
            f"running as root, and PostgreSQL refuses root: no user {name!r} to run it as "
            "(Debian's postgresql package makes 'postgres'; or set SLAT_PG_USER)"
        ) from None
    return name


@dataclass
class Cluster:
    """A running throwaway cluster: its folder, its socket folder, its user."""

    base: Path
    user: str | None
    socket_dir: Path
    role: str
    _names: itertools.count = field(default_factory=lambda: itertools.count(1))

    @classmethod
    def start(cls, base: Path) -> Cluster:
        for tool in ("initdb", "pg_ctl", "postgres"):
            if not (PG_BIN / tool).exists():
                raise ClusterError(f"no PostgreSQL server at {PG_BIN / tool}: {INSTALL}")
        user = _server_user()
        base.mkdir(parents=True, exist_ok=True)
        data, sock = base / "data", base / "sock"
        sock.mkdir()
        role = user or pwd.getpwuid(os.geteuid()).pw_name
        if user is not None:
            entry = pwd.getpwnam(user)
            for path in (base, sock):
                os.chown(path, entry.pw_uid, entry.pw_gid)
            # the server's user must reach the folder through its parents
            for parent in base.parents:
                if parent == Path("/") or not parent.exists():
                    break
                mode = parent.stat().st_mode
                if not mode & 0o001:
                    os.chmod(parent, mode | 0o001)
        cluster = cls(base, user, sock, role)
        cluster._run(
            [str(PG_BIN / "initdb"), "-D", str(data), "-A", "trust", "-U", role,
             "--no-sync", "-E", "UTF8", "--locale=C"],
        )
        options = (
            f"-c fsync=off -c synchronous_commit=off -c full_page_writes=off "
            f"-c listen_addresses='' -k {sock} -c max_connections=120 "
            f"-c shared_buffers=32MB"
        )
        cluster._run(
            [str(PG_BIN / "pg_ctl"), "-D", str(data), "-l", str(base / "server.log"),
             "-o", options, "-w", "-t", "60", "start"],
        )
        return cluster

    def _run(self, argv: list[str]) -> None:
        if self.user is not None:
            argv = ["runuser", "-u", self.user, "--", *argv]
        done = subprocess.run(argv, capture_output=True, text=True, cwd=self.base)
        if done.returncode != 0:
            log = self.base / "server.log"
            tail = log.read_text(errors="replace")[-2000:] if log.exists() else ""
            raise ClusterError(
                f"{' '.join(argv)} exited {done.returncode}: {done.stderr.strip()[-2000:]}"
                + (f"\nserver log: {tail}" if tail else "")
            )

    def url(self, database: str = "postgres") -> str:
        return f"postgresql://{self.role}@/{database}?host={self.socket_dir}"

    def new_database(self) -> str:
        """A fresh, empty database; its URL."""
        import psycopg

        name = f"t{os.getpid()}_{next(self._names)}"
        with psycopg.connect(self.url(), autocommit=True) as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        return self.url(name)

    def stop(self) -> None:
        self._run([str(PG_BIN / "pg_ctl"), "-D", str(self.base / "data"), "-m", "immediate",
                   "-w", "stop"])


def fail_or_skip(reason: str) -> None:
    if os.environ.get("CI"):
        pytest.fail(f"PostgreSQL: {reason}")
    pytest.skip(f"PostgreSQL: {reason}")


_STARTED: dict[str, Cluster | str] = {}


def cluster_or_skip() -> Cluster:
    """The session's cluster, started at the first call (a failure to start is
    remembered, so every test after says the same at once)."""
    found = _STARTED.get("cluster")
    if found is None:
        try:
            import psycopg  # noqa: F401
        except ImportError:
            found = "the psycopg driver is not installed (pip install -e '.[test]')"
        else:
            base = Path(tempfile.mkdtemp(prefix="slat-pg-"))
            try:
                found = Cluster.start(base)
            except (ClusterError, OSError) as exc:
                shutil.rmtree(base, ignore_errors=True)
                found = str(exc)
        _STARTED["cluster"] = found
    if isinstance(found, str):
        fail_or_skip(found)
        raise AssertionError("unreachable")
    return found


def stop_cluster() -> None:
    found = _STARTED.pop("cluster", None)
    if isinstance(found, Cluster):
        try:
            found.stop()
        finally:
            time.sleep(0.1)
            shutil.rmtree(found.base, ignore_errors=True)

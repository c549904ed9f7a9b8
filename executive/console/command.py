"""`executive console MISSION ...`: its arguments and what it does.

Prints `console at http://HOST:PORT/` first (port 0 picks a free one), waits
for the first browser (or any client of the protocol) to connect, runs the
mission with the person as the operator, tells the clients how it ended,
prints the run's summary and stops serving. Exit statuses as `run`'s.
"""

from __future__ import annotations

import argparse
import sys

from executive import argtypes
from executive.errors import BadInput


def person_name(text: str) -> str:
    """The person's name, by the one rule of operator names
    (world.operators.operator_name_problem)."""
    from world.operators import operator_name_problem

    name = text.strip()
    problem = operator_name_problem(name)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return name


def port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError("a port is 0 (any free one) to 65535")
    return value


def answer_within(text: str) -> float:
    """Seconds a person has to answer an offer: a finite number above 0."""
    value = argtypes.finite(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"seconds to answer must be more than 0, got {text}")
    return value


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("mission", metavar="MISSION")
    p.add_argument("--operator", type=person_name, default="person",
                   help="the person's name: their trials are kept under it (default person)")
    p.add_argument("--store", type=argtypes.path, metavar="PATH|URL",
                   help="a model store kept across runs: a file or a postgresql:// URL "
                   "(default: fresh, in memory)")
    p.add_argument("--team", type=argtypes.name, default="default", metavar="NAME",
                   help="the team (robot cell, site) the run is for (default 'default')")
    p.add_argument("--policy", default=None, help="the policy (default: the mission's)")
    p.add_argument("--log", type=argtypes.path, metavar="PATH",
                   help="write the JSON-lines log here")
    p.add_argument("--seed", type=argtypes.seed, default=0, help="the run's seed (default 0)")
    p.add_argument("--host", default="127.0.0.1", help="a loopback address (default 127.0.0.1)")
    p.add_argument("--port", type=port, default=8765, help="0 picks a free one (default 8765)")
    p.add_argument("--speed", type=argtypes.speed, default=1.0, metavar="X",
                   help="robot-only stretches at X times real time; the person's at real time")
    p.add_argument("--answer-within", type=answer_within, default=None, metavar="S",
                   help="an offer the person may decline and leaves unanswered for S seconds "
                   "is declined for them and the robots go on (default: it waits)")


def command(args: argparse.Namespace) -> int:
    from executive.console.hub import Hub
    from executive.console.server import ConsoleServer, is_loopback
    from executive.console.session import finish, prepare
    from executive.examples import resolve_mission
    from executive.run import RunCrashed, RunSpec, exit_status
    from world.person import Person

    if not is_loopback(args.host):
        raise BadInput(f"--host {args.host}: the console serves on a loopback address only")
    spec = RunSpec(resolve_mission(args.mission), seed=args.seed, operator=args.operator,
                   policy=args.policy)  # fmt: skip
    hub, person = Hub(), Person(args.operator, answer_within=args.answer_within)
    session, runner = prepare(spec, person, hub, args.speed, args.store, args.log, args.team)
    with session:
        server = ConsoleServer(hub, args.host, args.port)
        try:
            server.start()
        except OSError as exc:
            raise BadInput(f"--port {args.port}: {exc}") from None
        try:
            print(f"console at {server.url}", flush=True)
            print("waiting for a console to connect (Ctrl-C to stop)", file=sys.stderr)
            try:
                runner.wait_for_driver()
            except KeyboardInterrupt:  # the log (if any) gets its header and end all the same
                runner.stopped = True
            try:
                result = session.run()
            except RunCrashed as exc:
                return exc.exit_status("console")
            finish(runner, result)
            runner.sleep(0.5)  # the end reaches the clients
        finally:
            server.stop()
    print(result.summary.text())
    return exit_status(result)

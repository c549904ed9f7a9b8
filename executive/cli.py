"""Command-line entry point of the executive (docs/design.md's command table).

Each product command is a small function from parsed arguments to an exit
status (`cmd_NAME`), and its arguments another (`_NAME_arguments`, which
`build_parser` calls in the order `executive --help` lists them); the
lab's commands (sweep, study, bench, hindsight) keep their arguments and
handlers beside their code in executive/lab/, and are imported only when
named. Bad input is reported as located messages on stderr with exit 2,
never as a traceback; Ctrl-C exits 130 wherever it comes; a closed pipe
(`executive ... | head`) ends quietly with exit 0.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

from arbitration.policies import policy_names
from executive import argtypes
from executive.errors import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    EXIT_OK,
    BadInput,
    sigterm_interrupts,
)
from executive.words import counted
from trees.errors import MissionError, SourceError, did_you_mean

if TYPE_CHECKING:
    from arbitration.store import ModelStore
    from executive.log import LogContents
    from executive.progress import Stages


def cmd_validate(args: argparse.Namespace) -> int:
    from executive.examples import resolve_mission
    from trees.plan import load_plan

    status = EXIT_OK
    for path in args.missions:
        try:
            plan = load_plan(resolve_mission(path), read_calibration=True)
        except MissionError as exc:
            print(exc, file=sys.stderr)
            status = EXIT_BAD_INPUT
            continue
        if args.strict and plan.warnings:
            print(MissionError(plan.warnings), file=sys.stderr)
            status = EXIT_BAD_INPUT
            continue
        _print_warnings(plan.warnings)
        warned = f", {counted(len(plan.warnings), 'warning')}" if plan.warnings else ""
        print(f"{path}: ok ({counted(len(plan.tasks()), 'task')}{warned})")
    return status


def _print_warnings(warnings: Sequence[SourceError]) -> None:
    """A mission's static warnings on stderr, `path:line:col: warning: ...`."""
    for w in warnings:
        print(f"{w.path}:{w.line}:{w.column}: warning: {w.message}", file=sys.stderr)


def cmd_schema(args: argparse.Namespace) -> int:
    from trees.jsonschema import mission_schema_text

    print(mission_schema_text())
    return EXIT_OK


def cmd_run(args: argparse.Namespace) -> int:
    from executive.examples import resolve_mission
    from executive.run import MissionSession, RunCrashed, RunSpec, exit_status

    spec = RunSpec(
        resolve_mission(args.mission),
        seed=args.seed,
        operator=args.operator,
        policy=args.policy,
        missions_ahead=args.missions_ahead,
    )
    seams: dict[str, Any] = {"progress": sys.stderr.isatty() and not args.be_quiet}
    if args.be_verbose:
        from executive.verbosity import DecisionLines

        seams["observers"] = [DecisionLines()]
    if args.speed is not None and not args.watch:
        raise BadInput("--speed paces the live view: give it with --watch")
    if args.watch:
        from rich.console import Console

        from executive.watch import PacedRunner, WatchView

        try:
            runner = PacedRunner(args.speed)
        except ValueError as exc:
            raise BadInput(str(exc)) from None
        # with --json, stdout is the summary object's alone: the view goes to stderr
        console = Console(stderr=True) if args.json else None
        view = WatchView(console=console, sim_clock=lambda: runner.now)
        seams = {"observers": [view], "tree_runner": runner}
    try:
        with MissionSession.prepare(
            spec, store=args.store, log_path=args.log, team=args.team, **seams
        ) as run:
            _print_warnings(run.plan.warnings)  # what validate warns of, before it matters
            result = run.run()
    except RunCrashed as exc:
        return exc.exit_status("run")
    if args.json:
        print(json.dumps(result.summary.to_json(), indent=1))
    else:
        print(result.summary.text())
    return exit_status(result)


def cmd_inspect(args: argparse.Namespace) -> int:
    from executive import inspection

    if args.store is not None:
        if args.log is not None:
            raise BadInput("give a LOG to read, or --store with --operator for a learning "
                           "curve, not both")
        of_a_log = [option for option, given in (
            ("--decisions", args.decisions), ("--attempts", args.attempts),
            ("--at", args.at is not None), ("--json", args.json),
            ("--format", args.format != "unicode"),
        ) if given]  # fmt: skip
        if of_a_log:  # refused, not dropped
            raise BadInput(f"{', '.join(of_a_log)}: views of a LOG, not of --store")
        if args.by_team:
            if args.skill is not None:
                raise BadInput("--skill chooses a learning curve's skill: --by-team shows the "
                               "history of every skill")
            return _inspect_teams(args)
        return _inspect_learning(args)
    if args.by_team:
        raise BadInput("--by-team shows an operator's history of --store: give --store and "
                       "--operator")
    if args.log is None:
        raise BadInput("give a LOG to read, or --store with --operator for a learning curve")
    if args.operator is not None or args.skill is not None:  # refused, not dropped
        raise BadInput("--operator and --skill choose a learning curve of --store")
    if args.json and args.plot:
        raise BadInput("--json prints a view of the LOG on stdout and --plot draws one into a "
                       "file: give one of them at a time")
    stages, log = _read_log_in_stages("executive inspect", args.log)
    size = _size(args.log)
    if args.plot:
        check_plot_path(args.plot, inputs={"log": args.log})
    if args.format != "unicode" and (args.at is None or args.json):
        raise BadInput("--format draws the tree of --at T (and --json is its own format)")
    if args.at is not None:
        if args.json:
            print(inspection.state_json(log, args.at))
        elif args.format == "dot":
            print(inspection.tree_dot(log, inspection.state_at(log, args.at), args.at), end="")
        else:
            print(f"tree at t = {args.at:g} s")
            state = inspection.state_at(log, args.at)
            unicode = args.format == "unicode"
            print(inspection.tree_text(log, state, unicode=unicode))
            print()
            print(inspection.world_text(log, args.at, unicode=unicode))
    if args.plot:
        with stages.stage(f"drawing {args.plot}", size):
            inspection.plot_timeline(log, args.plot)
        print(f"timeline written to {args.plot}")
    if args.attempts:
        print(inspection.attempts_json(log) if args.json else inspection.attempts_table(log))
    if args.decisions or (args.at is None and not args.plot and not args.attempts):
        print(inspection.decisions_json(log) if args.json else inspection.decisions_table(log))
    return EXIT_OK


def _read_log_in_stages(command: str, path: str) -> tuple[Stages, LogContents]:
    """(the command's Stages, the log read up to any damage, which is said)."""
    from executive.log import read_log
    from executive.progress import Stages

    stages = Stages(command)
    try:
        with stages.stage(f"reading {path}", _size(path)):
            log = read_log(path)
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    if log.damage:
        print(f"{log.damage}: read up to here", file=sys.stderr)
    return stages, log


def cmd_report(args: argparse.Namespace) -> int:
    from executive import inspection
    from executive.outputs import check_output, starts_with
    from executive.report_html import write_report

    trace = args.format == "trace"
    if trace and args.store is not None:
        raise BadInput("--store draws the page's learning curves: a trace has none")
    check_output(
        args.out, "trace" if trace else "report", {"log": args.log, "store": args.store},
        is_own_kind=starts_with(b'{"traceEvents"' if trace else b"<!"),
    )  # fmt: skip
    stages, log = _read_log_in_stages("executive report", args.log)
    size = _size(args.log)
    store = _open_store(args.store) if args.store is not None else None
    try:
        with stages.stage(f"writing {args.out}", size):
            if trace:
                from executive.trace import write_trace

                size = write_trace(log, args.out)
            else:
                size = write_report(log, args.out, store, inspection.mission_prices(log))
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    finally:
        if store is not None:
            store.close()
    what = "trace" if trace else "report"
    print(f"{what} of {len(log.events)} events written to {args.out} ({size / 1e6:.1f} MB)")
    return EXIT_OK


def _size(path: str) -> int:
    try:
        return os.path.getsize(path)
    except OSError:
        return 0


def _open_store(path: str) -> ModelStore:
    from executive.stores import open_existing

    return open_existing(path)


def _inspect_teams(args: argparse.Namespace) -> int:
    from executive.stores import team_table

    if not args.operator:
        raise BadInput("--by-team needs --operator: whose history to show")
    with _open_store(args.store) as store:
        print(team_table(store, args.operator))
    return EXIT_OK


def _inspect_learning(args: argparse.Namespace) -> int:
    from executive import inspection
    from executive.stores import check_existing

    if not (args.operator and args.plot):
        raise BadInput("a learning curve needs --store, --operator and --plot FILE.png")
    check_existing(args.store)  # before the plot's path is checked
    check_plot_path(args.plot, inputs={"store": args.store})
    skill = args.skill or DEFAULT_CURVE_SKILL
    agent = skill.split(".", 1)[0]
    with _open_store(args.store) as store:
        skills = [held for _, held in store.skills()]
        if skill not in skills:  # an empty plot would say nothing
            raise BadInput(f"the store holds no trial of skill {skill!r}"
                           f"{did_you_mean(skill, skills)}")
        n = inspection.plot_learning(store, args.operator, agent, skill, args.plot)
    print(f"learning curve of {args.operator} on {skill} ({n} trials) written to {args.plot}")
    return EXIT_OK


PLOT_FORMATS = (".png", ".svg", ".pdf")
DEFAULT_CURVE_SKILL = "manipulator.dock"  # the learning curve's skill without --skill


def check_plot_path(path: str, inputs: dict[str, str | None]) -> None:
    """A plot goes to a file of a format we write, in a folder that exists,
    never over a file the command reads, and only over nothing or an image
    (`outputs.is_image`: a PNG, SVG or PDF by its content)."""
    from executive.outputs import check_output, is_image

    if os.path.splitext(path)[1].lower() not in PLOT_FORMATS:
        raise BadInput(f"{path}: a plot is written as {', '.join(PLOT_FORMATS)}: name the file so")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise BadInput(f"{path}: the folder {folder} does not exist")
    check_output(path, "plot", inputs, is_own_kind=is_image)


def cmd_calibrate(args: argparse.Namespace) -> int:
    from executive.calibrate import calibrate
    from executive.examples import resolve_mission

    counts = calibrate(resolve_mission(args.mission), args.runs, args.out, seed=args.seed)
    outcomes = ", ".join(f"{n} {status}" for status, n in sorted(counts["statuses"].items()))
    print(
        f"{counts['runs']} autonomous runs ({outcomes}): {counts['trials']} system trials, "
        f"{counts['attempts']} attempts written to {args.out}"
    )
    return EXIT_OK


def cmd_show(args: argparse.Namespace) -> int:
    from executive.examples import resolve_mission
    from trees.display import render_plan
    from trees.plan import load_plan

    print(render_plan(load_plan(resolve_mission(args.mission)), args.format), end="")
    return EXIT_OK


MAX_CALIBRATION_RUNS = 100_000
MAX_MISSIONS_AHEAD = 100

CONSOLE_HELP = "run a mission with a person at the controls, in the browser"
LAB_COMMANDS = {  # executive/lab/NAME.py has add_arguments(parser) and command(args)
    "sweep": "Monte Carlo comparison of policies on common seeds",
    "study": "one-step-ahead error of learning-curve predictors",
    "bench": "speed figures as ratios measured in one run",
    "hindsight": "the best plan found with hindsight on a sweep's seeds, and each policy's regret",
}


def _version() -> str:
    """The installed package's version (what every log's header records)."""
    import importlib.metadata

    try:
        return importlib.metadata.version("sliding-autonomy")
    except importlib.metadata.PackageNotFoundError:  # run from a checkout, not installed
        return "(not installed)"


def build_parser(selected: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command; a lab command gets its arguments only
    when it is the `selected` one."""
    parser = argparse.ArgumentParser(
        prog="executive",
        description="Behaviour-tree mission executive with principled sliding autonomy.",
    )
    parser.add_argument("--version", action="version", version=f"executive {_version()}")
    _talk_arguments(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    def command(name: str, handler: Callable, help_text: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(handler=handler)
        return p

    p = command("validate", cmd_validate, "check mission files; errors as path:line:col: message")
    _validate_arguments(p)
    command("schema", cmd_schema, "print the JSON Schema (draft 7) of mission files")
    p = command("show", cmd_show, "print the compiled tree of a mission")
    _show_arguments(p)
    p = command("run", cmd_run, "run one mission headless and print a summary")
    _run_arguments(p)
    p = command("inspect", cmd_inspect, "decisions table and tree state from a run log")
    _inspect_arguments(p)
    p = command("report", cmd_report, "one self-contained HTML page of a run, for a browser")
    _report_arguments(p)
    p = command(
        "calibrate", cmd_calibrate, "autonomous-only trials that build the system model's data"
    )
    _calibrate_arguments(p)
    from executive import examples, stores

    p = command("store", stores.cmd_store, "model stores: copy one between backends (migrate)")
    stores.add_arguments(p)
    examples.add_arguments(
        command("examples", examples.cmd_examples, "list the bundled example missions; copy them")
    )
    p = sub.add_parser("console", help=CONSOLE_HELP, description=CONSOLE_HELP)
    if selected == "console":  # starlette and uvicorn only for the console
        from executive.console import command as console

        console.add_arguments(p)
        p.set_defaults(handler=console.command)
    for name, help_text in LAB_COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == selected:  # only the named lab command is imported
            module = importlib.import_module(f"executive.lab.{name}")
            module.add_arguments(p)
            p.set_defaults(handler=module.command)
    for p in _commands(parser):  # -q and -v after the command too (store migrate's)
        _talk_arguments(p, argparse.SUPPRESS)
    return parser


def _commands(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    """Every command's parser below `parser`, a command's own commands too."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for command in action.choices.values():
                yield command
                yield from _commands(command)


def _talk_arguments(p: argparse.ArgumentParser, default: Any = False) -> None:
    """-q and -v, before the command (`default` False) or after it
    (SUPPRESS: the top level's value stands unless given). A lab command
    with a `--quiet` of its own (no progress) keeps it: there only -q is
    the executive's."""
    talk = p.add_mutually_exclusive_group()
    quiet = ["-q"] if "--quiet" in p._option_string_actions else ["-q", "--quiet"]
    talk.add_argument(*quiet, dest="be_quiet", action="store_true", default=default,
                      help="nothing on stdout, no progress: errors and warnings only, "
                      "the exit status says how it went")  # fmt: skip
    talk.add_argument("-v", "--verbose", dest="be_verbose", action="store_true", default=default,
                      help="also the versions in use, and each decision of a run as it is "
                      "made (on stderr)")  # fmt: skip


def _validate_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of `executive validate`."""
    p.add_argument("missions", nargs="+", metavar="MISSION")
    p.add_argument(
        "--strict", action="store_true", help="warnings are errors (exit 2 if there are any)"
    )


def _show_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of `executive show`."""
    p.add_argument("mission", metavar="MISSION")
    p.add_argument("--format", choices=("unicode", "ascii", "dot"), default="unicode")


def _run_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of `executive run`."""
    p.add_argument("mission", metavar="MISSION")
    p.add_argument("--seed", type=argtypes.seed, default=0, help="the run's seed (default 0)")
    p.add_argument(
        "--operator",
        default="novice",
        help="operator profile NAME (the bundled operators.yaml) or FILE.yaml:NAME",
    )
    p.add_argument(
        "--policy",
        default=None,
        help=f"{', '.join(policy_names())} (default: the mission's)",
    )
    p.add_argument(
        "--log", type=argtypes.path, metavar="PATH", help="write the JSON-lines log here"
    )
    p.add_argument(
        "--store",
        type=argtypes.path,
        metavar="PATH|URL",
        help="a model store kept across runs: a file (SQLite) or a postgresql://USER@HOST/DB "
        "URL (default: fresh, in memory)",
    )
    p.add_argument(
        "--team",
        type=argtypes.name,
        default="default",
        metavar="NAME",
        help="the team (robot cell, site) the run is for, kept with its trials in the store "
        "(default 'default'; the models learn from every team's)",
    )
    p.add_argument(
        "--missions-ahead",
        type=argtypes.count(MAX_MISSIONS_AHEAD, least=0),
        default=0,
        metavar="N",
        help="missions the operator is scheduled for after this one, which the lookahead's "
        "practice and information values count (default 0)",
    )
    p.add_argument(
        "--watch",
        action="store_true",
        help="the tree, the latest decisions and attempts, redrawn live as the mission runs "
        "(on stderr with --json; where that is no terminal, only the last frame)",
    )
    p.add_argument("--json", action="store_true", help="the summary as one JSON object")
    p.add_argument(
        "--speed",
        type=argtypes.speed,
        metavar="X",
        help="with --watch: X times real time (default: as fast as it runs)",
    )


def _inspect_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of `executive inspect`."""
    p.add_argument("log", nargs="?", metavar="LOG")
    view = p.add_mutually_exclusive_group()  # one view of the log at a time
    view.add_argument("--decisions", action="store_true", help="the decisions table (the default)")
    view.add_argument(
        "--attempts",
        action="store_true",
        help="every attempt with its performer, outcome and cause",
    )
    view.add_argument(
        "--at",
        type=argtypes.finite,
        metavar="T",
        help="the tree's state and the world's (what the gripper holds, the braced nodes, "
        "the placed beams, what the eye has acquired) at simulated time T",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument(
        "--format",
        choices=("unicode", "ascii", "dot"),
        default="unicode",
        help="with --at: the tree's marks and the world's arrows in unicode (default) or "
        "ascii, or a Graphviz dot drawing coloured by status, the world's state in a note",
    )
    p.add_argument(
        "--store",
        type=argtypes.path,
        metavar="PATH|URL",
        help="with --operator: plot a learning curve (a file or a postgresql:// URL)",
    )
    drawn = p.add_mutually_exclusive_group()  # a plot, or the history by team's table
    drawn.add_argument(
        "--plot",
        type=argtypes.path,
        metavar="FILE.png",
        help="a timeline of who did each task when (.png, .svg or .pdf)",
    )
    drawn.add_argument(
        "--by-team",
        action="store_true",
        help="with --store and --operator: the operator's history by team",
    )
    p.add_argument("--operator", help="the operator whose learning curve to plot")
    p.add_argument(
        "--skill",
        type=argtypes.skill,
        help=f"with --store and --operator: the learning curve's skill "
        f"(default {DEFAULT_CURVE_SKILL})",
    )


def _report_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of `executive report`."""
    p.add_argument("log", metavar="LOG")
    p.add_argument("-o", "--out", required=True, metavar="FILE", help="the page or trace to write")
    p.add_argument(
        "--store", metavar="PATH|URL", help="a model store: the operator's learning curves"
    )
    p.add_argument(
        "--format", choices=("html", "trace"), default="html",
        help="html: the page (default); trace: a Chrome trace (chrome://tracing, Perfetto)",
    )  # fmt: skip


def _calibrate_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of `executive calibrate`."""
    p.add_argument("mission", metavar="MISSION")
    p.add_argument(
        "--runs",
        type=argtypes.count(MAX_CALIBRATION_RUNS),
        required=True,
        help=f"how many autonomous missions (at most {MAX_CALIBRATION_RUNS:,})",
    )
    p.add_argument(
        "--out", type=argtypes.path, required=True, metavar="FILE", help="JSON-lines output"
    )
    p.add_argument("--seed", type=argtypes.seed, default=1000, help="first seed (default 1000)")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    command = next((a for a in argv if not a.startswith("-")), None)
    try:
        parser = build_parser(selected=command)
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return EXIT_OK
        if args.be_quiet and args.be_verbose:  # one before the command, one after it
            parser.error("-q/--quiet and -v/--verbose are not allowed together")
        from executive import verbosity

        if args.be_verbose:
            verbosity.say_versions()
        if args.be_quiet and hasattr(args, "quiet"):  # a lab command's own progress switch
            args.quiet = True
        quiet = verbosity.quiet_stdout() if args.be_quiet else contextlib.nullcontext()
        with sigterm_interrupts(), quiet:
            status: int = args.handler(args)
        sys.stdout.flush()  # a closed pipe shows here, inside the handlers below
        return status
    except MissionError as exc:
        print(exc, file=sys.stderr)
        return EXIT_BAD_INPUT
    except BadInput as exc:
        print(f"executive {command}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"executive{' ' + command if command else ''}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader went away (`executive ... | head`): nothing more to say to
        # it. Point stdout at /dev/null so Python's exit flush stays quiet.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK

"""Monte Carlo sweeps: policies x operator profiles on common random numbers.

A sweep is a set of work units, one per (campaign, policy, operator). A
campaign is K missions in a row sharing one fresh in-memory model store
(seeded with the mission's calibration data), so the operator's practice
carries from one mission to the next. The seed of mission m of campaign c
depends only on the sweep seed, c and m, never on the policy or the
operator: every policy meets the same worlds and the same operator noise
(common random numbers), which is what makes paired differences between
policies meaningful.

Units go to an engine (executive/lab/engines.py) in chunks; each finished
chunk's rows are appended to `DIR/runs.jsonl` at once and flushed to disk,
so a killed sweep keeps every unit it finished. `resume` reads that file,
drops a unit cut short by the kill, and runs only the units that are
missing. The aggregation (executive/lab/report.py) reads the file back.

A damaged results file (a garbage, blank or NUL line, a row missing a key)
is read up to the damage by --resume, which says where it is and keeps the
damaged file aside; a damaged `sweep.json` is refused with its place. A sweep
has limits (`MAX_RUNS`, `MAX_CAMPAIGN`, `MAX_MISSIONS`), named when refused.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import hashlib
import json
import math
import os
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterator
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from arbitration.files import open_regular
from arbitration.policies import swept_policies
from executive import argtypes
from executive.errors import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, BadInput
from executive.outputs import check_output_folder
from executive.words import counted
from trees.events import DecisionEvent, Event

if TYPE_CHECKING:
    from arbitration.records import TrialRecord
    from arbitration.store import ModelStore
    from executive.lab.engines import Engine
    from executive.run import RunSpec
    from world import SimulatedOperator, World

RUNS_FILE = "runs.jsonl"
SPEC_FILE = "sweep.json"
LOCK_FILE = ".sweep.lock"  # held (flock) by the driver writing the folder
SUMMARY_FILE, CSV_FILE = "summary.json", "runs.csv"  # written by executive.lab.report
TIME_PLOT, REFERENCE_PLOT = "mission_time.png", "vs_reference_by_position.png"
WRITTEN = (SPEC_FILE, RUNS_FILE, SUMMARY_FILE, CSV_FILE, TIME_PLOT, REFERENCE_PLOT)
# What must agree for --resume to extend an existing sweep. The mission is
# pinned by its content, not its path, so a sweep resumes in another checkout.
PINNED = ("mission_sha256", "seed", "campaign")
MAX_RUNS = 100_000  # campaigns per (policy, operator)
MAX_CAMPAIGN = 1_000  # missions per campaign
MAX_MISSIONS = 10_000_000  # of the whole sweep
MAX_ROW_BYTES = 64 * 1024  # a row is ~500 bytes
ROW_KEYS = {"campaign": int, "mission": int, "policy": str, "operator": str, "status": str}


@dataclass(frozen=True)
class SweepSpec:
    mission: str  # absolute path, so workers anywhere find it
    runs: int  # campaigns per (policy, operator)
    policies: tuple[str, ...]
    operators: tuple[str, ...]
    seed: int = 0
    campaign: int = 1  # missions per campaign (K)
    # a PostgreSQL URL: each campaign's store a schema of its own there
    # (`unit_schema`) instead of in memory
    store: str | None = None

    def units(self) -> list[tuple[int, str, str]]:
        """Every (campaign, policy, operator), campaigns outermost so that a
        partial sweep has whole campaigns of every policy."""
        return [
            (c, policy, operator)
            for c in range(self.runs)
            for operator in self.operators
            for policy in self.policies
        ]

    def to_json(self) -> dict:
        """What the workers are sent (a sweep without a store has no key)."""
        fields = {**asdict(self), "policies": list(self.policies),
                  "operators": list(self.operators)}  # fmt: skip
        if self.store is None:
            del fields["store"]
        return fields


def unit_schema(spec: SweepSpec, campaign: int, policy: str, operator: str) -> str:
    """The schema of `spec.store` one campaign's store lives in: named by
    what pins the sweep (the mission's content, the seed, K) and the unit,
    readable (`sweep_3f2a91c0_c7_lookahead_novice_...`) and at most
    PostgreSQL's 63 bytes. One database holds one copy of a sweep's units:
    the same sweep run twice into one database writes the same schemas."""

    def slug(name: str) -> str:
        stem = os.path.splitext(os.path.basename(name))[0] if name.endswith(".yaml") else name
        words = "".join(c if c.isascii() and c.isalnum() else " " for c in stem.lower())
        return "_".join(words.split())[:12]

    pinned = hashlib.sha256(f"{_sha256(spec.mission)} {spec.seed} {spec.campaign}".encode())
    unit = hashlib.sha256(f"{campaign}\0{policy}\0{operator}".encode())
    return (f"sweep_{pinned.hexdigest()[:8]}_c{campaign}_{slug(policy)}_{slug(operator)}"
            f"_{unit.hexdigest()[:6]}")  # fmt: skip


@contextlib.contextmanager
def unit_store(spec: SweepSpec, schema: str | None) -> Iterator[ModelStore]:
    """A campaign's fresh store, seeded with the mission's calibration: in
    memory, or the new schema `schema` of `spec.store` (`unit_schema`: a
    unit that runs again gets its schema anew), so campaigns never read each other's trials and the
    rows are those of the in-memory store."""
    from arbitration.store_errors import StoreError
    from arbitration.store_pg import in_schema, make_fresh_schema
    from executive.run import open_store
    from trees.plan import load_plan

    plan = load_plan(spec.mission)
    location = None
    if spec.store is not None and schema is not None:
        try:
            make_fresh_schema(spec.store, schema)
        except StoreError as exc:
            raise BadInput(str(exc)) from None
        location = in_schema(spec.store, schema)
    with open_store(location, plan) as store:
        yield store


def mission_seed(sweep_seed: int, campaign: int, index: int) -> int:
    """The seed of mission `index` of `campaign`: the same for every policy
    and operator (common random numbers)."""
    state = np.random.SeedSequence([sweep_seed, campaign, index]).generate_state(1)
    return int(state[0])


def unit_key(row: dict) -> tuple[int, str, str]:
    return (int(row["campaign"]), row["policy"], row["operator"])


def mission_spec(
    spec: SweepSpec, campaign: int, mission: int, policy: str, operator: str
) -> RunSpec:
    """Mission `mission` (0-based) of a campaign: its seed, and the missions
    the campaign holds after it (the operator's schedule, which the
    lookahead counts)."""
    from executive.run import RunSpec

    return RunSpec(
        spec.mission,
        seed=mission_seed(spec.seed, campaign, mission),
        operator=operator,
        policy=policy,
        missions_ahead=spec.campaign - 1 - mission,
    )


def run_unit(spec: SweepSpec, campaign: int, policy: str, operator: str) -> list[dict]:
    """The K missions of one campaign under one policy and operator."""
    from executive.lab.bound import mission_bound
    from executive.run import MissionSession, RunCrashed, load_operator

    person = load_operator(operator)  # the simulated operator the bound knows of
    rows = []
    schema = None if spec.store is None else unit_schema(spec, campaign, policy, operator)
    with unit_store(spec, schema) as store:
        for m in range(spec.campaign):
            run = mission_spec(spec, campaign, m, policy, operator)
            seed = run.seed
            wall = time.perf_counter()
            promised = ExpectedSavings()
            with MissionSession.prepare(run, store=store, observers=[promised]) as session:
                bound = mission_bound(session.plan.root, session.world, person)
                try:
                    result = session.run()
                except RunCrashed as exc:
                    unit = f"campaign {campaign} mission {m} ({policy}, {operator}, seed {seed})"
                    raise RunCrashed(f"{unit}: {exc}", exc.cause, exc.bad_input) from None
            if result.status == "INTERRUPTED":
                raise KeyboardInterrupt
            s = result.summary
            looked_at, below = _trials_against_floors(store, result.run_id, session.world, person)
            rows.append(
                {
                    "campaign": campaign,
                    "mission": m,
                    "seed": seed,
                    "policy": policy,
                    "operator": operator,
                    "status": result.status,
                    "sim_time": result.sim_time,
                    "time_bound": bound,  # no policy's successful mission is shorter
                    "operator_time": s.operator_time,
                    "system_time": s.system_time,
                    "requests": s.requests,
                    "takeovers": s.takeovers,
                    "take_backs": s.take_backs,
                    "attempts": s.attempts,
                    "catastrophic": s.catastrophic,
                    "crane_jams": result.crane_jams,
                    "cost": s.cost(),  # with the failure price if the mission failed
                    "failure_cost": s.failure_cost(),
                    "wall_seconds": time.perf_counter() - wall,
                    # the operator's recorded trials, and how many fell below
                    # what their own work can take (world.floors): none should
                    "operator_trials": looked_at,
                    "trials_below_floor": below,
                    # what the lookahead's decisions expected to save over the
                    # myopic choice on its own model (only where they say)
                    **promised.row_fields(),
                    **({} if schema is None else {"store_schema": schema}),
                }
            )
    return rows


EXPECTED_SAVING = "expected_saving"  # a lookahead decision's term, and the row's sum of them


class ExpectedSavings:
    """An observer summing the `expected_saving` of a run's lookahead
    decisions (the seconds each expected its choice to save over the myopic
    choice on its own model: docs/lookahead.md). Decisions without the term
    (every other policy's, and the lookahead's before it logged one) add
    nothing, and a run none of whose decisions had it gets no row key, so
    such rows are byte-identical to what they were."""

    def __init__(self) -> None:
        self.savings: list[float] = []  # of the decisions that carried the term

    def callback(self, event: Event) -> None:
        if isinstance(event, DecisionEvent) and event.decision.lookahead is not None:
            saving = event.decision.lookahead.get(EXPECTED_SAVING)
            if isinstance(saving, int | float) and not isinstance(saving, bool):
                self.savings.append(float(saving))

    def flush(self) -> None:
        pass

    def row_fields(self) -> dict[str, float]:
        return {EXPECTED_SAVING: math.fsum(self.savings)} if self.savings else {}


def _trials_against_floors(
    store: ModelStore, run_id: str, world: World, person: SimulatedOperator
) -> tuple[int, int]:
    """(operator trials the run recorded, how many are shorter than the
    operator's floor at their task: the curve's infimum at the fastest pace
    their attempts there drew, world.floors.operator_floor). None should be:
    a trial is the operator's own working time, and nothing less."""
    from world.floors import operator_floor

    def task(t: TrialRecord) -> tuple[str, str]:
        return t.skill, json.dumps(dict(t.params or {}), sort_keys=True)

    trials = [t for t in store.trials(run_id=run_id) if t.operator is not None]
    attempts: Counter[tuple[str, str]] = Counter()
    for t in trials:
        attempts[task(t)] += len(t.attempts)
    done = [t for t in trials if t.completed]
    below = sum(
        1 for t in done
        if t.duration is not None and t.duration < operator_floor(
            world, t.skill, dict(t.params or {}), person, attempts[task(t)]) - 1e-6
    )
    return len(done), below


def run_chunk(job: tuple[dict, list[tuple[int, str, str]]]) -> list[dict]:
    """Worker entry point (module level, so every engine can ship it)."""
    spec_json, units = job
    spec = SweepSpec(
        **{
            **spec_json,
            "policies": tuple(spec_json["policies"]),
            "operators": tuple(spec_json["operators"]),
        }
    )
    rows: list[dict] = []
    for campaign, policy, operator in units:
        rows.extend(run_unit(spec, campaign, policy, operator))
    return rows


def check_spec(spec: SweepSpec) -> None:
    """Refuse bad input before anything runs (exit 2, a clear message)."""
    from executive.run import load_operator, policy_for
    from trees.plan import load_plan

    for option, value, limit in (
        ("runs", spec.runs, MAX_RUNS),
        ("campaign", spec.campaign, MAX_CAMPAIGN),
    ):
        if not 1 <= value <= limit:
            raise BadInput(
                f"--{option} must be at least 1 and at most {limit:,} (the limit), got {value}"
            )
    missions = spec.runs * spec.campaign * len(spec.policies) * len(spec.operators)
    if missions > MAX_MISSIONS:
        raise BadInput(
            f"the sweep would run {missions:,} missions (runs x campaign x policies x "
            f"operators), more than the limit of {MAX_MISSIONS:,}"
        )
    if not spec.policies:
        raise BadInput("--policies needs at least one policy")
    if not spec.operators:
        raise BadInput("--operators needs at least one operator")
    for what, names in (("policy", spec.policies), ("operator", spec.operators)):
        if len(set(names)) != len(names):
            raise BadInput(f"a {what} is named twice in {','.join(names)}")
    plan = load_plan(spec.mission)  # MissionError: located messages
    for name in spec.policies:
        policy_for(plan, name)
    for name in spec.operators:
        load_operator(name)
    if spec.store is not None:
        _check_store(spec.store)


def _check_store(url: str) -> None:
    """A sweep's --store is a PostgreSQL database the sweep can reach and
    make schemas in (a probe schema made and dropped)."""
    from arbitration.store_errors import StoreError
    from arbitration.store_pg import is_url, make_fresh_schema, shown

    if not is_url(url):
        raise BadInput(f"--store {url}: a sweep's store is a postgresql:// URL (each campaign "
                       "a schema of its own there); without --store each is in memory")
    try:
        import psycopg
    except ImportError:
        raise BadInput(f"{shown(url)}: a PostgreSQL store needs the psycopg driver: "
                       "pip install 'sliding-autonomy[postgres]'") from None

    probe = f"sweep_probe_{os.getpid()}"
    try:
        make_fresh_schema(url, probe)
        with psycopg.connect(url, autocommit=True, connect_timeout=10) as raw:
            raw.execute(f"DROP SCHEMA {probe}")
    except (StoreError, psycopg.Error) as exc:
        raise BadInput(str(exc)) from None


# -- the results file -------------------------------------------------------


class DamagedRows(ValueError):
    """A results file with a damaged line; `rows` are the whole ones before it."""

    def __init__(self, message: str, rows: list[dict], lines: int):
        super().__init__(message)
        self.rows = rows
        self.lines = lines  # how many lines the rows came from


def read_rows(path: str) -> Iterator[dict]:
    """The rows of a results file; a last line cut short by a kill is
    skipped. DamagedRows at a damaged line."""
    yield from _rows(path)[0]


def _rows(path: str) -> tuple[list[dict], int]:
    """The whole rows of a results file and how many lines they took (a
    cut-off last line is not counted); DamagedRows at a damaged line."""
    rows: list[dict] = []
    if not os.path.exists(path):
        return rows, 0
    with open_regular(path, "rb") as f:
        number = 0
        while True:
            raw = f.readline(MAX_ROW_BYTES + 1)
            if not raw:
                return rows, number
            number += 1
            if not raw.endswith(b"\n") and len(raw) <= MAX_ROW_BYTES:
                return rows, number - 1  # the write in progress when the sweep was killed
            problem = _row_problem(raw)
            if problem is None:
                rows.append(json.loads(raw))
                continue
            raise DamagedRows(f"{path}:{number}: {problem}", rows, number - 1)


def _row_problem(raw: bytes) -> str | None:
    if len(raw) > MAX_ROW_BYTES:
        return f"a line longer than {MAX_ROW_BYTES:,} bytes"
    try:
        row = json.loads(raw.decode("utf-8"))
    except RecursionError:
        return "damaged line (nested too deeply)"
    except (UnicodeDecodeError, ValueError):
        return "damaged line (not a JSON row)" if raw.strip() else "a blank line"
    if not isinstance(row, dict):
        return "damaged line (not a JSON object)"
    for key, kind in ROW_KEYS.items():
        value = row.get(key)
        if not isinstance(value, kind) or isinstance(value, bool):
            return f"a row whose {key!r} is missing or not {kind.__name__}"
    return None


def _repair(path: str, spec: SweepSpec) -> set[tuple[int, str, str]]:
    """Make the file hold whole units only, each run once (a kill can cut a
    chunk's write short); return the whole units. A damaged line ends the
    reading: the file as it was is kept beside as `runs.jsonl.damaged`
    (nothing is lost), the whole units before the damage stay, and stderr
    says where the damage is."""
    try:
        rows, _ = _rows(path)
    except DamagedRows as exc:
        rows = exc.rows
        kept_aside = _keep_aside(path)
        print(
            f"{exc}: read up to here; the file as it was is kept as {kept_aside}",
            file=sys.stderr,
        )
    with open_regular(path, "rb") as f:
        total = sum(1 for _ in f)
    missions: dict[tuple, set[int]] = {}
    for row in rows:
        missions.setdefault(unit_key(row), set()).add(int(row["mission"]))
    whole = {key for key, ms in missions.items() if ms == set(range(spec.campaign))}
    kept, seen = [], set()
    for row in rows:
        key = (*unit_key(row), int(row["mission"]))
        if key[:3] in whole and key not in seen:
            seen.add(key)
            kept.append(row)
    if len(kept) != total:
        _write_atomically(path, "".join(json.dumps(row) + "\n" for row in kept))
    return whole


def _keep_aside(path: str) -> str:
    """A copy of `path` at the first free `path.damaged[.N]`."""
    target, n = path + ".damaged", 1
    while os.path.exists(target):
        n += 1
        target = f"{path}.damaged.{n}"
    with open_regular(path, "rb") as source, open(target, "xb") as copy:
        copy.write(source.read())
    return target


def _write_atomically(path: str, text: str) -> None:
    """Write `text` aside, then rename it over `path`: a kill leaves the old
    file or the new one, never half of one."""
    temporary = path + ".tmp"
    with open(temporary, "w", encoding="utf-8") as out:
        out.write(text)
        out.flush()
        os.fsync(out.fileno())
    os.replace(temporary, path)


def _read_spec(path: str) -> dict:
    """The sweep.json of an earlier sweep; BadInput where it is damaged."""
    try:
        with open_regular(path, "rb") as f:
            raw = f.read(MAX_ROW_BYTES + 1)
    except OSError as exc:
        raise BadInput(f"{path}: cannot read: {exc.strerror}") from None
    if len(raw) > MAX_ROW_BYTES:
        raise BadInput(f"{path}: larger than {MAX_ROW_BYTES:,} bytes: not a sweep's spec")
    try:
        before = json.loads(raw.decode("utf-8"))
    except RecursionError:
        raise BadInput(f"{path}:1: damaged (nested too deeply)") from None
    except json.JSONDecodeError as exc:
        raise BadInput(f"{path}:{exc.lineno}:{exc.colno}: damaged ({exc.msg})") from None
    except (UnicodeDecodeError, ValueError):
        raise BadInput(f"{path}: damaged (not UTF-8 JSON)") from None
    if not isinstance(before, dict):
        raise BadInput(f"{path}: damaged (not a JSON object)")
    return before


def make_folder(out: str) -> None:
    """Create `out`, or check that it is a sweep's (or empty): the sweep
    writes summary.json, runs.csv and plots there, over files of the same
    names, so a folder of the user's is refused (as `run --log` refuses a
    file that is not a log)."""
    check_output_folder(
        out, "sweep folder", (SPEC_FILE, RUNS_FILE), ignored=(LOCK_FILE,), writes=WRITTEN
    )
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as exc:
        raise BadInput(f"{out}: cannot create the output folder: {exc.strerror}") from None
    if not os.access(out, os.W_OK):
        raise BadInput(f"{out}: cannot write there")


@contextlib.contextmanager
def folder_lock(out: str) -> Iterator[None]:
    """Make `out` (`make_folder`) and hold an exclusive lock on it while in
    this: a second driver on the same folder would run every unit again and
    append its rows beside the first's, so it refuses at once. The lock is
    the kernel's (flock): it goes with the process, kill -9 included."""
    make_folder(out)
    path = os.path.join(out, LOCK_FILE)
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as exc:
        raise BadInput(f"{path}: cannot open the sweep's lock: {exc.strerror}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise BadInput(
                f"{out}: another sweep is writing to this folder: wait for it to end, "
                "or choose another --out"
            ) from None
        yield
    finally:
        os.close(fd)  # releases the lock


def prepare(spec: SweepSpec, out: str, resume: bool) -> list[tuple[int, str, str]]:
    """Create or check `out`; return the units still to run."""
    make_folder(out)
    runs_path, spec_path = os.path.join(out, RUNS_FILE), os.path.join(out, SPEC_FILE)
    existing = os.path.exists(runs_path) and os.path.getsize(runs_path) > 0
    if existing and not resume:
        raise BadInput(f"{out} already holds a sweep: add --resume, or choose another --out")
    done: set = set()
    inputs = _input_digests(spec)
    if resume and os.path.exists(spec_path):
        before = _read_spec(spec_path)
        for key in PINNED:
            now = _sha256(spec.mission) if key == "mission_sha256" else getattr(spec, key)
            if before.get(key) != now:
                what = "mission file" if key == "mission_sha256" else key
                raise BadInput(
                    f"{out}: --resume with a different {what} "
                    f"({before.get(key)!r} there, {now!r} now)"
                )
        _check_same_inputs(out, before.get("inputs_sha256"), inputs)
        _check_nothing_left_out(out, before, spec)
    if existing:
        done = _repair(runs_path, spec)
    shown = spec.to_json()
    if spec.store is not None:
        from arbitration.store_pg import shown as without_password

        shown["store"] = without_password(spec.store)
    spec_text = json.dumps({**shown, "mission_sha256": _sha256(spec.mission),
                            "inputs_sha256": inputs}, indent=1)  # fmt: skip
    _write_atomically(spec_path, spec_text)
    return [u for u in spec.units() if u not in done]


def _check_nothing_left_out(out: str, before: dict, spec: SweepSpec) -> None:
    """A resume writes the folder's summary from what it is asked for: one
    asking for fewer policies, operators or campaigns than the folder holds
    would leave the others out of summary.json (their runs still there)."""
    for key, what in (("policies", "policy"), ("operators", "operator")):
        missing = [name for name in before.get(key, []) if name not in getattr(spec, key)]
        if missing:
            raise BadInput(
                f"{out}: --resume without the {what} {', '.join(missing)} the folder holds: "
                f"its summary would leave them out; name every {what} it holds (and any new "
                "ones), or choose another --out"
            )
    if isinstance(before.get("runs"), int) and spec.runs < before["runs"]:
        raise BadInput(
            f"{out}: --resume with --runs {spec.runs}, fewer than the {before['runs']} "
            "campaigns the folder holds: its summary would leave the others out"
        )


def _input_digests(spec: SweepSpec) -> dict[str, str]:
    """What else a sweep's runs read, by content: the mission's calibration
    data and each operator's profile file (name -> sha256)."""
    from executive.run import operator_file
    from trees.plan import load_plan

    digests = {}
    calibration = load_plan(spec.mission, need_calibration=False).calibration
    if calibration is not None and os.path.isfile(calibration):
        digests["calibration"] = _sha256(calibration)
    for operator in spec.operators:
        digests[f"operator {operator}"] = _sha256(operator_file(operator))
    return digests


def _check_same_inputs(out: str, before: dict | None, now: dict[str, str]) -> None:
    """--resume reads what the sweep began with: the same calibration data
    and, for every operator in both, the same profile file (an operator
    added now is new units, not a mix). A sweep from before the inputs were
    pinned has none to compare."""
    if not isinstance(before, dict):
        return
    changed = sorted(k for k in before.keys() & now.keys() if before[k] != now[k])
    if changed:
        raise BadInput(f"{out}: --resume with a different {', '.join(changed)} than the "
                       "sweep began with: its units would mix both; choose another --out")


def _sha256(path: str) -> str:
    with open_regular(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


MAX_CHUNK = 4  # units per chunk at most: a kill loses little


def chunked(units: list, size: int | None, workers: int) -> Iterator[list]:
    """`units` in chunks of `size`, or by default in guided chunks: each a
    share of what is left (1/(2*workers) of it, at most MAX_CHUNK), so the
    chunks shrink to single units at the end and every worker stays busy to
    the last (equal chunks leave one worker idle while another finishes)."""
    i = 0
    while i < len(units):
        left = len(units) - i
        n = size or max(1, min(MAX_CHUNK, math.ceil(left / (2 * workers))))
        yield units[i : i + n]
        i += n


def execute(
    spec: SweepSpec,
    out: str,
    engine: Engine,
    *,
    resume: bool = False,
    chunk: int | None = None,
    progress: Callable[[int, int, float], None] | None = None,
) -> dict[str, Any]:
    """Run the missing units of `spec` on `engine`, appending rows to
    `out/runs.jsonl` as each chunk finishes. Returns counts."""
    todo = prepare(spec, out, resume)
    spec_json = spec.to_json()
    jobs = ((spec_json, units) for units in chunked(todo, chunk, engine.workers))
    runs_path = os.path.join(out, RUNS_FILE)
    finished = 0
    start = time.perf_counter()
    with open(runs_path, "a", encoding="utf-8") as f:
        for rows in engine.map_unordered(run_chunk, jobs):
            f.write("".join(json.dumps(row) + "\n" for row in rows))
            f.flush()
            os.fsync(f.fileno())
            finished += len(rows) // spec.campaign
            if progress is not None:
                progress(finished, len(todo), time.perf_counter() - start)
    return {
        "units": len(spec.units()),
        "ran": len(todo),
        "skipped": len(spec.units()) - len(todo),
        "wall_seconds": time.perf_counter() - start,
    }


# -- the `executive sweep` command ---------------------------------------------

DEFAULT_OPERATORS = "novice,intermediate,expert"


def _names(text: str, what: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise BadInput(f"--{what} needs at least one name")
    return names


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("mission", metavar="MISSION")
    p.add_argument(
        "--runs",
        type=int,
        required=True,
        help=f"campaigns per policy and operator (at most {MAX_RUNS:,})",
    )
    policies = ",".join(swept_policies())  # the registry's (arbitration.policies.FAMILIES)
    p.add_argument("--policies", default=policies, help=f"default {policies}")
    p.add_argument("--operators", default=DEFAULT_OPERATORS, help=f"default {DEFAULT_OPERATORS}")
    p.add_argument("--seed", type=argtypes.seed, default=0, help="the sweep's seed (default 0)")
    p.add_argument(
        "--campaign",
        type=int,
        default=1,
        metavar="K",
        help="missions in a row sharing a store, so operators learn across them (default 1)",
    )
    p.add_argument(
        "--store",
        metavar="URL",
        help="a postgresql:// database to keep each campaign's store in, a schema of its own "
        "(named in its rows' store_schema; default: in memory)",
    )
    p.add_argument(
        "--out",
        type=argtypes.path,
        default="sweep",
        metavar="DIR",
        help="output folder (default sweep)",
    )
    p.add_argument("--engine", choices=("local", "dask"), default="local")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: cores)")
    scheduler = p.add_mutually_exclusive_group()  # one way to name the scheduler
    scheduler.add_argument(
        "--scheduler", metavar="ADDRESS", help="Dask scheduler (default: local cluster)"
    )
    scheduler.add_argument(
        "--scheduler-file", metavar="FILE", help="Dask scheduler named by its scheduler file"
    )
    p.add_argument(
        "--chunk",
        type=int,
        default=None,
        help="work units per task sent to a worker (default: shrinking shares of what is left)",
    )
    p.add_argument("--resume", action="store_true", help="run only what DIR does not hold yet")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def command(args: argparse.Namespace) -> int:
    from executive.examples import resolve_mission
    from executive.lab import report
    from executive.lab.engines import make_engine

    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers must be at least 1, got {args.workers}")
    if args.chunk is not None and args.chunk < 1:
        raise BadInput(f"--chunk must be at least 1, got {args.chunk}")
    spec = SweepSpec(
        mission=os.path.abspath(resolve_mission(args.mission)),
        runs=args.runs,
        policies=_names(args.policies, "policies"),
        operators=_names(args.operators, "operators"),
        seed=args.seed,
        campaign=args.campaign,
        store=args.store,
    )
    check_spec(spec)

    from executive.progress import ProgressLines

    lines = ProgressLines(sys.stderr)  # in place on a terminal, plain lines elsewhere

    def progress(done: int, total: int, seconds: float) -> None:
        if not args.quiet:
            lines.update(done, total, f"units, {seconds:.0f} s")

    from executive.run import RunCrashed

    with folder_lock(args.out):  # for the driver's life: the units and the summary
        engine = make_engine(args.engine, args.workers, args.scheduler, args.scheduler_file)
        try:
            counts = execute(spec, args.out, engine, resume=args.resume, chunk=args.chunk,
                             progress=progress)  # fmt: skip
        except BaseException as exc:
            engine.abort()
            if not args.quiet and lines.terminal:
                print(file=sys.stderr)
            kept = f"the units finished before it are in {args.out}/ (--resume runs the rest)"
            if isinstance(exc, RunCrashed):
                if exc.bad_input:
                    raise BadInput(str(exc)) from None
                print(f"executive sweep: {exc}; {kept}", file=sys.stderr)
                return EXIT_FAILED
            if isinstance(exc, BrokenProcessPool):  # a worker was killed (or ran out of memory)
                print(f"executive sweep: a worker process died; {kept}", file=sys.stderr)
                return EXIT_FAILED
            if isinstance(exc, KeyboardInterrupt):
                print(f"executive sweep: interrupted; {kept}", file=sys.stderr)
                return EXIT_INTERRUPTED
            raise
        engine.close()
        summary = report.write_outputs(spec, args.out, plots=not args.no_plots)
    print(report.table_text(summary))
    print(
        f"\n{counted(counts['ran'], 'unit')} run, {counts['skipped']} already done "
        f"({counted(spec.campaign, 'mission')} each) on {args.engine} with "
        f"{counted(engine.workers, 'worker')} "
        f"in {counts['wall_seconds']:.1f} s; results in {args.out}/"
    )
    return EXIT_OK

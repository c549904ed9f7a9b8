"""The learning-curve study on real people (`executive study --dataset CSV`):
the one-step-ahead error of the paper's predictor, of the lookahead's
per-operator model, of the curve families and of two baselines, on
recorded practice of a real task.

The data is a tidy CSV, one trial a row: `person,task,trial,time` (a
header in any column order; trials numbered 1..n within each person's
task, n up to MAX_TRIAL; times positive up to MAX_TIME, in one unit
throughout: every error is relative, so the unit cancels). Bad input is
reported as `path:line:col: message`, every problem of the file at once; a
file with no series of NEEDED trials (4: too few to score) is refused.

On each (person, task) series every predictor predicts trial j + 1 from
trials 1..j, as the simulated study does (executive/lab/study.py):

- `paper`: arbitration.learning.predict, the paper's piecewise N(j);
- the fits of arbitration.families.FAMILIES, from their minimum points;
- `lookahead`: arbitration.lookahead.TrialTimeModel's `predict(task, j+1)
  .time`, with the OTHER persons of the file as `others` (leave one person
  out), the person's other tasks in the file, whole, as `own` transfer, no
  mission priors, and `retries` of 1 attempt per trial, since a recorded
  time is one attempt; it alone can predict trial 1 (from the others);
- `mean so far` and `last trial`.

Errors are |prediction - actual| / actual. The overall table scores j >=
START (as the simulated study); each predictor's difference to the paper's
is the mean over persons of their paired difference, with a BCa bootstrap
interval over persons (executive.lab.report.campaign_interval).

`python -m executive.lab.practice RDA CSV` writes the shipped data set's
CSV from its original R file (missions/data/laptrain/README.md).
"""

from __future__ import annotations

import functools
import math
import os
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from arbitration.families import FAMILIES
from arbitration.files import open_regular
from arbitration.learning import predict
from arbitration.lookahead import Others, TrialTimeModel
from executive.errors import BadInput
from executive.words import counted
from trees.errors import MissionError, SourceError, did_you_mean
from trees.source import decode_utf8

if TYPE_CHECKING:
    from executive.lab.report import Interval

COLUMNS = ("person", "task", "trial", "time")
MAX_TRIAL = 1_000_000  # a trial number above it is refused (no one practises a million times)
MAX_TIME = 1e12  # a time above it is refused, in any unit: the fits overflow long before 1e308
START = 3  # the overall table scores predictions from this many trials seen
# The trials a series needs for every predictor to be scored on it: START
# seen (and each curve fit's points), and the trial they predict.
NEEDED = max(START, *(family.min_points for family in FAMILIES.values())) + 1
PAPER, LOOKAHEAD = "paper", "lookahead"
PREDICTORS = (PAPER, *FAMILIES, LOOKAHEAD, "mean so far", "last trial")
RETRIES = 1.0  # attempts per trial the lookahead's model is told: one recorded attempt


@dataclass(frozen=True)
class Series:
    """One person's trials of one task, trial 1 first."""

    person: str
    task: str
    times: tuple[float, ...]


@dataclass(frozen=True)
class PracticeData:
    path: str
    series: tuple[Series, ...]

    @functools.cached_property
    def persons(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(s.person for s in self.series))

    @functools.cached_property
    def tasks(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(s.task for s in self.series))

    @property
    def trials(self) -> int:
        return sum(len(s.times) for s in self.series)

    @functools.cached_property
    def by_person(self) -> dict[str, tuple[Series, ...]]:
        people: dict[str, list[Series]] = {}
        for s in self.series:
            people.setdefault(s.person, []).append(s)
        return {person: tuple(series) for person, series in people.items()}

    @functools.cached_property
    def _everyone(self) -> Others:
        every: dict[str, list[tuple[float, ...]]] = {task: [] for task in self.tasks}
        for s in self.series:
            every[s.task].append(s.times)
        return Others.of(every)

    @functools.cached_property
    def _others(self) -> dict[str, Others]:
        return {}

    def others_of(self, person: str) -> Others:
        """Every other person's series, summed (everyone's less theirs)."""
        if person not in self._others:
            theirs: dict[str, list[tuple[float, ...]]] = {}
            for s in self.by_person[person]:
                theirs.setdefault(s.task, []).append(s.times)
            self._others[person] = self._everyone.plus(theirs, -1)
        return self._others[person]


# -- reading the CSV -------------------------------------------------------------


def _fields(line: str) -> list[tuple[int, str]]:
    """(1-based column, stripped text) of each comma-separated field."""
    out, start = [], 0
    for piece in line.split(","):
        lead = len(piece) - len(piece.lstrip())
        out.append((start + lead + 1, piece.strip()))
        start += len(piece) + 1
    return out


def load_practice(path: str) -> PracticeData:
    """The CSV at `path`; BadInput if it cannot be read, MissionError with
    every located problem if it is not practice data."""
    try:
        with open_regular(path, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        raise BadInput(f"{path}: no such file") from None
    except OSError as exc:
        raise BadInput(f"{path}: cannot be read ({exc.strerror})") from None
    text = decode_utf8(path, raw, "utf-8-sig")
    lines = [line.rstrip("\r") for line in text.split("\n")]
    errors: list[SourceError] = []
    index = _header(path, lines[0], errors)
    if errors:
        raise MissionError(errors)
    series = _series(path, lines, index, errors)
    if errors:
        raise MissionError(errors)
    return PracticeData(path, tuple(series))


def _header(path: str, line: str, errors: list[SourceError]) -> dict[str, int]:
    """COLUMNS' field numbers in the header line (problems into `errors`)."""
    if not line.strip():
        errors.append(
            SourceError(
                path, 1, 1, f"no header: the first line names the columns {','.join(COLUMNS)}"
            )
        )
        return {}
    index: dict[str, int] = {}
    for i, (column, name) in enumerate(_fields(line)):
        if name in index:
            errors.append(SourceError(path, 1, column, f"column '{name}' twice"))
        elif name not in COLUMNS:
            message = (
                f"unknown column '{name}'{did_you_mean(name, COLUMNS)}; "
                f"the columns are {', '.join(COLUMNS)}"
            )
            errors.append(SourceError(path, 1, column, message))
        else:
            index[name] = i
    missing = [c for c in COLUMNS if c not in index]
    if missing:
        message = f"the header lacks {', '.join(missing)} (the columns are {', '.join(COLUMNS)})"
        errors.append(SourceError(path, 1, 1, message))
    return index


def _series(
    path: str, lines: list[str], index: dict[str, int], errors: list[SourceError]
) -> list[Series]:
    """The rows after the header as series (problems into `errors`)."""

    def error(line: int, column: int, message: str) -> None:
        errors.append(SourceError(path, line, column, message))

    width = len(_fields(lines[0]))
    seen: dict[tuple[str, str, int], int] = {}  # (person, task, trial) -> its line
    first_line: dict[tuple[str, str], int] = {}
    times: dict[tuple[str, str], dict[int, float]] = {}
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        if '"' in line:
            error(
                number,
                line.index('"') + 1,
                "quoted fields are not read: no quotes or commas inside a field",
            )
            continue
        fields = _fields(line)
        if len(fields) != width:
            error(number, 1, f"{len(fields)} fields; the header has {width}")
            continue
        (p_col, person), (t_col, task) = fields[index["person"]], fields[index["task"]]
        (k_col, trial_text), (x_col, time_text) = fields[index["trial"]], fields[index["time"]]
        trial, time = _trial(trial_text), _time(time_text)
        if not person:
            error(number, p_col, "no person")
        if not task:
            error(number, t_col, "no task")
        if trial is None:
            error(
                number,
                k_col,
                f"trial must be a whole number from 1 to {MAX_TRIAL}, got '{trial_text}'",
            )
        if time is None:
            error(
                number,
                x_col,
                f"time must be a positive number up to {MAX_TIME:g}, got '{time_text}'",
            )
        if not person or not task or trial is None or time is None:
            continue
        key = (person, task, trial)
        if key in seen:
            error(
                number,
                k_col,
                f"person {person}, task {task}: trial {trial} again (first on line {seen[key]})",
            )
            continue
        seen[key] = number
        first_line.setdefault((person, task), number)
        times.setdefault((person, task), {})[trial] = time
    if not seen and not errors:
        error(min(2, len(lines)), 1, "no trials: one row per trial after the header")
    series = []
    for (person, task), by_trial in times.items():
        gaps = _first_gaps(by_trial)
        if gaps:
            error(
                first_line[(person, task)],
                1,
                f"person {person}, task {task}: no trial "
                f"{', '.join(map(str, gaps[:5]))} (trials are numbered 1..n)",
            )
            continue
        series.append(Series(person, task, tuple(by_trial[k] for k in sorted(by_trial))))
    return series


def _first_gaps(by_trial: dict[int, float], shown: int = 5) -> list[int]:
    """The first `shown` trial numbers missing from 1..max(by_trial).

    Bounded by the rows, not by the numbers in them: the trials are distinct,
    so counting up from 1 passes at most len(by_trial) present ones before
    `shown` missing ones (a file with trials 1 and 1000000000 costs seven
    steps, not a list of a billion)."""
    gaps: list[int] = []
    k, top = 1, max(by_trial)
    while k <= top and len(gaps) < shown:
        if k not in by_trial:
            gaps.append(k)
        k += 1
    return gaps


def _trial(text: str) -> int | None:
    """A trial number 1..MAX_TRIAL, or None (checked by its digits before
    int() reads it: int() refuses over 4300 digits with its own error)."""
    if not (text.isascii() and text.isdigit()) or len(text) > len(str(MAX_TRIAL)):
        return None
    value = int(text)
    return value if 1 <= value <= MAX_TRIAL else None


def _time(text: str) -> float | None:
    """A time 0 < t <= MAX_TIME, or None: the curve fits sum times and their
    products, which overflow to inf (an OverflowError in fsum) near 1e308."""
    try:
        value = float(text)
    except ValueError:
        return None
    return value if 0 < value <= MAX_TIME else None


# -- the predictors ------------------------------------------------------------

Predictor = Callable[[PracticeData, Series, int], "float | None"]


def lookahead_model(data: PracticeData, series: Series, seen: int) -> TrialTimeModel:
    """The lookahead's model of `series.person` having done `seen` trials of
    `series.task`: their other tasks of the file whole, the other persons'
    series as the store's others (everyone's sums less the person's, so a
    model costs the same however many people the file holds)."""
    own = {s.task: s.times for s in data.by_person[series.person]}
    own[series.task] = series.times[:seen]
    return TrialTimeModel(
        own, data.others_of(series.person), {}, transfer=True,
        retries=dict.fromkeys(data.tasks, RETRIES),
    )  # fmt: skip




def _lookahead(data: PracticeData, series: Series, seen: int) -> float | None:
    prediction = lookahead_model(data, series, seen).predict(series.task, seen + 1)
    return None if prediction is None else prediction.time


def _on_times(fn: Callable[[tuple[float, ...]], float], minimum: int) -> Predictor:
    def predictor(data: PracticeData, series: Series, seen: int) -> float | None:
        return fn(series.times[:seen]) if seen >= minimum else None

    return predictor


def _paper(times: tuple[float, ...]) -> float:
    value = predict(times).value
    assert value is not None, "the paper's N(j) has a value once there is a trial"
    return value


def predictors() -> dict[str, Predictor]:
    """Every predictor of the study by name, in PREDICTORS' order."""
    out: dict[str, Predictor] = {PAPER: _on_times(_paper, 1)}
    for name, family in FAMILIES.items():
        out[name] = _on_times(family.predict_next, family.min_points)
    out[LOOKAHEAD] = _lookahead
    out["mean so far"] = _on_times(lambda ts: float(np.mean(ts)), 1)
    out["last trial"] = _on_times(lambda ts: ts[-1], 1)
    return out


# -- the study -----------------------------------------------------------------


def run_practice_study(data: PracticeData) -> dict:
    """Relative one-step-ahead errors on `data`: overall (j >= START), by
    trials seen, and each predictor against the paper's, paired by person.
    BadInput if no series is long enough to score (NEEDED trials), or if a
    number would not be finite: times so far apart, in orders of magnitude,
    that a prediction, an error or a mean overflows."""
    longest = max((len(s.times) for s in data.series), default=0)
    if longest < NEEDED:
        raise BadInput(
            f"{data.path}: too few trials: a series needs at least {NEEDED} to score the "
            f"predictors (predicting trial {NEEDED} from the {NEEDED - 1} before it), "
            f"and the longest here has {longest}"
        )
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            result = _study(data)
    except OverflowError:
        result = None
    if result is None or not all(math.isfinite(x) for x in _numbers(result)):
        low = min(min(s.times) for s in data.series)
        high = max(max(s.times) for s in data.series)
        raise BadInput(
            f"{data.path}: the times, from {low:g} to {high:g}, are too far apart to score: "
            "the predictions overflow (are they all in one unit?)"
        )
    return result


def _numbers(value: object) -> Iterator[float]:
    """Every float of a result, however deep."""
    if isinstance(value, float):
        yield value
    elif isinstance(value, dict | list):
        for item in value.values() if isinstance(value, dict) else value:
            yield from _numbers(item)


def _study(data: PracticeData) -> dict:
    # errors[predictor][(person, task, j)] -> relative error predicting trial j + 1
    errors: Errors = {p: {} for p in PREDICTORS}
    for name, predictor in predictors().items():
        for series in data.series:
            for seen in range(len(series.times)):
                value = predictor(data, series, seen)
                if value is not None:
                    actual = series.times[seen]
                    errors[name][(series.person, series.task, seen)] = abs(value - actual) / actual
    overall, by_trial, against = [], [], []
    for name in PREDICTORS:
        scored = [e for (_, _, j), e in errors[name].items() if j >= START]
        overall.append(
            {"predictor": name, "mean_relative_error": _mean(scored), "predictions": len(scored)}
        )
        for j in sorted({j for _, _, j in errors[name]}):
            at = [e for (_, _, k), e in errors[name].items() if k == j]
            by_trial.append(
                {
                    "predictor": name,
                    "trials_seen": j,
                    "predicting": j + 1,
                    "mean_relative_error": _mean(at),
                    "predictions": len(at),
                }
            )
    for name in PREDICTORS:
        if name != PAPER:
            interval = _paired(errors, name, PAPER, data.persons)
            against.append(
                {
                    "predictor": name,
                    "minus_paper": interval.mean,
                    "ci_low": interval.low,
                    "ci_high": interval.high,
                    "method": interval.method,
                }
            )
    scores = {
        name: _mean([e for (_, _, j), e in errors[name].items() if j >= START])
        for name in PREDICTORS
    }
    best, runner_up = sorted(PREDICTORS, key=lambda name: scores[name])[:2]
    margin = _paired(errors, best, runner_up, data.persons)
    return {
        "dataset": data.path,
        "persons": len(data.persons),
        "tasks": list(data.tasks),
        "series": len(data.series),
        "trials": data.trials,
        "trials_per_series": [
            min(len(s.times) for s in data.series),
            max(len(s.times) for s in data.series),
        ],
        "start": START,
        "lookahead": {
            "others": "the other people of the file (leave one person out)",
            "own": "the person's trials so far, and their other tasks of the file whole",
            "retries": RETRIES,
            "transfer": True,
            "priors": "none",
        },
        "predictors": list(PREDICTORS),
        "overall": overall,
        "by_trial": by_trial,
        "against_paper": against,
        "best": best,
        "best_against_runner_up": {
            "runner_up": runner_up,
            "difference": margin.mean,
            "ci_low": margin.low,
            "ci_high": margin.high,
            "method": margin.method,
        },
    }


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else math.nan


Errors = dict[str, dict[tuple[str, str, int], float]]  # predictor -> (person, task, j) -> error


def _paired(errors: Errors, mine: str, theirs: str, persons: tuple[str, ...]) -> Interval:
    """The mean over persons of (their mean error by `mine` - by `theirs`),
    from START trials seen, with its bootstrap interval over persons."""
    from executive.lab.report import campaign_interval

    a, b = _per_person(errors[mine], persons), _per_person(errors[theirs], persons)
    return campaign_interval(np.array([a[p] - b[p] for p in persons if p in a and p in b]))


def _per_person(errors: dict[tuple[str, str, int], float], persons: tuple[str, ...]) -> dict:
    """person -> mean error over their predictions from START trials seen."""
    mine: dict[str, list[float]] = {}
    for (p, _, j), e in errors.items():
        if j >= START:
            mine.setdefault(p, []).append(e)
    return {person: float(np.mean(mine[person])) for person in persons if person in mine}


def errors_by_trial(result: dict, predictor: str) -> dict[int, float]:
    """trials seen -> mean relative error of `predictor`."""
    return {
        r["trials_seen"]: r["mean_relative_error"]
        for r in result["by_trial"]
        if r["predictor"] == predictor
    }


def text(result: dict) -> str:
    overall = {r["predictor"]: r for r in result["overall"]}
    against = {r["predictor"]: r for r in result["against_paper"]}
    low, high = result["trials_per_series"]
    lines = [
        f"one-step-ahead relative error on real people: {result['dataset']}",
        f"{counted(result['persons'], 'person', 'people')}, "
        f"{counted(len(result['tasks']), 'task')}, {counted(result['trials'], 'trial')} "
        f"({low}..{high} a series); predicting trial {result['start'] + 1} on",
        f"{'predictor':14s}{'error':>8s}   minus paper, by person [95% interval]",
    ]
    for name in result["predictors"]:
        row = overall[name]
        cell = ""
        if name in against:
            a = against[name]
            cell = f"{a['minus_paper']:+.3f} [{a['ci_low']:+.3f}, {a['ci_high']:+.3f}]"
        lines.append(f"{name:14s}{row['mean_relative_error']:8.3f}   {cell}".rstrip())
    margin = result["best_against_runner_up"]
    lines.append(
        f"lowest error: {result['best']}; minus the next, {margin['runner_up']}, by person: "
        f"{margin['difference']:+.3f} [{margin['ci_low']:+.3f}, {margin['ci_high']:+.3f}]"
    )
    lines.append("")
    lines.append("error by trials seen:")
    for name in result["predictors"]:
        cells = " ".join(f"{j}:{e:.2f}" for j, e in errors_by_trial(result, name).items())
        lines.append(f"  {name:12s} {cells}")
    lookahead = result["lookahead"]
    lines.append(
        f"lookahead: others = {lookahead['others']}; own = {lookahead['own']}; "
        f"{lookahead['retries']:g} attempt per trial"
    )
    return "\n".join(lines)


# -- the shipped data set, from its original file --------------------------------

LAPTRAIN_TASK = "laparoscopy"


def read_data_frame(rda_path: str, name: str) -> dict[str, list[Any]]:
    """The columns of the data frame `name` in an R data file (`save()`'s
    .rda), by name in order, as lists of Python values, read by the rdata
    library (the `test` extra; imported here, so `executive study` needs it
    not). A warning of rdata's is an error here (a file it only guesses the
    format of, a class it would read as a stand-in): the data is read as
    stored or refused with a ValueError. A tibble is a data frame."""
    import warnings

    import rdata

    constructors: dict[str | bytes, Any] = {
        **rdata.conversion.DEFAULT_CLASS_MAP,
        **dict.fromkeys(("tbl_df", "tbl", "tbl_obs"), rdata.conversion.dataframe_constructor),
    }
    with open_regular(rda_path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            objects = rdata.read_rda(f, constructor_dict=constructors)
        except (Warning, ValueError, NotImplementedError) as error:
            raise ValueError(f"{rda_path}: not an R data file rdata reads: {error}") from None
    frame = objects.get(name)
    if frame is None or not hasattr(frame, "columns"):
        raise ValueError(f"{rda_path}: no data frame {name!r} (objects: {', '.join(objects)})")
    return {str(column): frame[column].tolist() for column in frame.columns}


def laptrain_csv(rda_path: str) -> str:
    """The tidy CSV of asymptote's `Laptrain` (missions/data/laptrain/): its
    columns Part, trial, Duration as person, trial, time, the task named
    LAPTRAIN_TASK, rows in the original order, times as stored."""
    columns = read_data_frame(rda_path, "Laptrain")
    rows = zip(columns["Part"], columns["trial"], columns["Duration"], strict=True)
    lines = [",".join(COLUMNS)]
    lines += [f"{part},{LAPTRAIN_TASK},{trial},{duration!r}" for part, trial, duration in rows]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2 or not os.path.isfile(args[0]):
        print("usage: python -m executive.lab.practice LAPTRAIN.rda OUT.csv", file=sys.stderr)
        return 2
    with open(args[1], "w", encoding="utf-8", newline="\n") as f:
        f.write(laptrain_csv(args[0]))
    print(f"{args[1]} written")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The learning-curve study: does the paper's logarithmic predictor earn its
place (Section 4.3: "predictive from trial 3, settled by about trial 10")?

Simulated operators of each curve family of world/operators.py (log, power
law, exponential), with parameters drawn around the shipped profiles and
lognormal trial noise of mean 1, produce series of trial times. On each
series every predictor makes one-step-ahead predictions: fit trials 1..j,
predict trial j+1. Predictors: the paper's piecewise predictor (`paper`:
mean, then the log fit from j = 3, then the plateau rule from j = 15) and
the fits of arbitration.families.FAMILIES (logarithmic, linear, quadratic,
exponential, power law). Errors are relative (|prediction - actual| /
actual), so operators of different speeds weigh alike. The `noise floor` is
the error of knowing the true curve: what no predictor can beat.

`executive study --dataset CSV` scores the same predictors, the lookahead's
per-operator model and two baselines on real people instead
(executive/lab/practice.py).
"""

from __future__ import annotations

import argparse
import json
import os
from collections.abc import Callable, Sequence

import numpy as np

from arbitration.families import FAMILIES
from arbitration.learning import predict
from executive import argtypes
from executive.errors import EXIT_OK, BadInput
from world.operators import ExponentialCurve, LogCurve, PowerCurve

START = 3  # every family can fit from here; the overall table scores j >= START
NOISE = 0.2  # lognormal sd of trial noise (the intermediate profile's)
CURVE_FAMILIES = ("log", "power", "exponential")
PREDICTORS = ("paper", *FAMILIES, "mean so far")
SETTLED = 0.05  # excess error (over the noise floor) that counts as settled

Curve = LogCurve | PowerCurve | ExponentialCurve
Predictor = Callable[[Sequence[float]], float]  # the next trial's time from those seen


def draw_curve(family: str, rng: np.random.Generator) -> Curve:
    first = float(rng.uniform(25.0, 100.0))
    if family == "log":
        return LogCurve(
            family="log",
            a=-first * float(rng.uniform(0.15, 0.3)),
            b=first,
            floor=first * float(rng.uniform(0.25, 0.4)),
        )
    asymptote = first * float(rng.uniform(0.3, 0.5))
    if family == "power":
        return PowerCurve(
            family="power", first=first, asymptote=asymptote, rate=float(rng.uniform(0.3, 0.7))
        )
    return ExponentialCurve(
        family="exponential",
        first=first,
        asymptote=asymptote,
        rate=float(rng.uniform(0.15, 0.4)),
    )


def _paper(seen: Sequence[float]) -> float:
    value = predict(seen).value
    assert value is not None, "the paper's N(j) has a value once there is a trial"
    return value


def _predictors() -> tuple[dict[str, Predictor], dict[str, int]]:
    out: dict[str, Predictor] = {"paper": _paper}
    for name, family in FAMILIES.items():
        out[name] = family.predict_next
    out["mean so far"] = lambda seen: float(np.mean(seen))
    minimum = {
        "paper": 1,
        **{name: f.min_points for name, f in FAMILIES.items()},
        "mean so far": 1,
    }
    return out, minimum


def run_study(operators: int = 100, trials: int = 20, seed: int = 0) -> dict:
    """Relative one-step-ahead errors, overall (j >= START) and by trial index."""
    predictors, minimum = _predictors()
    rng = np.random.default_rng([seed, 3])
    # errors[family][predictor][j] -> list of relative errors predicting trial j+1
    errors: dict[str, dict[str, list[list[float]]]] = {
        f: {p: [[] for _ in range(trials)] for p in (*PREDICTORS, "noise floor")}
        for f in CURVE_FAMILIES
    }
    for family in CURVE_FAMILIES:
        for _ in range(operators):
            curve = draw_curve(family, rng)
            truth = np.array([curve(k) for k in range(1, trials + 1)])
            noise = np.exp(rng.normal(-0.5 * NOISE**2, NOISE, size=trials))
            times = truth * noise
            for j in range(1, trials):
                actual, seen = times[j], times[:j].tolist()
                errors[family]["noise floor"][j].append(abs(truth[j] - actual) / actual)
                for name, p in predictors.items():
                    if j >= minimum[name]:
                        errors[family][name][j].append(abs(p(seen) - actual) / actual)
    overall, by_trial = [], []
    for family in CURVE_FAMILIES:
        for name in (*PREDICTORS, "noise floor"):
            scored = [e for j in range(START, trials) for e in errors[family][name][j]]
            overall.append(
                {"curve": family, "predictor": name, "mean_relative_error": float(np.mean(scored))}
            )
            for j in range(1, trials):
                if errors[family][name][j]:
                    by_trial.append(
                        {
                            "curve": family,
                            "predictor": name,
                            "trials_seen": j,
                            "predicting": j + 1,
                            "mean_relative_error": float(np.mean(errors[family][name][j])),
                        }
                    )
    return {
        "operators_per_family": operators,
        "trials": trials,
        "seed": seed,
        "noise_sd": NOISE,
        "start": START,
        "overall": overall,
        "by_trial": by_trial,
    }


def overall_table(result: dict) -> dict[str, dict[str, float]]:
    """curve -> predictor -> mean relative error."""
    out: dict[str, dict[str, float]] = {}
    for row in result["overall"]:
        out.setdefault(row["curve"], {})[row["predictor"]] = row["mean_relative_error"]
    return out


def _curve(result: dict, curve: str, predictor: str) -> dict[int, float]:
    return {
        r["trials_seen"]: r["mean_relative_error"]
        for r in result["by_trial"]
        if r["curve"] == curve and r["predictor"] == predictor
    }


def settled_at(result: dict, curve: str, predictor: str = "paper") -> int | None:
    """Trials seen from which the predictor's error stays within SETTLED of
    the noise floor (None: it never does)."""
    mine, floor = _curve(result, curve, predictor), _curve(result, curve, "noise floor")
    settled = None
    for j in sorted(mine, reverse=True):
        if mine[j] - floor[j] > SETTLED:
            break
        settled = j
    return settled


def predictive_from(result: dict, curve: str, predictor: str = "paper") -> int | None:
    """Trials seen from which the predictor beats the mean of the times so
    far at every later trial (None: never)."""
    mine, naive = _curve(result, curve, predictor), _curve(result, curve, "mean so far")
    start = None
    for j in sorted(mine, reverse=True):
        if mine[j] >= naive[j]:
            break
        start = j
    return start


def text(result: dict) -> str:
    table = overall_table(result)
    names = (*PREDICTORS, "noise floor")
    lines = [
        f"one-step-ahead relative error, trials {result['start'] + 1}..{result['trials']}, "
        f"{result['operators_per_family']} operators per curve family, noise sd "
        f"{result['noise_sd']}",
        f"{'curve':12s}" + "".join(f"{n:>13s}" for n in names),
    ]
    for curve, row in table.items():
        lines.append(f"{curve:12s}" + "".join(f"{row[n]:13.3f}" for n in names))
    lines.append("")
    lines.append("paper predictor's error by trials seen (relative; noise floor in brackets):")
    for curve in table:
        mine, floor = _curve(result, curve, "paper"), _curve(result, curve, "noise floor")
        cells = " ".join(f"{j}:{mine[j]:.2f}[{floor[j]:.2f}]" for j in sorted(mine))
        lines.append(f"  {curve:12s} {cells}")
        lines.append(
            f"  {'':12s} beats the mean so far from {predictive_from(result, curve)} trials "
            f"seen; within {SETTLED:.2f} of the noise floor from {settled_at(result, curve)}"
        )
    return "\n".join(lines)


def plot_by_trial(result: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(CURVE_FAMILIES), figsize=(13, 3.8), sharey=True)
    for ax, curve in zip(axes, CURVE_FAMILIES, strict=True):
        for name in (*PREDICTORS, "noise floor"):
            rows = [r for r in result["by_trial"] if r["curve"] == curve and r["predictor"] == name]
            style: dict[str, float | str] = {"lw": 2.2} if name == "paper" else {"lw": 1.0}
            if name == "noise floor":
                style["ls"] = ":"
            ax.plot([r["trials_seen"] for r in rows], [r["mean_relative_error"] for r in rows],
                    label=name, **style)  # fmt: skip
        ax.set_title(f"true curve: {curve}")
        ax.set_xlabel("trials seen (j)")
        ax.set_ylim(0, min(1.0, ax.get_ylim()[1]))
        ax.axvline(3, color="grey", lw=0.5)
        ax.axvline(10, color="grey", lw=0.5)
    axes[0].set_ylabel("mean relative error")
    axes[-1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# -- the `executive study` command ---------------------------------------------


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--operators", type=int, help="simulated operators per family (default 200)")
    p.add_argument("--trials", type=int, help="trials per operator (default 20)")
    p.add_argument("--seed", type=argtypes.seed, help="the simulation's seed (default 0)")
    p.add_argument(
        "--dataset",
        metavar="CSV",
        help="real people instead: a practice CSV (person,task,trial,time), e.g. "
        "missions/data/laptrain/laptrain.csv",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        help="write study.json and learning_error.png here (with --dataset: real.json)",
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def command(args: argparse.Namespace) -> int:
    if args.dataset is not None:
        return _practice_command(args)
    operators = 200 if args.operators is None else args.operators
    trials = 20 if args.trials is None else args.trials
    if operators < 1:
        raise BadInput(f"--operators must be at least 1, got {operators}")
    if trials < START + 2:
        raise BadInput(f"--trials must be at least {START + 2}, got {trials}")
    if args.out:
        _make_folder(args.out)  # checked before the study's minutes of work
    result = run_study(operators, trials, 0 if args.seed is None else args.seed)
    if args.out:
        with open(os.path.join(args.out, "study.json"), "w", encoding="utf-8") as f:
            json.dump(result, f, indent=1)
        plot_by_trial(result, os.path.join(args.out, "learning_error.png"))
    print(json.dumps(result) if args.json else text(result))
    return EXIT_OK


def _practice_command(args: argparse.Namespace) -> int:
    """`--dataset CSV`: the study on the real people of a practice CSV."""
    from executive.lab import practice

    simulated = [f"--{n}" for n in ("operators", "trials", "seed") if getattr(args, n) is not None]
    if simulated:
        raise BadInput(f"{', '.join(simulated)}: for simulated operators, not with --dataset")
    dataset = practice.load_practice(args.dataset)
    if args.out:
        _check_folder(args.out)  # before the study's work
    result = practice.run_practice_study(dataset)  # or BadInput, before a folder is made
    if args.out:
        _make_folder(args.out)
        with open(os.path.join(args.out, "real.json"), "w", encoding="utf-8") as f:
            json.dump(result, f, indent=1)
    print(json.dumps(result) if args.json else practice.text(result))
    return EXIT_OK


def _check_folder(path: str) -> None:
    """The study writes study.json, real.json and a plot into `path`: a
    new folder, an empty one or an earlier study's (the one rule of
    executive.outputs), never a folder of the user's."""
    from executive.outputs import check_output_folder

    check_output_folder(path, "study folder", ("study.json", "real.json"))


def _make_folder(path: str) -> None:
    """`path` checked (`_check_folder`) and made."""
    _check_folder(path)
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise BadInput(f"{path}: cannot create the output folder: {exc.strerror}") from None

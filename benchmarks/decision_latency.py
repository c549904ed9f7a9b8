"""Median decision latency of `principled` and `full` on data with d = 6 and
j = 50 (issue 2's target: well under a millisecond each).

    python benchmarks/decision_latency.py [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numpy as np

from arbitration.human import HumanHistory, HumanTrial
from arbitration.policies import Situation, get_policy
from arbitration.system import Attempt, SystemModel


def scenario(seed: int = 0) -> Situation:
    rng = np.random.default_rng(seed)
    attempts = []
    for _ in range(400):  # trials of a skill that fails more after each failure
        for failures in range(7):
            success = rng.random() < 0.6 / (1 + failures)
            attempts.append(Attempt(failures, bool(success), float(rng.uniform(10, 40))))
            if success:
                break
    system = SystemModel.from_attempts(attempts)
    assert system.d == 6, system.d
    times = [float(20 + 60 / math.sqrt(k) * rng.uniform(0.8, 1.2)) for k in range(1, 51)]
    trials: list[HumanTrial] = []
    for k, t in enumerate(times):  # one task each; some failed once or twice first
        task = ("bench", f"task{k}")
        for _ in range(int(rng.choice([0, 0, 0, 1, 2]))):
            trials.append(HumanTrial(t / 2, prediction=t, completed=False, task=task))
        trials.append(HumanTrial(t, prediction=t * rng.uniform(0.7, 1.3), task=task))
    return Situation(2, system, HumanHistory(tuple(trials)))


def median_latency_us(policy_name: str, situation: Situation, repeats: int = 2000) -> float:
    policy = get_policy(policy_name, take_back=3.0)
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        policy.decide(situation)
        samples.append(time.perf_counter() - start)
    return statistics.median(samples) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    situation = scenario()
    figures = {f"{p}_decision_us_median": median_latency_us(p, situation)
               for p in ("principled", "full")}  # fmt: skip
    if args.json:
        print(json.dumps(figures))
    else:
        for name, value in figures.items():
            print(f"{name:32s} {value:8.1f} us")


if __name__ == "__main__":
    main()

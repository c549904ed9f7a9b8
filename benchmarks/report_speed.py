"""Wall time of aggregating the committed evaluation (8,400 runs, BCa
intervals over 100 campaigns for every row), without running anything.

    python benchmarks/report_speed.py [--json]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from executive.lab import report
from executive.lab.sweep import RUNS_FILE, SweepSpec, read_rows
from executive.run import chosen_prices
from trees.plan import load_plan

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    folder = ROOT / "evaluation" / "square"
    saved = json.loads((folder / "sweep.json").read_text())
    spec = SweepSpec(
        mission=str(ROOT / "missions" / "square.yaml"),
        runs=saved["runs"],
        policies=tuple(saved["policies"]),
        operators=tuple(saved["operators"]),
        seed=saved["seed"],
        campaign=saved["campaign"],
    )
    rows = list(read_rows(str(folder / RUNS_FILE)))
    prices = chosen_prices(load_plan(spec.mission))
    start = time.perf_counter()
    summary = report.summarize(spec, rows, prices)
    seconds = time.perf_counter() - start
    figures = {"runs": len(rows), "rows": len(summary["rows"]), "summarize_seconds": seconds}
    text = f"{figures['runs']} runs, {figures['rows']} table rows summarized in {seconds:.2f} s"
    print(json.dumps(figures) if args.json else text)


if __name__ == "__main__":
    main()

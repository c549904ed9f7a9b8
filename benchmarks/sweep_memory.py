"""Peak memory of a sweep's driver and workers as the sweep grows: memory
must stay flat (results stream to disk; only a few chunks are in flight).

    python benchmarks/sweep_memory.py [--runs 2000] [--small 50] [--workers 2] [--json]

Runs two sweeps of the square (policy autonomous, operator expert, one
mission per campaign), of `--small` and `--runs` missions, each in a fresh
process, and reports each one's peak resident memory (driver, and the
largest worker) and their ratio. The 2000-run figure takes about
2000 x 0.5 s / workers of wall time; the default is 400.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

DRIVER = """
import json, resource, sys, tempfile
from executive.engines import LocalEngine
from executive.report import write_outputs
from executive.sweep import SweepSpec, execute
runs, workers = int(sys.argv[1]), int(sys.argv[2])
spec = SweepSpec(mission=sys.argv[3], runs=runs, policies=("autonomous",),
                 operators=("expert",), seed=0, campaign=1)
engine = LocalEngine(workers)
with tempfile.TemporaryDirectory() as out:
    counts = execute(spec, out, engine)
    engine.close()
    write_outputs(spec, out, plots=False)
print(json.dumps({
    "runs": runs,
    "wall_seconds": counts["wall_seconds"],
    "driver_peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    "worker_peak_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024,
}))
"""


def measure(runs: int, workers: int) -> dict:
    mission = str(ROOT / "missions" / "square.yaml")
    done = subprocess.run(
        [sys.executable, "-c", DRIVER, str(runs), str(workers), mission],
        cwd=ROOT, capture_output=True, text=True, check=True,
    )  # fmt: skip
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=400)
    p.add_argument("--small", type=int, default=50)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    small, large = measure(a.small, a.workers), measure(a.runs, a.workers)
    figures = {
        "small": small,
        "large": large,
        "driver_memory_ratio": large["driver_peak_mb"] / small["driver_peak_mb"],
        "worker_memory_ratio": large["worker_peak_mb"] / small["worker_peak_mb"],
    }
    if a.json:
        print(json.dumps(figures))
    else:
        for f in (small, large):
            print(
                f"{f['runs']:5d} runs: {f['wall_seconds']:7.1f} s, driver peak "
                f"{f['driver_peak_mb']:.0f} MB, largest worker {f['worker_peak_mb']:.0f} MB"
            )
        print(
            f"driver memory ratio {figures['driver_memory_ratio']:.2f}, "
            f"worker {figures['worker_memory_ratio']:.2f} (flat: close to 1)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

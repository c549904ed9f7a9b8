"""The `lookahead`'s logs over many inputs, held by digest: a speed-up of
its decision path must leave every one byte-identical (docs/lookahead.md,
"Cost"). The committed reference logs (test_reference_logs.py) show a diff
where one changes; these cover more ground than could be committed whole:
five operators x two seeds x no mission or three scheduled after, a
campaign of three missions on one store per operator, and the parallel
mission per operator. Each log is normalised as the reference logs are,
then digested (SHA-256).

A change that is meant to change these logs regenerates the digests, and
says so in its commit and its note:

    python -m tests.executive.test_lookahead_digests
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import pytest

from executive.run import RunSpec, run_once
from tests.executive.test_reference_logs import REFERENCE, ROOT, normalised

DIGESTS = REFERENCE / "lookahead_digests.json"
SQUARE = str(ROOT / "missions" / "square.yaml")
PARALLEL = str(ROOT / "missions" / "square_parallel.yaml")
OPERATORS = ("novice", "intermediate", "expert", "noisy", "tired")

# name: the missions of one store, in order, as (mission, seed, missions ahead)
CASES: dict[str, tuple[tuple[str, int, int], ...]] = {
    **{f"{op}-seed{seed}-ahead{ahead}": ((SQUARE, seed, ahead),)
       for op in OPERATORS for seed in (1, 2) for ahead in (0, 3)},
    **{f"{op}-campaign": tuple((SQUARE, 10 + m, 2 - m) for m in range(3)) for op in OPERATORS},
    **{f"{op}-parallel": ((PARALLEL, 5, 1),) for op in OPERATORS},
}  # fmt: skip


def digests(name: str, directory: Path) -> list[str]:
    """The digest of each of the case's logs, in order."""
    operator = name.partition("-")[0]
    store, found = directory / f"{name}.sqlite", []
    for index, (mission, seed, ahead) in enumerate(CASES[name]):
        log = directory / f"{name}.{index}.jsonl"
        spec = RunSpec(mission, seed=seed, operator=operator, policy="lookahead",
                       missions_ahead=ahead)  # fmt: skip
        run_once(spec, store=str(store), log_path=str(log))
        found.append(hashlib.sha256(normalised(log).encode()).hexdigest())
    return found


@pytest.mark.slow
def test_every_lookahead_log_is_the_one_digested(tmp_path):
    expected = json.loads(DIGESTS.read_text(encoding="utf-8"))
    assert sorted(expected) == sorted(CASES)
    changed = [name for name in sorted(CASES) if digests(name, tmp_path) != expected[name]]
    assert changed == [], f"these lookahead logs changed: {changed}"


if __name__ == "__main__":  # regenerate the digests
    import tempfile

    with tempfile.TemporaryDirectory() as scratch:
        found = {name: digests(name, Path(scratch)) for name in sorted(CASES)}
    DIGESTS.write_text(json.dumps(found, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"wrote {DIGESTS} ({len(found)} cases)", file=sys.stderr)

"""Calibration: autonomous-only runs of a mission whose system attempts
become the system model's data (JSON lines, the store's format).

Every task runs under the `autonomous` policy, so the data are the system's
own attempts with their failure counts, as Eq 2 needs them. Pre-scripted
operator tasks (the grasp) stay the operator's, and the operator never takes
control on their own, so no autonomous attempt is cut short. A run whose
task gives up (a stuck crane nobody frees) still contributes what it did.
"""

from __future__ import annotations

import os

from executive.errors import BadInput
from executive.examples import default_profiles
from executive.outputs import check_output, first_line_has, make_parent
from executive.run import RunSpec, open_store, run_once
from trees.plan import load_plan

CALIBRATION_OPERATOR = "expert"


def calibrate(mission: str, runs: int, out: str, seed: int = 0) -> dict:
    """Run `mission` `runs` times from `seed` on; write the system's trials
    to `out`. Returns counts for the caller to print."""
    if runs < 1:
        raise BadInput(f"--runs must be at least 1, got {runs}")
    plan = load_plan(mission, need_calibration=False)
    # The data is written aside and renamed into place (export_jsonl), over
    # nothing the command reads, over no file of another kind and never over
    # a FIFO or a device (what is there is said first, the folder's rights next).
    check_output(
        out,
        "calibration file",
        {"mission": plan.path, "operator profile": default_profiles()},
        is_own_kind=first_line_has(("skill", "attempts")),  # a trial, not a run log
    )
    try:
        make_parent(out)  # its folders, as --log and report -o make theirs
    except (FileExistsError, NotADirectoryError):
        raise BadInput(f"{out}: a file is where its folder goes") from None
    except OSError as exc:
        raise BadInput(f"{out}: cannot make its folder: {exc.strerror}") from None
    directory = os.path.dirname(os.path.abspath(out))
    if not os.access(directory, os.W_OK):
        raise BadInput(f"{out}: cannot write there (the folder {directory} is not writable)")
    statuses: dict[str, int] = {}
    with open_store(None, plan, calibrate=False) as store:
        for i in range(runs):
            spec = RunSpec(
                mission,
                seed=seed + i,
                operator=CALIBRATION_OPERATOR,
                policy="autonomous",
                takeovers=False,
                need_calibration=False,
            )
            result = run_once(spec, store=store)
            statuses[result.status] = statuses.get(result.status, 0) + 1
        trials = store.export_jsonl(out, operator=None)
        attempts = sum(len(store.system_attempts(a, s)) for a, s in store.skills())
    return {
        "runs": runs,
        "statuses": statuses,
        "trials": trials,
        "attempts": attempts,
    }

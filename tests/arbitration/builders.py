"""Well-formed trial records for the store's, the records' and the
calibration format's tests."""

from __future__ import annotations

from arbitration.records import AttemptRecord, TrialRecord


def trial(
    outcomes, durations=None, operator=None, run_id="run-1", skill="manipulator.dock", t0=0.0, **kw
) -> TrialRecord:
    """A well-formed trial from its outcomes; completed follows the last one."""
    durations = durations or [10.0 + i for i in range(len(outcomes))]
    attempts, t = [], t0
    for i, (outcome, d) in enumerate(zip(outcomes, durations, strict=True)):
        attempts.append(AttemptRecord(i, outcome, d, t))
        t += d
    agent = skill.split(".")[0]
    return TrialRecord(
        run_id, agent, skill, operator, tuple(attempts), completed=outcomes[-1] == "success", **kw
    )


def mixed_records() -> list[TrialRecord]:
    """System and operator trials of two skills, with awkward floats."""
    return [
        trial(
            ["failure", "catastrophic", "success"],
            [20.1, 3.3, 27.9],
            run_id="calib-0001",
            node="square/side[0]/dock_first",
            params={"side": 0, "end": "first"},
        ),
        trial(["failure"], [0.1 + 0.2], run_id="calib-0002", t0=12.5),
        trial(
            ["success"],
            [41.0],
            operator="alice",
            prediction=1 / 3,
            run_id="m-1",
            duration=44.25,
            params={"gain": 0.5, "careful": True},
        ),
        trial(
            ["failure", "success"], [1e-9, 1e9], operator="bob", run_id="m-1", skill="crane.lift"
        ),
    ]

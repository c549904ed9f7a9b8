"""The inputs of a run, each checked before anything runs (a BadInput says
what is wrong): the operator (a profile of the bundled operators.yaml or a
file's, holding every skill the mission may ask of them), the policy with
the mission's prices and take-back, and the model store, seeded with the
mission's calibration data (imported once per process and file version,
and set aside, never reused, by a forked process).

`executive.run.MissionSession.prepare` reads them; their names are
imported from executive/run.py too.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import replace

from arbitration.calibration import read_trials
from arbitration.checks import did_you_mean
from arbitration.context import ParamValue
from arbitration.cost import Prices
from arbitration.policies import Policy, get_policy
from arbitration.records import TrialRecord
from arbitration.store import ModelStore
from arbitration.store_errors import StoreError
from executive.errors import BadInput
from executive.examples import default_profiles
from trees.errors import MissionError
from trees.plan import Plan
from trees.profiles import load_operator_profiles
from world import SimulatedOperator

CALIBRATION_PREFIX = "calibration:"


def load_operator(spec: str) -> SimulatedOperator:
    """`NAME` from the bundled operators.yaml, or `FILE.yaml:NAME`; a
    MissionError locates every problem of the file."""
    if ":" in spec:
        path, name = spec.rsplit(":", 1)
    else:
        path, name = default_profiles(), spec
    profiles = load_operator_profiles(path)
    if name not in profiles:
        known = f"{did_you_mean(name, profiles)} (profiles: {', '.join(profiles)})"
        raise BadInput(f"{path}: no operator profile '{name}'{_as_file(spec) or known}")
    return SimulatedOperator(profiles[name], name)


def _as_file(spec: str) -> str:
    """For an `--operator NAME` that names a file: how to take its
    profiles (those it holds, if it is a profile file); else ''."""
    if ":" in spec or not (os.path.isfile(spec) or spec.endswith((".yaml", ".yml"))):
        return ""
    hint = "; for a profile of a file, write FILE.yaml:NAME"
    try:
        names = list(load_operator_profiles(spec))
    except MissionError:
        return hint
    return f"{hint}, e.g. {spec}:{names[0]} (its profiles: {', '.join(names)})"


def operator_file(spec: str) -> str:
    """The profile file an `--operator` spec reads."""
    return spec.rsplit(":", 1)[0] if ":" in spec else default_profiles()


def check_operator_skills(operator: SimulatedOperator, spec: str, plan: Plan) -> None:
    """Every skill an operator may be asked to do must be in their profile."""
    missing = sorted(
        {t.skill for t in plan.tasks() if t.mode != "autonomous"}
        - {f"{agent}.{action}" for agent, actions in operator.profile.skills.items()
           for action in actions}
    )  # fmt: skip
    if missing:
        raise BadInput(
            f"{operator_file(spec)}: operator profile '{operator.name}' has no "
            f"{', '.join(missing)}, which the mission {plan.path} uses"
        )


def chosen_prices(plan: Plan) -> Prices:
    return Prices(**plan.mission.policy.prices.model_dump())


def policy_for(plan: Plan, name: str | None) -> Policy:
    """The policy `name` (the mission's own by default) with its settings."""
    settings = plan.mission.policy
    prices = chosen_prices(plan)
    take_back = settings.take_back if settings.take_back is not None else math.inf
    try:
        chosen = settings.name if name is None else name  # "" is no policy, not the default
        return get_policy(chosen, prices=prices, take_back=take_back)
    except ValueError as exc:
        raise BadInput(str(exc)) from None


def open_store(path: str | None, plan: Plan, calibrate: bool = True) -> ModelStore:
    """The model store, seeded with the mission's calibration data if it has
    none yet (a fresh in-memory store by default, so runs reproduce). A
    fresh store is a copy of one the calibration was imported into once per
    process (a sweep's worker makes hundreds of them)."""
    if path is None and calibrate and plan.calibration:
        return _calibrated(plan, plan.calibration).copy_in_memory()
    try:
        store = ModelStore(":memory:" if path is None else path)
    except StoreError as exc:
        raise BadInput(str(exc)) from None
    # A cheap look first (most runs find the calibration there); the import
    # looks again in its own write transaction, for runs starting at once.
    calibrated = any(r.startswith(CALIBRATION_PREFIX) for r in store.runs())
    if calibrate and plan.calibration and not calibrated:
        try:
            store.record_trials_once(
                calibration_trials(plan, plan.calibration), CALIBRATION_PREFIX
            )
        except ValueError as exc:
            store.close()
            raise BadInput(str(exc)) from None
    return store


def calibration_trials(plan: Plan, calibration: str) -> list[TrialRecord]:
    """The trials of the calibration data (run ids prefixed), each with its
    task's params. Data written before trials kept their params has none:
    such a trial gets the params of the plan's task of its node and skill
    (node ids are stable paths, so the node names the task the trial was
    of), and keeps none if the plan has no such task (another mission's
    data): it then counts for its skill's model only, not for a context's."""
    records = read_trials(calibration, run_id_prefix=CALIBRATION_PREFIX)
    params: dict[tuple[str | None, str], Mapping[str, ParamValue]] = {
        (task.id, task.skill): task.params for task in plan.tasks()
    }
    return [
        replace(r, params=params[r.node, r.skill])
        if r.params is None and (r.node, r.skill) in params
        else r
        for r in records
    ]


_CALIBRATED: dict[tuple[object, ...], ModelStore] = {}
# The stores a forked process inherited: SQLite says a connection must not
# be used across fork(), so the child reads the calibration afresh and keeps
# these, untouched (not even closed), for as long as it lives.
_INHERITED: list[ModelStore] = []


def _set_inherited_stores_aside() -> None:
    _INHERITED.extend(_CALIBRATED.values())
    _CALIBRATED.clear()


os.register_at_fork(after_in_child=_set_inherited_stores_aside)


def _calibrated(plan: Plan, calibration: str) -> ModelStore:
    """An in-memory store holding `calibration`'s trials, imported once per
    process, file version (its path, size and modification time) and the
    plan's tasks (whose params the trials may take, whose contexts' models
    are built before the first copy)."""
    try:
        info = os.stat(calibration)
    except OSError as exc:
        raise BadInput(f"{calibration}: cannot read the calibration data: {exc.strerror}") from None
    tasks = plan.tasks()
    key = (
        os.path.abspath(calibration),
        info.st_size,
        info.st_mtime_ns,
        tuple((t.id, t.skill, tuple(t.params.items()), tuple(t.context)) for t in tasks),
    )
    if key not in _CALIBRATED:
        store = ModelStore(":memory:")
        try:
            store.record_trials(calibration_trials(plan, calibration))
        except ValueError as exc:
            store.close()
            raise BadInput(str(exc)) from None
        # every copy starts with the system models built, those of contexts too
        store.warm((t.agent, t.skill, t.context) for t in tasks if t.context)
        _CALIBRATED[key] = store
    return _CALIBRATED[key]

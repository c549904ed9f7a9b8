"""The store's in-memory reads: what a store object serves after its own
writes (appended to its cache) is exactly what a fresh read of the file
gives, the models of task contexts included, and another connection's
commit is seen at once; on both backends (tests/conftest.py's `locate`)."""

from __future__ import annotations

import math
import random

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arbitration import system
from arbitration.store import ModelStore
from tests.arbitration.builders import trial

DOCK = ("manipulator", "manipulator.dock")
OUTCOME_CHAINS = st.lists(
    st.sampled_from(["failure", "catastrophic"]), max_size=3
).map(lambda fails: [*fails, "success"]) | st.just(["failure"])
TRIALS = st.lists(
    st.tuples(
        st.sampled_from([None, "ann", "bob"]),
        OUTCOME_CHAINS,
        st.floats(0.5, 90.0),
        st.sampled_from([None, "m/dock", "m/other"]),  # the task's node (None: unknown)
        st.sampled_from(  # its params (None: unknown)
            [None, {"end": "first"}, {"end": "second", "side": 1}, {"end": "first", "side": 1}]
        ),
    ),
    min_size=1,
    max_size=12,
)


CONTEXTS = ({"end": "first"}, {"end": "second"}, {"side": 1, "end": "first"}, {"side": 2})


def groups(store: ModelStore, context=None):
    model = store.system_model(*DOCK, context)
    return model and model.groups


def reads(store: ModelStore) -> tuple:
    return (
        store.system_attempts(*DOCK),
        groups(store),
        *(store.system_attempts(*DOCK, c) for c in CONTEXTS),
        *(groups(store, c) for c in CONTEXTS),
        store.human_history("ann", *DOCK),
        store.human_history("bob", *DOCK),
        store.first_trial_mean(*DOCK, excluding="ann"),
        store.first_trial_mean(*DOCK),
    )


_EXAMPLE = iter(range(10**6))


# `locate` gives a new store for each new name, so one function-scoped
# fixture serves every example
@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(TRIALS)
def test_reads_after_own_writes_are_what_the_file_holds(locate, trials):
    path = locate(f"s{next(_EXAMPLE)}.sqlite")  # a fresh store for each example
    with ModelStore(path) as store:
        reads(store)  # fill the cache before the writes, so they append to it
        for n, (operator, outcomes, duration, node, params) in enumerate(trials):
            prediction = duration / 2 if operator else None
            durations = [duration + i for i in range(len(outcomes))]
            record = trial(
                outcomes,
                durations,
                operator=operator,
                run_id=f"r{n // 3}",
                prediction=prediction,
                node=node,
                params=params,
            )
            store.record_trials([record])
            if n % 3 == 0:
                reads(store)
        cached = reads(store)
    with ModelStore(path) as fresh:
        assert reads(fresh) == cached


def test_another_connections_commit_is_seen_at_once(locate):
    path = locate("s.sqlite")
    rng = random.Random(4)
    with ModelStore(path) as mine, ModelStore(path) as theirs:
        mine.record_trials([trial(["success"], [30.0], operator="ann", run_id="a")])
        mine.record_trials([trial(["success"], [8.0], run_id="a", params={"end": "first"})])
        before = reads(mine)
        durations = [rng.uniform(5, 50) for _ in range(2)]
        theirs.record_trials([trial(["failure", "success"], durations, operator="ann",
                                    run_id="b")])  # fmt: skip
        theirs.record_trials([trial(["success"], [12.0], operator="bob", run_id="c")])
        context_before = groups(mine, CONTEXTS[0])
        theirs.record_trials([trial(["failure"], [3.0], run_id="c", params={"end": "first"})])
        assert groups(mine, CONTEXTS[0]) != context_before
        after = reads(mine)
        assert after != before
        assert after == reads(theirs)
        assert mine.human_history("ann", *DOCK).times == (30.0, math.fsum(durations))
        assert mine.first_trial_mean(*DOCK, excluding="ann") == 12.0


def test_inside_one_state_the_lookups_read_the_store_as_it_was_when_it_began(locate):
    path = locate("s.sqlite")
    with ModelStore(path) as mine, ModelStore(path) as theirs:
        mine.record_trials([trial(["success"], [30.0], operator="ann", run_id="a")])
        with mine.one_state():
            assert mine.human_history("ann", *DOCK).times == (30.0,)
            theirs.record_trials([trial(["success"], [20.0], operator="ann", run_id="b")])
            assert mine.human_history("ann", *DOCK).times == (30.0,)  # as it began
            mine.record_trials([trial(["success"], [25.0], operator="ann", run_id="a")])
            assert mine.human_history("ann", *DOCK).times == (30.0, 25.0)  # its own writes
        # after it, the other connection's commit is read (in the order of the file)
        assert mine.human_history("ann", *DOCK).times == (30.0, 20.0, 25.0)
        with mine.one_state():  # and a state that begins after a commit sees it
            theirs.record_trials([trial(["success"], [15.0], operator="ann", run_id="b")])
        with mine.one_state():
            assert mine.human_history("ann", *DOCK).times == (30.0, 20.0, 25.0, 15.0)


def test_an_in_memory_copy_holds_the_same_and_goes_its_own_way(locate):
    path = locate("s.sqlite")
    with ModelStore(path) as original:
        calibration = trial(["failure", "success"], [3.0, 4.0], run_id="calibration:1")
        practice = trial(["success"], [20.0], operator="ann", run_id="m#1")
        original.record_trials([calibration, practice])
        copy = original.copy_in_memory()
        assert copy.path == ":memory:" and copy.integrity_check() == "ok"
        assert copy.trials() == original.trials() and copy.runs() == original.runs()
        assert reads(copy) == reads(original)
        copy.record_trials([trial(["success"], [9.0], operator="ann", run_id="m#2")])
        assert copy.human_history("ann", *DOCK).times == (20.0, 9.0)
        assert original.human_history("ann", *DOCK).times == (20.0,)
        copy.close()


def test_a_context_s_model_grows_from_the_new_attempts_only(monkeypatch):
    with ModelStore(":memory:") as store:
        old = [trial(["failure", "success"], [3.0, 4.0], params={"end": "first"})] * 20
        store.record_trials(old)
        store.warm([(*DOCK, {"end": "first"}), (*DOCK, {"end": "second"})])
        added = []
        plus = system._Tally.plus
        monkeypatch.setattr(system._Tally, "plus", lambda t, a: added.append(a) or plus(t, a))
        store.record_trials([trial(["success"], [5.0], params={"end": "second"})])
        first, second = groups(store, {"end": "first"}), groups(store, {"end": "second"})
        assert len(added) == 2  # the skill's model and the second end's grew by one each
        assert first[0].attempts == 20 and second[0].attempts == 1  # each its own
        with ModelStore(":memory:") as fresh:
            fresh.record_trials(store.trials())
            assert (groups(fresh, {"end": "first"}), groups(fresh, {"end": "second"})) == (
                first,
                second,
            )


def test_a_copy_starts_with_what_the_original_has_read(tmp_path):
    with ModelStore(":memory:") as original:
        original.record_trials([trial(["failure", "success"], [3.0, 4.0], run_id="calibration:1")])
        original.warm()
        model = original.system_model(*DOCK)
        copy = original.copy_in_memory()
        assert copy.system_model(*DOCK) is model  # shared, not rebuilt
        copy.record_trials([trial(["success"], [5.0], run_id="m#1")])
        grown = copy.system_model(*DOCK)
        assert grown.groups[0].attempts == 2 and original.system_model(*DOCK) is model
        assert grown.groups == ModelStore.copy_in_memory(copy).system_model(*DOCK).groups
        copy.close()



_FORKED: list[ModelStore] = []  # what a forked child inherits


def _read_the_inherited_store() -> str:
    try:
        _FORKED[0].human_history("ann", *DOCK)
    except RuntimeError as e:
        return str(e)
    return "read"


def test_a_store_is_never_used_from_a_forked_process(locate):
    import multiprocessing

    with ModelStore(locate("s.sqlite")) as store:
        store.record_trials([trial(["success"], [30.0], operator="ann", run_id="a")])
        _FORKED[:] = [store]
        try:
            with multiprocessing.get_context("fork").Pool(1) as pool:
                said = pool.apply_async(_read_the_inherited_store).get(timeout=60)
        finally:
            _FORKED.clear()
        assert "was opened in another process" in said
        assert store.human_history("ann", *DOCK).times == (30.0,)  # the parent's still reads


# Two writers on one store, interleaved at random: the cache of the one that
# reads (appending the other's trials as it notices them, or reading anew
# when its own write landed after theirs) always serves what a fresh read of
# the store gives.
STEPS = st.lists(
    st.tuples(
        st.sampled_from(["mine", "theirs", "read", "read_in_state"]),
        st.sampled_from([None, "ann", "bob"]),
        OUTCOME_CHAINS,
        st.sampled_from([None, {"end": "first"}, {"end": "second", "side": 1}]),
    ),
    min_size=1,
    max_size=14,
)


@settings(max_examples=20, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(STEPS)
def test_two_writers_interleaved_the_readers_cache_is_what_the_store_holds(locate, steps):
    path = locate(f"two{next(_EXAMPLE)}.sqlite")
    with ModelStore(path) as mine, ModelStore(path) as theirs:
        reads(mine)
        for n, (who, operator, outcomes, params) in enumerate(steps):
            if who in ("mine", "theirs"):
                writer = mine if who == "mine" else theirs
                record = trial(outcomes, [5.0 + n + i for i in range(len(outcomes))],
                               operator=operator, run_id=f"r{n}", params=params,
                               prediction=3.0 if operator else None)  # fmt: skip
                writer.record_trials([record])
            elif who == "read_in_state":
                with mine.one_state():
                    reads(mine)
            else:
                with ModelStore(path) as fresh:
                    assert reads(mine) == reads(fresh), n
        with ModelStore(path) as fresh:
            assert reads(mine) == reads(fresh)


def test_another_writers_trials_are_appended_not_read_anew(locate, monkeypatch):
    path = locate("s.sqlite")
    with ModelStore(path) as mine, ModelStore(path) as theirs:
        mine.record_trials([trial(["failure", "success"], [3.0, 4.0], run_id="a")] * 30)
        assert len(mine.system_attempts(*DOCK)) == 60 and groups(mine)[0].attempts == 30
        loads = []
        system = ModelStore._system
        monkeypatch.setattr(ModelStore, "_system", lambda s, *a: loads.append(a) or system(s, *a))
        theirs.record_trials([trial(["success"], [5.0], run_id="b")])
        assert len(mine.system_attempts(*DOCK)) == 61 and groups(mine)[0].attempts == 31
        assert loads == []  # appended: the 60 attempts before were not read again

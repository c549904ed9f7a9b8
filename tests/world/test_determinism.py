"""Same seed, same outcomes: every body's state hashed along a run."""

from __future__ import annotations

import copy
import hashlib
import pickle

from world import World, make_operator
from world.demo import run_square, shipped_profiles


def _trace(seed: int, sides=range(1)):
    world = World(seed=seed)
    op = make_operator("intermediate", shipped_profiles())
    chain = hashlib.sha256()
    orig = world.step

    def step():
        orig()
        chain.update(world.state_bytes())

    world.step = step
    outcomes = run_square(world, op, sides)
    return chain.hexdigest(), [(o.result, o.duration, o.detail, o.by) for o in outcomes], world


def test_same_seed_same_states_and_outcomes():
    a, outs_a, wa = _trace(11)
    b, outs_b, wb = _trace(11)
    assert a == b
    assert outs_a == outs_b
    assert wa.digest() == wb.digest()
    assert wa.physics_steps == wb.physics_steps > 0


def test_other_seed_differs():
    a, _, _ = _trace(11)
    c, _, _ = _trace(12)
    assert a != c


def test_whole_square_is_deterministic():
    a, outs_a, wa = _trace(5, range(4))
    b, outs_b, _ = _trace(5, range(4))
    assert a == b and outs_a == outs_b
    assert len(wa.latches) == 8


def test_digest_covers_every_body_and_the_clock():
    w = World(seed=1)
    d0 = w.digest()
    w.step()
    assert w.digest() != d0  # the clock
    w2 = World(seed=1)
    w2.scene.nodes[2].velocity = (1e-9, 0)
    assert w2.digest() != d0


def test_copies_pickle_and_the_oracle_leaves_the_live_world_alone():
    world = World(seed=3)
    op = make_operator("expert", shipped_profiles())
    assert world.run("manipulator.grasp", {"side": 0}, op).success
    assert world.run("eye.acquire", {"side": 0, "end": "first"}).success
    assert world.run("crane.brace", {"side": 0, "end": "first"}).success
    twin = pickle.loads(pickle.dumps(world))
    assert twin.digest() == world.digest() == copy.deepcopy(world).digest()
    stats = world.true_system_stats("manipulator.dock", {"side": 0, "end": "first"},
                                    trials=12, seed=7)
    assert stats.trials == 12
    firsts = [a for a in stats.attempts if a.failures_before == 0]
    assert len(firsts) == 12  # one first attempt per trial; retries after failures
    assert all(a.result == "failure" for a, b in zip(stats.attempts, stats.attempts[1:],
                                                     strict=False) if b.failures_before > 0)
    again = world.true_system_stats("manipulator.dock", {"side": 0, "end": "first"},
                                    trials=12, seed=7)
    assert again == stats
    # the live world continues exactly as an untouched copy does
    a = world.run("manipulator.dock", {"side": 0, "end": "first"})
    b = twin.run("manipulator.dock", {"side": 0, "end": "first"})
    assert (a.result, a.duration, a.detail) == (b.result, b.duration, b.detail)

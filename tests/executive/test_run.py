"""Running missions in-process: reproducible logs, the three kinds of
change, operators who learn across missions, and `inspect --at` against the
live tree."""

import json
from pathlib import Path

import pytest

from arbitration.store import ModelStore
from executive import inspect
from executive.errors import BadInput
from executive.log import read_log
from executive.run import run_mission

ROOT = Path(__file__).resolve().parent.parent.parent
SQUARE = str(ROOT / "missions" / "square.yaml")


def without_wall_clock(path):
    lines = []
    for line in Path(path).read_text().splitlines():
        event = json.loads(line)
        event = {k: v for k, v in event.items() if not k.startswith("wall_") and k != "started_at"}
        lines.append(json.dumps(event))
    return lines


def test_same_seed_same_log_other_seed_other_log(tmp_path):
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        run_mission(SQUARE, seed=seed, log_path=str(tmp_path / f"{name}.jsonl"))
    a, b, c = (without_wall_clock(tmp_path / f"{n}.jsonl") for n in "abc")
    assert a == b
    assert a != c
    raw = (tmp_path / "a.jsonl").read_text()
    assert '"started_at"' in raw and '"wall_seconds"' in raw  # only there does time differ


def test_header_and_end_of_the_log(tmp_path):
    log_path = tmp_path / "run.jsonl"
    result = run_mission(SQUARE, seed=0, log_path=str(log_path))
    log = read_log(str(log_path))
    header, end = log.events[0], log.events[-1]
    assert header["event"] == "header" and end["event"] == "end"
    assert header["versions"]["pymunk"].startswith("7.4") and header["solver"] == "BASELINE"
    ids = [node["id"] for node in header["tree"]]
    assert "square/side[2]/dock_first" in ids and len(ids) == len(set(ids))
    assert end["status"] == result.status == "SUCCESS"
    assert end["attempts"] == len(log.of("attempt"))
    assert end["sim_time"] == pytest.approx(result.sim_time)


def test_all_three_kinds_of_change_appear_across_seeds(tmp_path):
    initiators = set()
    for seed in range(5):
        path = tmp_path / f"{seed}.jsonl"
        run_mission(SQUARE, seed=seed, operator="novice", log_path=str(path))
        initiators |= {d["initiator"] for d in read_log(str(path)).of("decision")}
    assert initiators == {"script", "system", "operator"}


def first_dock_predictions(log):
    return [
        d["e_t_h"]
        for d in log.of("decision")
        if d["skill"] == "manipulator.dock" and d["initiator"] == "system" and d["failures"] == 0
    ]


def test_an_operator_learns_across_missions_sharing_a_store(tmp_path):
    store = str(tmp_path / "models.sqlite")
    predictions, shares = [], []
    for i in range(5):
        path = tmp_path / f"{i}.jsonl"
        run_mission(SQUARE, seed=10 + i, operator="novice", store_path=store, log_path=str(path))
        log = read_log(str(path))
        predictions.append(first_dock_predictions(log))
        docks = [d for d in log.of("decision") if d["skill"] == "manipulator.dock"]
        shares.append(sum(d["choice"] == "operator" for d in docks) / len(docks))
    assert predictions[0][0] == 60.0  # the mission's prior: no trial yet
    early = sum(predictions[0] + predictions[1]) / len(predictions[0] + predictions[1])
    late = sum(predictions[3] + predictions[4]) / len(predictions[3] + predictions[4])
    assert late < early
    assert len(set(shares)) > 1  # the share of dockings given to the operator changes
    with ModelStore(store) as models:
        trials = models.human_history("novice", "manipulator", "manipulator.dock").j
        assert trials >= 5
        assert len([r for r in models.runs() if not r.startswith("calibration:")]) == 5


class LiveSnapshots:
    """A test observer: after each tick's status changes, every node's status."""

    def __init__(self):
        self.root = None
        self.snapshots = {}

    def attach(self, root):
        self.root = root

    def callback(self, event):
        if event["event"] == "status":
            self.snapshots[event["t"]] = {b.node_id: b.status.name for b in self.root.iterate()}

    def flush(self):
        pass


def test_inspect_at_matches_the_live_tree(tmp_path):
    live = LiveSnapshots()
    path = tmp_path / "run.jsonl"
    run_mission(SQUARE, seed=2, log_path=str(path), observers=(live,))
    log = read_log(str(path))
    times = sorted(live.snapshots)
    assert len(times) > 20
    for t in times:
        assert inspect.state_at(log, t) == live.snapshots[t], t
    # between two recorded moments the tree is as it was at the first
    middle = (times[10] + times[11]) / 2
    assert inspect.state_at(log, middle) == live.snapshots[times[10]]


def test_bad_paths_fail_before_the_mission_starts(tmp_path):
    with pytest.raises(BadInput, match="cannot write the log"):
        run_mission(SQUARE, log_path=str(tmp_path / "no" / "such" / "dir" / "log.jsonl"))
    with pytest.raises(BadInput, match="does not exist"):
        run_mission(SQUARE, store_path=str(tmp_path / "no" / "dir" / "s.sqlite"))
    with pytest.raises(BadInput, match="no operator profile 'nobody'"):
        run_mission(SQUARE, operator="nobody", log_path=str(tmp_path / "x.jsonl"))
    assert not (tmp_path / "x.jsonl").exists()  # nothing was started, nothing written
    with pytest.raises(BadInput, match="unknown policy"):
        run_mission(SQUARE, policy="bogus")


def test_a_damaged_log_is_read_up_to_the_damage(tmp_path):
    path = tmp_path / "run.jsonl"
    run_mission(SQUARE, seed=1, log_path=str(path))
    lines = path.read_text().splitlines(keepends=True)
    damaged = tmp_path / "damaged.jsonl"
    damaged.write_text("".join(lines[:40]) + lines[40][:15] + "\n" + "".join(lines[41:]))
    log = read_log(str(damaged))
    assert len(log.events) == 40
    assert log.damage.startswith(f"{damaged}:41: damaged line (")
    cut = tmp_path / "cut.jsonl"
    cut.write_text("".join(lines[:30]) + lines[30][:20])
    assert read_log(str(cut)).damage == f"{cut}:31: the last line is cut off"

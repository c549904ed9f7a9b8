"""EVALUATION.md's horizons: the by-horizon table and its reading (the
issue's test), expected against realised savings, the hindsight table, the
sum of the lookahead's expected savings in a sweep's rows; every figure of
the prose from the data, and a page without the folders as it was."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from arbitration.cost import Decision, DecisionKind
from arbitration.performer import Performer
from executive.lab import evaluation, horizons, losses, report, savings
from executive.lab.sweep import RUNS_FILE, SPEC_FILE, ExpectedSavings, SweepSpec, mission_seed
from tests.lab.test_evaluation import NUMBER
from trees.events import DecisionEvent, TaskRef

ROOT = Path(__file__).resolve().parents[2]
SQUARE = str(ROOT / "missions" / "square.yaml")
PRICES = report.Prices(failure=900.0)
MYOPIC = savings.MYOPIC
# mean cost per mission of each policy, minus lookahead's; autonomous fails
OFFSETS = {"lookahead": 0.0, MYOPIC: 20.0, "principled": 30.0, "full": -15.0,
           "operator": 50.0, "autonomous": 300.0}  # fmt: skip


def made_up_sweep(folder: Path, horizon: int, seed: int, campaigns: int = 4, offsets=OFFSETS,
                  promised: float | None = 35.0, operators=("novice",),
                  take_backs=None):  # fmt: skip
    """A sweep folder with summary.json: cost = 600 + offset + 7 c (+ a
    wobble per mission, so intervals are not degenerate); lookahead's runs
    expect `promised` s a mission over the myopic choice."""
    spec = SweepSpec(SQUARE, campaigns, tuple(offsets), operators, seed=seed, campaign=horizon)
    rows = []
    for operator in operators:
        for c in range(campaigns):
            for m in range(horizon):
                for policy, offset in offsets.items():
                    failed = policy == "autonomous" and m == 0
                    cost = 600.0 + offset + 7 * c + (3.0 if (c + m) % 2 else -3.0) * (
                        policy != "lookahead")
                    row = {
                        "campaign": c, "mission": m, "seed": mission_seed(seed, c, m),
                        "policy": policy, "operator": operator,
                        "status": "FAILURE" if failed else "SUCCESS", "sim_time": cost,
                        "operator_time": 100.0, "requests": 1, "takeovers": 0, "attempts": 30,
                        "catastrophic": 0, "time_bound": 130.0,
                        "cost": cost + (900.0 if failed else 0.0),
                        "failure_cost": 900.0 if failed else 0.0,
                    }  # fmt: skip
                    if policy == "lookahead" and promised is not None:
                        row["expected_saving"] = promised
                    row["take_backs"] = (take_backs or {}).get(policy, 0)
                    rows.append(row)
    folder.mkdir(parents=True)
    (folder / SPEC_FILE).write_text(json.dumps(spec.to_json()))
    (folder / RUNS_FILE).write_text("".join(json.dumps(r) + "\n" for r in rows))
    return report.write_outputs(spec, str(folder), plots=False, prices=PRICES)


@pytest.fixture
def evaluation_dir(tmp_path):
    made_up_sweep(tmp_path / "horizon" / "first" / "K1", 1, 3,
                  offsets={**OFFSETS, "principled": -25.0})  # principled wins at 1  # fmt: skip
    made_up_sweep(tmp_path / "horizon" / "first" / "K4", 4, 3)
    made_up_sweep(tmp_path / "horizon" / "second" / "K4", 4, 4, promised=None)
    return tmp_path


def test_the_sweeps_are_found_by_seed_set_and_horizon_and_none_is_needed(evaluation_dir,
                                                                         tmp_path_factory):
    found = horizons.find(str(evaluation_dir))
    assert [(s.seed_set, s.horizon, s.seed) for s in found] == [
        ("first", 1, 3), ("first", 4, 3), ("second", 4, 4)]
    assert horizons.find(str(tmp_path_factory.mktemp("empty"))) == []
    assert horizons.section(str(tmp_path_factory.mktemp("empty"))) == ""


def test_the_committed_page_has_the_horizon_section_when_the_sweeps_are_committed():
    committed = bool(horizons.find(str(ROOT / "evaluation")))
    assert ("## Horizons" in (ROOT / "EVALUATION.md").read_text(encoding="utf-8")) == committed


def test_the_table_reads_each_rival_against_lookahead(evaluation_dir):
    table = horizons.horizon_table(horizons.find(str(evaluation_dir)))
    k4 = next(line for line in table.splitlines() if line.startswith("| novice | 4 | 3 |"))
    cells = [c.strip() for c in k4.strip("|").split("|")]
    assert cells[5].startswith("+30.0 [")  # principled - lookahead
    assert cells[6].startswith("-15.0 [")  # full is cheaper
    assert cells[7].startswith("+20.0 [")  # the myopic rule
    assert cells[8].startswith("`full` (-15.0")  # autonomous fails: no rival
    k1 = next(line for line in table.splitlines() if line.startswith("| novice | 1 | 3 |"))
    assert "`principled` (-25.0" in k1 and "`full` (-15.0" in k1


def test_the_reading_says_where_the_issues_test_fails(evaluation_dir):
    text = horizons.horizon_reading(horizons.find(str(evaluation_dir)))
    assert "no rival is clearly cheaper than `lookahead` for 0 of 1 operators" in text
    assert "does not hold: a rival is clearly cheaper for novice at 1 (seed 3)" in text
    assert ("At 4 missions (sweep seed 3) `lookahead` is clearly cheaper than `principled` "
            "for 1 shipped operator (novice); the issue asks for at least three.") in text


def test_no_rival_cheaper_anywhere_is_said_to_hold(tmp_path):
    made_up_sweep(tmp_path / "horizon" / "first" / "K2", 2, 3,
                  offsets={k: v for k, v in OFFSETS.items() if k != "full"},
                  operators=("novice", "expert", "tired"))  # fmt: skip
    text = horizons.horizon_reading(horizons.find(str(tmp_path)))
    assert "for 3 of 3 operators" in text
    assert "missions on the seed sets here (sweep seeds 3), holds." in text


def test_expected_against_realised_savings_per_campaign(evaluation_dir):
    found = horizons.find(str(evaluation_dir))
    (k4,) = horizons.savings_of(str(evaluation_dir), found[1])
    # per campaign of 4: expected 4 x 35 = 140; realised 4 x 20 (+ wobbles that cancel)
    assert k4["expected"]["mean"] == pytest.approx(140.0)
    assert k4["realised"]["mean"] == pytest.approx(80.0)
    assert k4["realised_minus_expected"]["mean"] == pytest.approx(-60.0)
    assert k4["realised_minus_expected"]["high"] < 0
    (unrecorded,) = horizons.savings_of(str(evaluation_dir), found[2])
    assert unrecorded["expected"] is None and unrecorded["realised"]["mean"] == pytest.approx(80)
    table, over = horizons.savings_table(str(evaluation_dir), found)
    assert "| novice | 4 | 3 | 4 | +140.0 [" in table and "saved less than it expected" in table
    assert "| novice | 4 | 4 | 4 | - |" in table and "not recorded in these runs" in table
    assert over[1:] == [
        f"novice at 4 (seed 3): {horizons._interval_text(k4['realised_minus_expected'])}"]
    assert over[0].startswith("novice at 1 (seed 3): -15.0 [")  # 35 promised, 20 saved


def test_savings_need_the_myopic_policy_and_whole_campaigns():
    spec = SweepSpec(SQUARE, 2, ("lookahead", MYOPIC), ("novice",), campaign=2)
    row = {"operator": "novice", "status": "SUCCESS", "cost": 500.0, "failure_cost": 0.0}
    rows = [{**row, "policy": "lookahead", "campaign": 0, "mission": m} for m in range(2)]
    assert savings.expected_against_realised(spec, rows, PRICES) == []
    rows += [{**row, "policy": MYOPIC, "campaign": 0, "mission": 0, "cost": 520.0}]
    assert savings.expected_against_realised(spec, rows, PRICES) == []  # campaign 0 not whole
    rows += [{**row, "policy": MYOPIC, "campaign": 0, "mission": 1, "cost": 530.0}]
    (only,) = savings.expected_against_realised(spec, rows, PRICES)
    assert only["campaigns"] == 1 and only["realised"]["mean"] == 50.0
    assert only["expected"] is None  # the lookahead's rows carry no term


def made_up_hindsight(folder: Path) -> dict:
    def interval(mean):
        return {"mean": mean, "low": mean - 5.0, "high": mean + 5.0, "method": "BCa"}

    summary = {
        "spec": {}, "confidence": 0.95, "budget": 60,
        "operators": [{
            "operator": "novice", "campaigns": 4, "hindsight": interval(520.0),
            "bound": interval(130.0), "hindsight_minus_bound": interval(390.0),
            "bound_over_hindsight": 0.25, "start_reproduced": 4, "start_as_in_sweep": 3,
            "exhausted": 1, "mean_replays": 50.0, "mean_flips": 3.0, "mean_decisions": 35.0,
            "policies": [
                {"policy": "lookahead", "mean_cost": 600.0, "regret": interval(80.0),
                 "beats_hindsight": 0},
                {"policy": "principled", "mean_cost": 630.0, "regret": interval(110.0),
                 "beats_hindsight": 0},
                {"policy": "operator", "mean_cost": 650.0, "regret": interval(130.0),
                 "beats_hindsight": 1},
            ],
        }],
    }  # fmt: skip
    (folder / "hindsight.json").write_text(json.dumps(summary))
    return summary


def test_the_hindsight_table_and_reading(evaluation_dir):
    made_up_hindsight(evaluation_dir / "horizon" / "first" / "K1")
    found = horizons.find(str(evaluation_dir))
    table = horizons.hindsight_table(found)
    assert ("| novice | 1 | 3 | 4 | 130.0 | 520.0 [515.0, 525.0] | 0.25 | +80.0 [+75.0, +85.0] "
            "| - | +110.0 [+105.0, +115.0] | - | `operator` +130.0 [+125.0, +135.0] |") in table
    text = horizons.hindsight_reading(found)
    assert ("4 campaigns searched with at most 60 replays each (1 stopped by that budget, 3 "
            "when a whole pass") in text
    assert "0.25 to 0.25 of the hindsight cost, by operator, and hindsight is 390.0 to 390.0" \
        in text
    assert "gave its own run's cost in 4 of 4 campaigns" in text
    assert "same today in 3." in text
    assert "do not keep): novice `operator` (1)." in text


def _figures(text: str, policies) -> list[str]:
    import re

    text = re.sub(r"`[^`]*`", "", text)
    text = text.replace("issue 24", "").replace("95%", "")
    text = re.sub(r"\bK − 1 − m\b", "", text)
    for name in sorted(policies, key=len, reverse=True):
        text = text.replace(name, "")
    return NUMBER.findall(text)


def test_every_figure_of_the_section_comes_from_the_data(evaluation_dir):
    hindsight = made_up_hindsight(evaluation_dir / "horizon" / "first" / "K1")
    found = horizons.find(str(evaluation_dir))
    data: list = [hindsight]
    for sweep in found:
        data += [sweep.summary, sweep.seed, sweep.horizon, sweep.campaigns,
                 horizons.savings_of(str(evaluation_dir), sweep)]  # fmt: skip
    data.append(horizons.take_backs(str(evaluation_dir), found))
    lost = horizons.rival_losses(str(evaluation_dir), found)
    assert lost  # principled is clearly cheaper at 1 mission
    data += [dataclasses.asdict(loss) for _, loss in lost]
    largest = horizons.largest_losses(str(evaluation_dir), found)
    assert [(k, seed) for k, seed, _ in largest] == [(1, 3), (4, 3), (4, 4)]
    data += [dataclasses.asdict(w) for _, _, worst in largest for w in worst]
    from tests.lab.test_evaluation import renderings

    allowed = renderings({"all": data}) | {"1", "2", "4", "three"}
    prose = horizons.section(str(evaluation_dir))
    figures = _figures(prose, OFFSETS)
    assert len(figures) > 30
    assert [f for f in figures if f not in allowed] == []


def test_the_page_renders_the_section_when_the_folders_are_there(evaluation_dir, tmp_path):
    committed = ROOT / "evaluation"
    import shutil

    without = shutil.ignore_patterns("*.png", "runs.*", "horizon")
    base_dir, page_dir = tmp_path / "base", tmp_path / "page"
    shutil.copytree(committed, base_dir, ignore=without)  # the rest, no horizon sweeps
    shutil.copytree(committed, page_dir, ignore=without)
    shutil.copytree(evaluation_dir / "horizon", page_dir / "horizon")
    page = evaluation.render(str(page_dir))
    assert "## Horizons (issue 24)" in page and "### Expected against realised savings" in page
    before = evaluation.render(str(base_dir))
    assert "## Horizons" not in before
    assert page.replace(horizons.section(str(page_dir)) + "\n\n", "", 1) == before


def decision(lookahead):
    return DecisionEvent(1.0, TaskRef("square/a", "eye", "eye.acquire"), Decision(
        policy="lookahead", kind=DecisionKind.POLICY, choice=Performer.OPERATOR, reason="",
        failures=0, trials=0, e_t_r=10.0, handoff_at=None, e_t_h=9.0, predictor="transfer",
        cost=1.0, benefit=2.0, lookahead=lookahead))  # fmt: skip


def test_the_rows_sum_the_expected_savings_of_the_lookaheads_decisions():
    promised = ExpectedSavings()
    for event in (
        decision({"model_time": 9.0, "expected_saving": 12.5, "myopic_choice": "system"}),
        decision({"model_time": 9.0, "expected_saving": 0.0, "myopic_choice": "operator"}),
        decision(None),  # another policy's decision
        decision({"model_time": 9.0, "expected_saving": 3.25, "myopic_choice": "system"}),
    ):
        promised.callback(event)
    assert promised.row_fields() == {"expected_saving": 15.75}


def test_a_run_whose_decisions_carry_no_expected_saving_gets_no_row_key():
    promised = ExpectedSavings()
    promised.callback(decision(None))
    promised.callback(decision({"model_time": 9.0, "practice_value": 1.0}))  # before the term
    assert promised.row_fields() == {}


ROW_KEYS_BEFORE = {
    "campaign", "mission", "seed", "policy", "operator", "status", "sim_time", "time_bound",
    "operator_time", "system_time", "requests", "takeovers", "take_backs", "attempts",
    "catastrophic", "crane_jams", "cost", "failure_cost", "wall_seconds", "operator_trials",
    "trials_below_floor",
}  # fmt: skip


def test_a_sweep_row_of_a_policy_without_the_term_keeps_the_keys_it_had():
    from executive.lab.sweep import run_unit

    spec = SweepSpec(SQUARE, 1, ("operator",), ("expert",), seed=5)
    (row,) = run_unit(spec, 0, "operator", "expert")
    assert set(row) == ROW_KEYS_BEFORE and list(row)[-1] == "trials_below_floor"


def test_a_lookahead_run_whose_decisions_log_the_term_sums_it_in_its_row(monkeypatch):
    """Against the contract of the lookahead's log (its `lookahead` object
    gains `expected_saving` and `myopic_choice`): each decision here says
    1.5 s; the row holds their sum, and an operator run's row is as it was."""
    from dataclasses import replace

    from arbitration import policies
    from executive.lab.sweep import run_unit

    decide = policies.decide_lookahead
    said: list[float] = []

    def promising(*args, **kwargs):
        d = decide(*args, **kwargs)
        said.append(1.5)
        extra = {"expected_saving": 1.5, "myopic_choice": "system"}
        # a string among the numbers, as the contract says (Decision.lookahead's
        # type, Mapping[str, float] now, widens with it)
        return replace(d, lookahead={**(d.lookahead or {}), **extra})  # type: ignore[dict-item]

    monkeypatch.setattr(policies, "decide_lookahead", promising)
    spec = SweepSpec(SQUARE, 1, ("lookahead", "operator"), ("expert",), seed=5)
    (row,) = run_unit(spec, 0, "lookahead", "expert")
    assert len(said) > 5 and row["expected_saving"] == pytest.approx(1.5 * len(said))
    assert list(row)[-1] == "expected_saving"
    (other,) = run_unit(spec, 0, "operator", "expert")
    assert set(other) == ROW_KEYS_BEFORE


def test_the_take_backs_are_counted_and_an_inert_deadline_is_said(evaluation_dir, tmp_path):
    sweeps = horizons.find(str(evaluation_dir))
    # 3 sweeps: 4 campaigns of 1, 4 and 4 missions, one operator
    assert horizons.take_backs(str(evaluation_dir), sweeps) == {"lookahead": (0, 36),
                                                               "full": (0, 36)}  # fmt: skip
    said = horizons.take_back_reading(str(evaluation_dir), sweeps)
    assert "`lookahead` 0 in 36 missions; `full` 0 in 36 missions" in said
    assert "never cut a trial" in said and "inert" in said
    assert "### Take-backs" in horizons.section(str(evaluation_dir))

    cuts = tmp_path / "cuts"
    made_up_sweep(cuts / "horizon" / "first" / "K2", 2, 3, take_backs={"lookahead": 1, "full": 2})
    said = horizons.take_back_reading(str(cuts), horizons.find(str(cuts)))
    assert said.startswith("Take-backs") and "`lookahead` 8 in 8 missions; `full` 16 in 8" in said
    assert "never cut" not in said


def _row(campaign, mission, policy, cost, requests, jams, operator="expert"):
    return {"campaign": campaign, "mission": mission, "policy": policy, "operator": operator,
            "status": "SUCCESS", "cost": cost, "failure_cost": 0.0, "requests": requests,
            "operator_time": 10.0 * requests, "crane_jams": jams}  # fmt: skip


def test_a_loss_splits_the_rivals_gap_by_whether_lookahead_met_a_stuck_crane():
    # 3 campaigns of 2 missions; lookahead's crane stuck in campaign 1 (once)
    # and campaign 2 (twice), never in campaign 0
    rows = []
    for c, (mine, jams) in enumerate([((400.0, 410.0), (0, 0)), ((450.0, 430.0), (1, 0)),
                                      ((480.0, 470.0), (1, 1))]):  # fmt: skip
        for m in range(2):
            rows.append(_row(c, m, "lookahead", mine[m], 25, jams[m]))
            rows.append(_row(c, m, "operator", 405.0 + c, 29, 0))
    rows.append(_row(0, 0, "operator", 1.0, 0, 0, operator="novice"))  # another operator's
    (loss,) = losses.losses_of(rows, [("expert", "operator")], PRICES)
    assert (loss.operator, loss.rival) == ("expert", "operator")
    assert loss.requests == (25.0, 29.0) and loss.operator_time == (250.0, 290.0)
    assert loss.jams == (pytest.approx(3 / 6), 0.0)
    # campaign 0: (405 + 405 - 400 - 410) / 2 = 0
    assert loss.without_jam == losses.Split(0.0, 1)
    # campaign 1: (812 - 880) / 2 = -34; campaign 2: (814 - 950) / 2 = -68
    assert loss.with_jam.campaigns == 2 and loss.with_jam.gap == pytest.approx(-51.0)
    # a failed mission is priced as the summary prices it
    failed = [{**r, "status": "FAILURE"} if r["policy"] == "operator" and r["campaign"] == 0
              else r for r in rows]  # fmt: skip
    (priced,) = losses.losses_of(failed, [("expert", "operator")], PRICES)
    assert priced.without_jam.gap == pytest.approx(900.0)
    assert losses.losses_of(rows, [("tired", "operator")], PRICES) == []


def test_the_section_says_what_differs_where_a_rival_is_clearly_cheaper(evaluation_dir, tmp_path):
    section = horizons.section(str(evaluation_dir))
    assert "### Where a rival is clearly cheaper, what differs" in section
    found = horizons.rival_losses(str(evaluation_dir), horizons.find(str(evaluation_dir)))
    table = losses.table(found)
    # full is 15 s cheaper a mission everywhere, principled 25 s at 1; no crane sticks
    assert [(s.seed_set, s.horizon, x.rival) for s, x in found] == [
        ("first", 1, "principled"), ("first", 1, "full"), ("first", 4, "full"),
        ("second", 4, "full")]
    assert "| novice | 1 | 3 | `principled` | 1.0, 1.0 | 100.0, 100.0 | 0.00, 0.00 |" in table
    assert found[0][1].with_jam == losses.Split(None, 0) and "| - |" in table
    assert found[1][1].without_jam.gap == pytest.approx(-15.0, abs=3.0)
    # against principled: full is 10 s dearer at 1 mission, 45 s cheaper at 4
    # (the summary's interval); principled has no such cell
    assert found[0][1].over_principled is None
    assert found[1][1].over_principled[0] == pytest.approx(10.0, abs=3.0)
    assert [x.over_principled[0] for _, x in found[2:]] == [pytest.approx(-45.0, abs=3.0)] * 2
    assert table.splitlines()[2].endswith("| - |")
    assert table.splitlines()[4].endswith(" | -45.0 [-45.0, -45.0] |")
    # requests and jams equal: the reading says only where principled loses too
    said = losses.reading(found)
    assert said.startswith("In 2 of the 4 the rival is clearly cheaper than `principled` too "
                           "(novice (4 missions, seed 3) `full` -45.0 [-45.0, -45.0]; novice "
                           "(4 missions, seed 4) `full` -45.0")  # fmt: skip
    assert said.endswith("]): there the paper's own rule loses to it as well.")
    assert "asks the operator less" not in said and "stuck" not in said
    fewer = dataclasses.replace(found[0][1], requests=(4.0, 0.5), jams=(0.5, 0.0))
    said = losses.reading([(found[0][0], fewer)])
    assert "the rival asks the operator less often a mission than `lookahead` " in said
    assert "(novice (1 mission, seed 3) `principled` 0.5 against 4.0)" in said
    assert "stuck more often a mission under `lookahead`" in said
    assert "`principled` too" not in said

    alone = tmp_path / "alone"  # the fixture's folder is tmp_path itself
    made_up_sweep(alone / "horizon" / "first" / "K2", 2, 3,
                  offsets={k: v for k, v in OFFSETS.items() if k != "full"})  # fmt: skip
    assert "what differs" not in horizons.section(str(alone))


def test_the_take_back_on_heavy_tailed_operators_is_read_from_its_own_sweeps(evaluation_dir):
    assert horizons.heavy_tailed_reading(str(evaluation_dir)) == ""  # no takeback/ folder
    offsets = {"lookahead": 0.0, horizons.NO_TAKEBACK: 40.0, "full": -30.0, "principled": 1.0}
    made_up_sweep(evaluation_dir / "takeback" / "heavy_tailed" / "K1", 1, 5, offsets=offsets,
                  operators=("x.yaml:heavy_tailed",), take_backs={"lookahead": 3})  # fmt: skip
    said = horizons.heavy_tailed_reading(str(evaluation_dir))
    assert "- **heavy_tailed, 1 mission a campaign** (4 campaigns, sweep seed 5): " in said
    assert "`lookahead` cut 12 trials in 4 missions; " in said  # 3 a mission
    assert "`lookahead:no-takeback` − `lookahead` +40.0 [" in said
    assert "`lookahead` clearly cheaper; `full` − `lookahead` -30.0 [" in said
    assert "`lookahead` clearly costlier; `principled` − `lookahead` +1.0 [" in said
    assert said.endswith("], no clear difference.")  # principled's wobble spans zero
    section = horizons.section(str(evaluation_dir))
    assert section.index("### Take-backs") < section.index(said)
    # the take-back's sweeps are not horizon sweeps
    assert all(s.folder.startswith("horizon") for s in horizons.find(str(evaluation_dir)))

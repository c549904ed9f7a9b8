"""Each policy's largest clear loss (executive.lab.worst): the rival and
operator it is on, fixed policies that fail more left out, `none` where
no policy is clearly cheaper, `lookahead`'s interval the summary's own, and
the reading's claims from the figures."""

from __future__ import annotations

import pytest

from executive.lab import report, worst
from executive.lab.sweep import SweepSpec

PRICES = report.Prices(failure=900.0)
SPEC = SweepSpec("square.yaml", 6, ("lookahead", "full", "operator"), ("novice", "expert"),
                 seed=3, campaign=2)  # fmt: skip
# mean cost a mission: lookahead is 10 s dearer than full on the novice,
# 30 s cheaper than it on the expert; operator is 40 s cheaper than both on
# the expert but fails a mission on the novice
MEANS = {("lookahead", "novice"): 510.0, ("full", "novice"): 500.0,
         ("operator", "novice"): 300.0, ("lookahead", "expert"): 400.0,
         ("full", "expert"): 430.0, ("operator", "expert"): 360.0}  # fmt: skip


def _rows(means=MEANS, failing=("operator", "novice")):
    rows = []
    for (policy, operator), mean in means.items():
        for c in range(SPEC.runs):
            for m in range(SPEC.campaign):
                wobble = (c % 3 - 1) * 2.0 * (policy != "lookahead")  # intervals not degenerate
                failed = (policy, operator) == failing and c == 0 and m == 0
                rows.append({"campaign": c, "mission": m, "policy": policy, "operator": operator,
                             "status": "FAILURE" if failed else "SUCCESS",
                             "cost": mean + wobble + (900.0 if failed else 0.0),
                             "failure_cost": 900.0 if failed else 0.0,
                             "sim_time": mean + wobble, "operator_time": 100.0, "requests": 1,
                             "takeovers": 0, "catastrophic": 0, "crane_jams": 0})  # fmt: skip
    return rows


def test_each_policys_largest_clear_loss_names_its_operator_and_rival():
    found = worst.largest_losses(SPEC, _rows(), PRICES)
    by = {w.policy: w for w in found}
    assert [w.policy for w in found] == list(SPEC.policies)
    # lookahead: 40 s on the expert to operator beats 10 s on the novice to full
    assert (by["lookahead"].operator, by["lookahead"].rival) == ("expert", "operator")
    assert by["lookahead"].loss == pytest.approx(-40.0)
    assert by["lookahead"].low < by["lookahead"].loss < by["lookahead"].high < 0
    assert (by["full"].operator, by["full"].rival, by["full"].loss) == (
        "expert", "operator", pytest.approx(-70.0))
    # operator, the cheapest on both even with its failed mission priced
    # (900 s), has none
    assert by["operator"] == worst.Worst("operator")


def test_a_fixed_policy_failing_more_missions_is_no_rival_and_no_clear_lead_is_none():
    # operator as cheap as can be on the novice, but it fails a mission: no
    # rival of lookahead there; and on the expert it is no cheaper
    means = {**MEANS, ("operator", "novice"): 100.0, ("operator", "expert"): 420.0,
             ("full", "novice"): 520.0}  # fmt: skip
    by = {w.policy: w for w in worst.largest_losses(SPEC, _rows(means), PRICES)}
    assert by["lookahead"] == worst.Worst("lookahead")
    only_expert = worst.largest_losses(SPEC, _rows(means), PRICES, operators=["expert"])
    assert {w.policy: w.operator for w in only_expert} == {
        "lookahead": None, "full": "expert", "operator": "expert"}
    # a wobbling lead is no clear one
    noisy = [{**r, "cost": r["cost"] + (60.0 if r["campaign"] % 2 else -60.0)}
             if r["policy"] == "full" else r for r in _rows()]  # fmt: skip
    assert worst.largest_losses(SPEC, noisy, PRICES, ["novice"])[0].loss is None


def test_lookaheads_largest_loss_is_the_summarys_interval():
    rows = _rows()
    (mine,) = [w for w in worst.largest_losses(SPEC, rows, PRICES) if w.policy == "lookahead"]
    summary = report.summarize(SPEC, rows, PRICES)
    (row,) = [r for r in summary["rows"] if (r["policy"], r["operator"]) == ("operator", "expert")]
    assert (mine.loss, mine.low, mine.high) == (
        row["cost_vs_lookahead"], row["cost_vs_lookahead_ci_low"],
        row["cost_vs_lookahead_ci_high"])  # fmt: skip


def test_the_table_and_reading_say_what_the_figures_are():
    beaten = worst.largest_losses(SPEC, _rows(), PRICES)
    means = {**MEANS, ("operator", "novice"): 100.0, ("operator", "expert"): 420.0,
             ("full", "novice"): 520.0}  # fmt: skip
    safe = worst.largest_losses(SPEC, _rows(means), PRICES)
    found = [(2, 3, beaten), (4, 3, safe)]
    table = worst.table(found)
    assert table.splitlines()[0] == (
        "| missions per campaign | sweep seed | `lookahead` | `full` | `operator` |")
    assert table.splitlines()[2].startswith("| 2 | 3 | -40.0 (expert: `operator`) | -70.0 ")
    assert table.splitlines()[3].startswith("| 4 | 3 | none | ")
    said = worst.reading(found).splitlines()
    lead = beaten[0]
    assert said[0] == (
        "- **2 missions a campaign, sweep seed 3**: no policy is clearly cheaper than "
        f"`operator` on any operator; `lookahead`'s is {lead.loss:+.1f} [{lead.low:+.1f}, "
        f"{lead.high:+.1f}] (expert: `operator`).")
    assert said[1] == ("- **4 missions a campaign, sweep seed 3**: no policy is clearly cheaper "
                       "than `lookahead` on any operator.")  # fmt: skip
    # where every policy has a loss: whose is smallest, and lookahead's
    dearer = [worst.Worst("lookahead", -50.0, -60.0, -40.0, "novice", "full"),
              worst.Worst("full", -20.0, -30.0, -10.0, "expert", "lookahead")]
    said = worst.reading([(1, 4, dearer)])
    assert "the smallest of these largest losses is `full`'s, -20.0 [-30.0, -10.0]" in said
    assert said == (
        "- **1 mission a campaign, sweep seed 4**: every policy has a clear loss on some "
        "operator; the smallest of these largest losses is `full`'s, -20.0 [-30.0, -10.0] "
        "(expert: `lookahead`); `lookahead`'s is -50.0 [-60.0, -40.0] (novice: `full`).")
    alone = worst.reading([(1, 4, dearer[:1])])
    assert alone.endswith("largest losses is `lookahead`'s, -50.0 [-60.0, -40.0] (novice: `full`).")
    assert worst.table([]) == ""

"""Claims test the state they name (issue 28, item 1) and report distributions that cannot
mislead (item 3).

The old judge of "modal state significantly above every other state" tested whichever
state had the largest mean, and reported the verdict next to the learning effect of the
*predicted* state: on the vacancy experiment at 10 h 2:3 is modal, and the claim about
3:2 "held 5 of 5". These tests fail on that code.
"""

from __future__ import annotations

import pandas as pd
import pytest

from tavc_sched.simulation.analysis import metrics, stats
from tavc_sched.simulation.experiments import running
from tavc_sched.simulation.experiments.running import run_experiment

#: The claim kinds about one named state: each must name the experiment's predicted state.
STATE_KINDS = {"modal", "share_above_control", "modal_above_all", "largest_relative_increase"}


def dist(rows):
    """Per-trial distribution frame from {trial: {state: share}}."""
    return pd.DataFrame([(t, s, v) for t, d in rows.items() for s, v in d.items()],
                        columns=["trial", "state", "share_pct"])


def test_the_named_state_is_tested_not_the_largest():
    # 2:3 is above 3:2 in every trial: a test of 3:2 "above every other state" must fail
    # against 2:3 (p = 1: every difference negative), whatever the largest mean is.
    d = dist({t: {"2:3": 40.0 + t, "3:2": 35.0 - t, "4:1": 25.0} for t in range(5)})
    r = stats.modal_state_test(d, state="3:2")
    assert set(r["a"]) == {"3:2"} and set(r["state"]) == {"2:3", "4:1"}
    row = r.set_index("state").loc["2:3"]
    assert row["p"] == pytest.approx(1.0) and not row["significant"]
    # 3:2 - 4:1 = 10, 9, 8, 7, 6: five positive differences, p = 1/32.
    assert r.set_index("state").loc["4:1", "p"] == pytest.approx(1 / 32)
    # Without a state the largest mean is tested (the old reading, kept for callers
    # that ask "is some state modal?").
    assert set(stats.modal_state_test(d)["a"]) == {"2:3"}


def test_a_state_no_trial_visited_is_tested_and_loses():
    d = dist({t: {"2:3": 60.0, "3:2": 40.0} for t in range(4)})
    r = stats.modal_state_test(d, state="5:0")
    assert set(r["state"]) == {"2:3", "3:2"} and not r["significant"].any()


@pytest.fixture(scope="module")
def vacancy():
    """The vacancy experiment as `tavc experiment vacancy` runs it: 20 trials of 10 h on
    the scenarios' seeds (about 4 s)."""
    return run_experiment("vacancy", jobs=1, progress=False)


def test_vacancy_at_10_h_does_not_say_another_state_is_above_all(vacancy):
    checks = vacancy.checks
    row = checks[checks["kind"] == "modal_above_all"].iloc[0]
    # At 10 h 2:3 keeps the largest share (the old code passed this claim "5 of 5").
    summary = vacancy.run_table("vacancy").set_index("state")["mean"]
    assert summary.idxmax() == "2:3"
    assert row["state"] == "3:2" and row["claim"].startswith("3:2 ")
    assert not row["holds"] and not row["paper_criterion"]
    assert "not above 2:3" in row["observed"]
    # No row of the claims names a state other than the predicted one.
    named = checks[checks["kind"].isin(STATE_KINDS)]
    assert set(named["state"]) == {"3:2"}


def test_every_claim_row_says_which_state_it_tested(vacancy):
    checks = vacancy.checks
    assert {"state", "kind", "claim_index"} <= set(checks.columns)
    assert checks.loc[checks["kind"] == "states_not_different", "state"].tolist() in ([],
                                                                                      ["every state"])
    other = checks[~checks["kind"].isin(STATE_KINDS | {"states_not_different"})]
    assert other["state"].isna().all()
    data = vacancy.to_json()
    assert all("state" in c for c in data["checks"])


def test_the_statistics_row_of_the_claim_is_the_predicted_state(vacancy):
    stat = vacancy.statistics
    rows = stat[stat["claim"] == "3:2 above every other state (paired)"]
    assert len(rows) == 5 and set(rows["a"]) == {"3:2"}


def test_group_gap_is_a_paired_test_over_trials(monkeypatch):
    # Fast minus slow gap per trial: 1, 2, 3 (three positive of three): the signed-rank
    # p is 1/8 = 0.125, not below 0.10, so the claim fails although every trial agrees
    # in direction; with four trials p = 1/16 and it holds (its learning effect aside).
    result = run_experiment("heterogeneous", trials=2, hours=1.0, jobs=1, progress=False)
    spec = result.spec
    claim = next(c for c in spec.claims if c.kind == "group_gap")
    for gaps, held in (([1.0, 2.0, 3.0], False), ([1.0, 2.0, 3.0, 4.0], True)):
        monkeypatch.setattr(running, "_trial_gaps", lambda logs, groups, g=gaps: pd.Series(g)
                            .to_numpy())
        judged = running._Judged(spec, {}, result.performance, result.baseline, result.logs,
                                 result.windows, {})
        running._judge_group_gap(judged, claim)
        row = judged.checks[0]
        assert row["paper_criterion"] is held
        assert row["p"] == pytest.approx(1 / 2 ** len(gaps))


def test_summaries_count_modal_and_majority_trials():
    # Trial 0: 3:0 has 51 % (modal, majority); trials 1-3: 3:0 at 0 %, 2:1 modal; trial 3
    # ties 2:1 and 1:2 at 45 % (both modal there).
    d = dist({0: {"3:0": 51.0, "2:1": 30.0, "1:2": 19.0},
              1: {"3:0": 0.0, "2:1": 60.0, "1:2": 40.0},
              2: {"3:0": 0.0, "2:1": 50.0, "1:2": 50.0},
              3: {"3:0": 0.0, "2:1": 45.0, "1:2": 55.0}})
    s = metrics.summarize_state_time(d).set_index("state")
    assert s.loc["3:0", "mean"] == pytest.approx(12.75) and s.loc["3:0", "median"] == 0.0
    assert s.loc["3:0", ["modal_trials", "majority_trials"]].tolist() == [1, 1]
    # 2:1 is modal in trials 1 and 2 (a tie at 50 %: both count), 1:2 in 2 and 3.
    assert s.loc["2:1", ["modal_trials", "majority_trials"]].tolist() == [2, 1]
    assert s.loc["1:2", ["modal_trials", "majority_trials"]].tolist() == [2, 1]
    assert metrics.share_text({"state": "3:0", **s.loc["3:0"].to_dict()}) == (
        "3:0: mean 12.8 %, median 0 %, modal in 1 of 4 trials, over half the window in 1")


def test_heterogeneous_json_has_per_trial_shares_and_modal_counts():
    result = run_experiment("heterogeneous", trials=3, hours=2.0, jobs=1, progress=False)
    data = result.to_json()
    for run in ("heterogeneous", "heterogeneous-frozen", "heterogeneous-random"):
        dist_ = data["runs"][run]["state_time_distribution"]
        per = data["runs"][run]["per_trial"]["state_share_pct"]
        assert set(per) == set(dist_)
        # Each trial is modal in at least one state (ties count for each).
        assert sum(v["modal_trials"] for v in dist_.values()) >= 3
        for state, shares in per.items():
            assert len(shares) == 3
            assert dist_[state]["modal_trials"] <= 3
            assert dist_[state]["median"] == pytest.approx(float(pd.Series(shares).median()))

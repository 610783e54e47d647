"""Experiment sweeps (``sweeps.chains``): the state a breakdown leaves, chain rows, tables."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from layouts import two_circuits

from tavc_sched._errors import ModelError
from tavc_sched.simulation.experiments.running import SCENARIO_DIR
from tavc_sched.simulation.scenario import Scenario, load_scenario
from tavc_sched.sweeps.chains import _left_state, chain_runs, chain_table, chain_trial

TWO = {
    "circuits": two_circuits(),
    "robots": {"count": 6, "speed": 0.25},
}


@pytest.mark.parametrize(("scenario", "left"), [
    ("vacancy.toml", "2:3"),     # 3:3, a high-circuit robot breaks down at 0 h: 3 - 1 = 2 high
    ("no_vacancy.toml", "3:2"),  # 3:3, a low-circuit robot breaks down: 3 - 1 = 2 low
    ("base.toml", "3:3"),        # no breakdown: the state stays
])
def test_the_state_a_breakdown_leaves_is_the_base_state_minus_the_removed_robot(scenario, left):
    assert _left_state("3:3", load_scenario(SCENARIO_DIR / scenario)) == left


def test_only_breakdowns_at_time_0_on_a_circuit_count():
    events = [{"at_hours": 0.0, "kind": "remove_robot", "circuit": "high"},
              {"at_hours": 0.0, "kind": "remove_robot", "circuit": "high"},
              {"at_hours": 1.0, "kind": "remove_robot", "circuit": "low"},   # later: not left
              {"at_hours": 0.0, "kind": "remove_robot", "robot": "r2"}]       # named: no circuit
    sc = Scenario.from_mapping({**TWO, "events": events})
    # 4:2 minus two high-circuit robots at 0 h = 2:2
    assert _left_state("4:2", sc) == "2:2"
    assert _left_state(None, sc) is None


def test_a_vacancy_chain_row_records_the_share_of_the_state_left_behind():
    row = chain_trial("vacancy", {"scenario.hours": 0.5, "scenario.convergence_hours": 0.1}, 7,
                      0, hours=0.5)
    assert chain_runs("vacancy") == ("base", "base-frozen", "vacancy", "vacancy-frozen")
    for run in ("vacancy", "vacancy-frozen"):
        shares = json.loads(row[f"{run}__state_time_json"])
        # Second method: read the shares of 2:3 (left behind) and 3:2 (predicted) directly
        # from the run's whole stable-period distribution.
        assert row[f"{run}__left_pct"] == pytest.approx(shares.get("2:3", 0.0))
        assert row[f"{run}__predicted_pct"] == pytest.approx(shares.get("3:2", 0.0))
        assert sum(shares.values()) == pytest.approx(100.0)
        assert all(sum(int(x) for x in s.split(":")) == 5 for s in shares)  # five robots left
    assert row["vacancy__left_pct"] > 0  # with 0.5-h trials the breakdown state is visited
    base = json.loads(row["base__state_time_json"])
    assert row["base__left_pct"] == pytest.approx(base.get("3:3", 0.0))  # no breakdown in base


def test_chain_table_aggregates_the_trials_of_a_point():
    # Two trials at one point; learning 60 and 70 % of the predicted state, frozen 30 and 31 %.
    rows = [{"learner.gamma": 0.5, "base__modal": "3:3", "base__predicted_pct": p,
             "base__left_pct": p, "base__dedicated_pct": d,
             "base__state_time_json": json.dumps({"3:3": p, "2:4": 100 - p}),
             "base-frozen__predicted_pct": f, "base-frozen__modal": "3:3"}
            for p, f, d in ((60.0, 30.0, 50.0), (70.0, 31.0, 70.0))]
    table = chain_table(pd.DataFrame(rows), ["learner.gamma"])
    (row,) = table.to_dict("records")
    assert row["n_trials"] == 2
    # means: (60 + 70) / 2 = 65, (30 + 31) / 2 = 30.5, (50 + 70) / 2 = 60
    assert row["base_predicted_pct"] == 65.0 and row["base_frozen_predicted_pct"] == 30.5
    assert row["base_dedicated_pct"] == 60.0
    # mean distribution 3:3 65 %, 2:4 35 %: 3:3 has the largest mean, the predicted state,
    # but two trials cannot make its margin significant: both differences positive is 1
    # of 2^2 sign patterns, p = 0.25 (and so it is not counted as modal).
    assert row["base_modal"] == "3:3" and row["base_largest"] and row["base_runner_up"] == "2:4"
    assert row["base_modal_p"] == 0.25 and not row["base_predicted_modal"]


def test_an_unknown_experiment_is_refused():
    # The chains are the shipped experiments' learning runs (models/experiments/*.toml):
    # hand-coded has none, so it records nothing and is refused like an unknown name.
    for name in ("nonesuch", "hand-coded"):
        with pytest.raises(ModelError, match="expected one of base, vacancy, no-vacancy, "
                                             "heterogeneous, got"):
            chain_runs(name)
    assert chain_runs("heterogeneous") == ("heterogeneous", "heterogeneous-frozen")

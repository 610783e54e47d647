"""The training horizon as an axis of an experiment sweep (``[grid] hours = [...]``)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from tavc_sched._errors import ModelError
from tavc_sched.simulation.experiments.running import run_experiment
from tavc_sched.sweeps.chains import chain_trial, working_set
from tavc_sched.sweeps.run import predictions, trial_tasks
from tavc_sched.sweeps.spec import sweep_from_mapping

BASE = str(Path(__file__).resolve().parents[2] / "models" / "scenarios" / "base.toml")


def _spec(grid, experiment="vacancy"):
    head = {"base": BASE, "seed": 5, "trials": 2, "hours": 10.0, "convergence_hours": 2.5}
    if experiment:
        head["experiment"] = experiment
    return sweep_from_mapping({"sweep": head, "grid": grid})


def test_each_point_runs_its_horizon_with_the_window_scaled():
    spec = _spec({"learner.gamma": [0.0], "hours": [0.5, 1.0]})
    tasks = trial_tasks(spec, predictions(spec))
    # Convergence keeps its share: 2.5 of 10 h is a quarter, so 0.125 h of 0.5 h.
    assert sorted({(t.hours, t.stable_from_h) for t in tasks}) == [(0.5, 0.125), (1.0, 0.25)]


def test_a_chain_at_a_horizon_is_the_experiment_at_that_horizon():
    # Oracle: tavc experiment vacancy --hours 1 --seed 5 (the sweep's seed, common random
    # numbers), whose trial 0 the sweep's trial 0 at hours = 1 must reproduce.
    row = chain_trial("vacancy", {"hours": 1.0}, 5, 0, hours=1.0)
    r = run_experiment("vacancy", trials=2, hours=1.0, seed=5, jobs=1, progress=False, lean=True)
    share = r.state_time[(r.state_time["run"] == "vacancy") & (r.state_time["trial"] == 0)]
    want = float(share.set_index("state")["share_pct"].get("3:2", 0.0))
    assert row["vacancy__predicted_pct"] == pytest.approx(want)


def test_the_axis_is_refused_outside_experiment_sweeps():
    with pytest.raises(ModelError, match="experiment sweeps only"):
        _spec({"learner.gamma": [0.0], "hours": [1.0]}, experiment=None)
    with pytest.raises(ModelError, match="training horizon"):
        _spec({"learner.gamma": [0.0], "hours": [0.0]})


def test_a_chosen_horizon_goes_to_the_horizon_table(tmp_path, monkeypatch):
    # A table where only the point with the paper's learner and 100 h holds: the working
    # set changes the horizon alone, written as [horizon] epsilon = 100.
    from tavc_sched.sweeps import chains

    table = pd.DataFrame({"learner.gamma": [0.95, 0.95], "hours": [10.0, 100.0],
                          "all_hold": [False, True], "base_effect_q": [0.5, 0.01],
                          "n_trials": [20, 20]})
    monkeypatch.setattr(chains, "chain_table", lambda results, parameters: table)

    class Store:
        def __init__(self, path):
            pass

        def read(self):
            return pd.DataFrame()

    import tavc_sched.sweeps.store as store

    monkeypatch.setattr(store, "ResultStore", Store)
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'[sweep]\nbase = "{BASE}"\nexperiment = "base"\nseed = 1\n'
                     '[grid]\n"learner.gamma" = [0.95]\nhours = [10.0, 100.0]\n')
    data = working_set(sweep, tmp_path)
    assert data["horizon"] == {"epsilon": 100.0} and data["epsilon"] == {}
    assert data["parameters"]["changed"] == ["hours"]

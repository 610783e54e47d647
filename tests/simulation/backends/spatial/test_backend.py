"""The backend protocol: TrialLogs per contract, events, continuation, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from tavc_sched._errors import ModelError
from tavc_sched.simulation.backends import get_backend
from tavc_sched.simulation.backends.spatial.backend import SpatialTrial, run_seeds
from tavc_sched.simulation.scenario import Scenario
from tavc_sched.simulation.trial.log import COLUMNS, TrialLog

TWO = {
    "scenario": {"name": "two", "snapshot_minutes": 5.0},
    "circuits": [{"name": "high", "value": 2200.0, "source": [2.0, 6.5], "sink": [2.0, 1.5]},
                 {"name": "low", "value": 2000.0, "source": [10.0, 6.5], "sink": [10.0, 1.5]}],
    "robots": {"count": 4, "speed": 0.25},
}


def scenario(**extra) -> Scenario:
    return Scenario.from_mapping({**TWO, **extra})


def test_logs_follow_the_contract():
    sc = scenario()
    (log,) = get_backend("spatial").run_seeds(sc, [3], hours=0.2)
    for name, cols in COLUMNS.items():
        df = getattr(log, name)
        assert list(df.columns)[: len(cols)] == list(cols)
        assert {c: str(df[c].dtype) for c in cols} == cols
    tr = log.traversals
    assert len(tr) > 20
    assert np.allclose(tr["duration_s"], tr["end_s"] - tr["start_s"])
    assert np.allclose(tr["reward"], tr["value"] / tr["duration_s"])
    # Every traversal ends with a delivery at its circuit's sink, preceded by a pick-up.
    sinks = log.visits[log.visits["target"] == "sink"]
    assert len(sinks) == len(tr)
    for row in tr.itertuples():
        v = log.visits[(log.visits.robot == row.robot) & (log.visits.time_s > row.start_s)
                       & (log.visits.time_s <= row.end_s)]
        assert list(v["target"]) == ["source", "sink"]
        assert set(v["circuit"]) == {row.circuit}
    # Snapshots every 5 minutes plus the end: 0, 300, 600 and 720 s.
    assert sorted(set(log.q_snapshots["time_s"])) == [0.0, 300.0, 600.0, 720.0]
    assert log.meta["backend"] == "spatial" and log.end_state["backend"] == "spatial"
    assert len(log.end_state["robots"]) == 4


def test_same_seed_same_log_and_threads_do_not_matter():
    sc = scenario()
    a = run_seeds(sc, [1, 2], hours=0.1, workers=1)
    b = run_seeds(sc, [1, 2], hours=0.1, workers=2)
    for x, y in zip(a, b, strict=True):
        assert x.traversals.equals(y.traversals)
        assert x.q_snapshots.equals(y.q_snapshots)
    assert not a[0].traversals.equals(a[1].traversals)


def test_remove_and_add_robot_and_set_value():
    sc = scenario(events=[
        {"at_hours": 0.05, "kind": "remove_robot", "circuit": "high"},
        {"at_hours": 0.05, "kind": "set_value", "circuit": "low", "value": 1000.0},
        {"at_hours": 0.1, "kind": "add_robot", "speed": 0.3, "name": "new", "circuit": "low"},
    ])
    (log,) = run_seeds(sc, [5], hours=0.2)
    assert list(log.events["kind"]) == ["remove_robot", "set_value", "add_robot"]
    gone = int(log.events["robot"].iloc[0])
    assert log.robots.loc[gone, "removed_s"] == pytest.approx(180.0)
    assert (log.traversals[log.traversals.robot == gone]["end_s"] <= 180.0).all()
    assert (log.visits[log.visits.robot == gone]["time_s"] <= 180.0).all()
    late_low = log.traversals[(log.traversals.circuit == 1) & (log.traversals.end_s > 180.0)]
    assert (late_low["value"] == 1000.0).all() and len(late_low) > 0
    new = log.robots[log.robots.name == "new"].iloc[0]
    assert new["added_s"] == pytest.approx(360.0) and new["speed"] == 0.3
    assert (log.traversals.robot == new["robot"]).any()


def test_continue_from_end_state():
    sc = scenario()
    trial = SpatialTrial(sc, 9, hours=0.1)
    trial.run_until(trial.horizon_step)
    first = trial.finish()
    (second,) = run_seeds(sc, [10], hours=0.05, starts=[first.end_state])
    # Same robots, Q-tables carried over, bodies where they were.
    assert list(second.robots["name"]) == list(first.robots["name"])
    q0 = second.q_snapshots[second.q_snapshots.time_s == 0.0]
    for rob in first.end_state["robots"]:
        table = np.array(rob["learner"]["q"])
        got = q0[q0.robot == rob["robot"]].sort_values(["state", "action"])
        # Row order: states 0..K-1, then the initial state -1 (stored last).
        want = np.vstack([table[-1:], table[:-1]]).ravel()
        assert np.allclose(got["q"].to_numpy(), want)
    resumed = [r for r in first.end_state["robots"] if r["traversal"] is not None]
    for r in resumed:
        t = second.traversals[second.traversals.robot == r["robot"]].iloc[0]
        assert t["start_s"] == pytest.approx(-r["traversal"]["elapsed_s"])
        assert t["circuit"] == r["traversal"]["circuit"]


def test_end_state_is_json_and_log_round_trips(tmp_path):
    (log,) = run_seeds(scenario(), [4], hours=0.05)
    log.save(tmp_path / "t")
    back = TrialLog.load(tmp_path / "t")
    assert back.traversals.equals(log.traversals)
    assert back.end_state["robots"][0]["pose"] == log.end_state["robots"][0]["pose"]


def test_bad_starts_and_hours_are_model_errors():
    sc = scenario()
    with pytest.raises(ModelError, match="starts"):
        run_seeds(sc, [1, 2], hours=0.01, starts=[None])
    with pytest.raises(ModelError, match="hours"):
        run_seeds(sc, [1], hours=-1.0)
    with pytest.raises(ModelError, match="circuits"):
        run_seeds(sc, [1], hours=0.01, starts=[{"robots": [], "circuits": ["x"]}])

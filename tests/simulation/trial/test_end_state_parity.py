"""One meaning of "continue this trial from its end state", on both backends.

The end state below is written by hand, so that neither backend's own output is the
oracle: robots with ids 2, 3 and 5 (gaps, as a trial with breakdowns leaves them), the
next free id 7, circuit values of 1.0 (the continuation's scenario says 2200 and 2000),
one robot between pick-up and delivery and one with a Q-table. (Named r3, r4 and r6, as
the scenario's robots of those ids are, so that its events may name them.) Both backends
must keep the ids and names, number a new robot 7 ("r8"), take the scenario's values, remove a
robot named in an event without a random draw, and write the same end-state bookkeeping.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tavc_sched._errors import ModelError
from tavc_sched.simulation.backends.queueing.engine import simulate as queueing
from tavc_sched.simulation.backends.spatial.backend import SpatialTrial
from tavc_sched.simulation.backends.spatial.backend import simulate as spatial
from tavc_sched.simulation.scenario import load_scenario
from tavc_sched.simulation.trial.rules import parse_end_state, trial_streams

SCENARIOS = Path(__file__).resolve().parents[3] / "models" / "scenarios"
Q = [[0.5, 0.1], [0.2, 0.6], [0.3, 0.3]]  # (circuits + 1) x circuits

END_STATE = {
    "backend": "queueing", "time_s": 36000.0, "circuits": ["high", "low"],
    "values": [1.0, 1.0], "learner_kind": "q", "next_robot": 7,
    "robots": [
        {"robot": 2, "name": "r3", "speed": 0.25, "group": None, "state": 0,
         "last_visit": {"circuit": 0, "target": "sink"}, "learner": {"kind": "q", "q": Q},
         "traversal": None},
        {"robot": 3, "name": "r4", "speed": 0.25, "group": None, "state": 1,
         "last_visit": {"circuit": 1, "target": "source"}, "learner": None,
         "traversal": {"circuit": 1, "elapsed_s": 20.0}},
        {"robot": 5, "name": "r6", "speed": 0.25, "group": None, "state": -1,
         "last_visit": {"circuit": 1, "target": "sink"}, "learner": None, "traversal": None},
    ],
}
EVENTS = {"events": [{"at_hours": 0.01, "kind": "add_robot", "speed": 0.25, "circuit": "low"},
                     {"at_hours": 0.02, "kind": "remove_robot", "robot": "r4"}]}


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(SCENARIOS / "base.toml").with_overrides(EVENTS)


@pytest.fixture(scope="module")
def logs(scenario):
    return {"queueing": queueing(scenario, 5, hours=0.1, start=END_STATE),
            "spatial": spatial(scenario, 5, hours=0.1, start=END_STATE)}


def test_both_keep_the_ids_and_number_new_robots_from_next_robot(logs):
    for name, log in logs.items():
        robots = log.robots
        assert robots["robot"].tolist() == [2, 3, 5, 7], name
        assert robots["name"].tolist() == ["r3", "r4", "r6", "r8"], name
        assert robots["start_circuit"].tolist() == [0, 1, 1, 1], name
        assert log.end_state["next_robot"] == 8, name
        assert sorted(r["robot"] for r in log.end_state["robots"]) == [2, 5, 7], name


def test_both_take_the_scenarios_values(logs, scenario):
    want = [c.value for c in scenario.circuits]
    for name, log in logs.items():
        assert log.end_state["values"] == want, name
        assert set(log.traversals["value"]) <= set(want) and len(log.traversals), name


def test_both_write_the_same_events(logs):
    rows = {name: [tuple(r) for r in log.events[["kind", "robot", "detail"]].itertuples(index=False)]
            for name, log in logs.items()}
    assert rows["queueing"] == rows["spatial"] == [
        ("add_robot", 7, "name=r8 speed=0.25 circuit=low"), ("remove_robot", 3, "robot=r4")]


def test_both_restore_the_q_table(logs):
    for name, log in logs.items():
        first = log.q_snapshots[(log.q_snapshots["time_s"] == 0.0) & (log.q_snapshots["robot"] == 2)]
        assert first.sort_values(["state", "action"])["q"].tolist() == [
            0.3, 0.3, 0.5, 0.1, 0.2, 0.6], name  # states -1 (the last row), 0, 1


def test_a_named_removal_draws_no_random_number(scenario):
    trial = SpatialTrial(scenario, 5, hours=0.1, start=END_STATE)
    trial.run_until(trial.horizon_step)
    fresh = np.random.Generator(np.random.PCG64(trial_streams(5)[0].spawn(3)[2]))
    assert trial.stepper._event_rng.bit_generator.state == fresh.bit_generator.state


@pytest.mark.parametrize(("change", "key"), [
    ({"next_robot": 4}, "starts.next_robot"),
    ({"robots": [*END_STATE["robots"], {**END_STATE["robots"][0], "name": "r1"}]},
     "starts.robots[3]"),
    ({"robots": [{**END_STATE["robots"][1], "traversal": {"circuit": 1, "elapsed_s": -5.0}}]},
     "starts.robots[0]"),
])
def test_a_bad_end_state_is_refused_alike(scenario, change, key):
    bad = {**END_STATE, **change}
    with pytest.raises(ModelError) as err:
        parse_end_state(bad, ["high", "low"])
    assert err.value.key == key
    for run in (queueing, spatial):
        with pytest.raises(ModelError):
            run(scenario, 5, hours=0.01, start=bad)

"""Size and value limits, and argument checks at the boundary of the simulation API.

Every refusal is immediate (before a robot record is built or a trial starts), names
the key and, for sizes, gives the estimated size.
"""

from __future__ import annotations

import copy
import subprocess
import sys

import numpy as np
import pytest
from layouts import two_circuits
from subprocesses import checkout_env

from tavc_sched._errors import ModelError
from tavc_sched.model import model_path
from tavc_sched.simulation import limits
from tavc_sched.simulation.backends.queueing.engine import run_seeds as queueing_run_seeds
from tavc_sched.simulation.backends.queueing.engine import simulate
from tavc_sched.simulation.batch.runner import run_trials
from tavc_sched.simulation.scenario import Scenario

MINIMAL = {
    "circuits": two_circuits(),
    "robots": {"count": 6, "speed": 0.25},
}


def with_(**changes) -> dict:
    data = copy.deepcopy(MINIMAL)
    for path, value in changes.items():
        node = data
        *head, last = path.split("__")
        for part in head:
            node = node[int(part)] if part.isdigit() else node.setdefault(part, {})
        node[last] = value
    return data


def refused(data, key) -> str:
    with pytest.raises(ModelError) as info:
        Scenario.from_mapping(data, file="s.toml")
    assert info.value.key == key and info.value.file == "s.toml", str(info.value)
    return str(info.value)


def test_a_billion_robots_is_refused_at_once_with_the_estimated_size(monkeypatch):
    from tavc_sched.simulation import scenario as scenario_module

    def never(*args, **kwargs):
        raise AssertionError("a robot record was built")

    # Refused from the count alone: no robot record is built (checked on the work done,
    # not on the clock).
    monkeypatch.setattr(scenario_module, "RobotSpec", never)
    message = refused(with_(robots__count=1_000_000_000), "robots.count")
    monkeypatch.undo()
    # 1e9 robots x 47 traversals per robot-hour = 4.7e10 traversals; x 240 B = 1.1e4 GB
    assert "at most 10000 robots" in message
    assert "about 4.7e+10 traversals and 1.1e+04 GB of trial log per simulated hour" in message


def test_robots_added_by_events_count_towards_the_limit():
    data = with_(robots__count=limits.MAX_ROBOTS)
    data["events"] = [{"at_hours": 1.0, "kind": "add_robot", "speed": 0.25}]
    refused(data, "events")
    data["robots"] = [{"speed": 0.25}] * (limits.MAX_ROBOTS + 1)
    del data["events"]
    refused(data, "robots")


@pytest.mark.parametrize(("changes", "key"), [
    ({"scenario__hours": 1e308}, "scenario.hours"),
    ({"scenario__hours": 10_001.0}, "scenario.hours"),
    ({"robots__speed": 1e308}, "robots.speed"),
    ({"robots__speed": 1e-9}, "robots.speed"),
    ({"circuits__0__value": 1e308}, "circuits[0].value"),
    ({"arena__width": 1e12}, "arena.width"),
    ({"queueing__service": {"high": {"source": 1e300}}}, "queueing.service.high.source"),
    ({"queueing__cv": 1e6}, "queueing.cv"),
    ({"queueing__congestion": 1e300}, "queueing.congestion"),
])
def test_magnitudes_beyond_the_limits_are_refused_naming_the_key(changes, key):
    message = refused(with_(**changes), key)
    assert "expected a number <=" in message or "expected a number >= 0.001" in message


def test_robot_hours_beyond_the_limit_give_the_estimated_log_size():
    # 20 robots x 9000 h = 1.8e5 robot-hours > 1e5; 1.8e5 x 47 = 8.5e6 traversals,
    # x 240 B = 2.0 GB.
    message = refused(with_(robots__count=20, scenario__hours=9000.0), "scenario.hours")
    assert "1.8e+05 robot-hours, expected at most 1e+05" in message
    assert "about 8.5e+06 traversals and 2 GB of trial log" in message


def test_a_snapshot_every_microsecond_is_refused():
    # 10 h x 60 / 1e-6 min = 6e8 snapshots
    message = refused(with_(scenario__snapshot_minutes=1e-6), "scenario.snapshot_minutes")
    assert "6e+08 snapshots" in message


def test_the_paper_scenarios_are_well_inside_the_limits():
    from tavc_sched.simulation.experiments.running import RUNS, SCENARIO_DIR
    from tavc_sched.simulation.scenario import load_scenario

    for run in RUNS.values():
        load_scenario(SCENARIO_DIR / run.scenario)  # no refusal


# ---------------------------------------------------------------------------- hours


@pytest.mark.parametrize("call", [
    lambda sc, h: simulate(sc, 1, hours=h),
    lambda sc, h: queueing_run_seeds(sc, [1], hours=h),
    lambda sc, h: run_trials(sc, 1, hours=h, jobs=1, progress=False),
])
def test_an_hours_override_says_the_limit(call):
    sc = Scenario.from_mapping(MINIMAL)
    with pytest.raises(ModelError, match=r"hours: expected a trial length of at most 10000 h, "
                                         r"got 1e\+308 h"):
        call(sc, 1e308)
    with pytest.raises(ModelError, match="robot-hours"):  # 6 x 9000 > 1e5 with 6 more robots
        call(sc.with_overrides({"robots.count": 12}), 9000.0)
    with pytest.raises(TypeError, match=r"hours: expected a number of hours .* got str '1'; "
                                        r"pass hours=1\.0"):
        call(sc, "1")


def test_simulate_hours_1e308_on_the_command_line_is_one_line_with_the_limit():
    proc = subprocess.run([sys.executable, "-m", "tavc_sched", "simulate",
                           str(model_path("scenarios/base.toml")), "--hours", "1e308", "--jobs", "1"],
                          capture_output=True, text=True, timeout=120, env=checkout_env())
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "tavc simulate: error: hours: expected a trial length of at most 10000 h, got 1e+308 h"]


# ---------------------------------------------------------------------------- Python API


def test_with_overrides_takes_a_mapping_and_says_so():
    sc = Scenario.from_mapping(MINIMAL)
    with pytest.raises(TypeError, match=r"overrides: expected a mapping such as "
                                        r"\{'learner.epsilon': 0.2\}, got list"):
        sc.with_overrides(["learner.epsilon", 0.2])
    with pytest.raises(TypeError, match="expected string keys"):
        sc.with_overrides({1: 0.2})


def test_run_trials_validates_its_arguments_at_the_boundary():
    sc = Scenario.from_mapping(MINIMAL)
    with pytest.raises(TypeError, match=r"trials: expected an integer, got str 'abc'"):
        run_trials(sc, "abc")
    with pytest.raises(TypeError, match=r"trials: expected an integer, got float 2.5; pass a "
                                        r"whole number such as trials=2"):
        run_trials(sc, 2.5)
    with pytest.raises(TypeError, match="trials: expected an integer, got bool"):
        run_trials(sc, True)
    with pytest.raises(TypeError, match="seed: expected None, a non-negative integer"):
        run_trials(sc, 1, seed="7")
    with pytest.raises(TypeError, match="jobs: expected an integer"):
        run_trials(sc, 1, jobs=2.0)
    with pytest.raises(TypeError, match="progress: expected True, False or a text stream"):
        run_trials(sc, 1, progress="yes")
    with pytest.raises(ModelError, match="expected an integer >= 0, got -1"):
        run_trials(sc, -1)


def test_a_backend_takes_a_list_of_seeds_not_a_string_of_them():
    sc = Scenario.from_mapping(MINIMAL)
    with pytest.raises(TypeError, match=r"seeds: expected a list of per-trial seeds .* got str "
                                        r"'abc'; for one trial pass seeds=\['abc'\]"):
        queueing_run_seeds(sc, "abc")
    with pytest.raises(TypeError, match=r"seeds\[1\]: expected None, a non-negative integer"):
        queueing_run_seeds(sc, [1, 2.5])
    assert len(queueing_run_seeds(sc, np.array([1, 2]), hours=0.1)) == 2


def test_run_trials_is_importable_from_the_package_as_documented():
    from tavc_sched.simulation import Scenario as S
    from tavc_sched.simulation import load_scenario
    from tavc_sched.simulation import run_trials as rt

    assert rt is run_trials and S is Scenario and callable(load_scenario)
    # positionally as well as by keyword: the runner's trial count
    assert len(rt(S.from_mapping(MINIMAL), 2, seed=1, hours=0.1, jobs=1, progress=False)) == 2

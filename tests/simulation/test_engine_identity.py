"""Bit-identity of the queueing engine: every trial log pinned by a SHA-256 hash.

The expected hashes were computed with the pure-Python event loop *before* the compiled
kernel (``tavc_sched.simulation.engine_kernel``) existed, so they pin "today's" results
for the same seed: any change of a draw, of the order of events or of a float operation
changes a hash. Every case runs three ways and each must give the pinned hash: the
kernel deciding for the built-in learner (``fast=True``, the default), the kernel with
every decision made by the learner object in Python (``fast=False``, the path of
WoLF-PHC and plug-ins), and that pure-Python loop itself, kept as the oracle in
``reference_engine.py``. The cases cover every built-in learner (epsilon-greedy uniform
and per-task, softmax, random, fixed), WoLF-PHC (a learner the kernel does not know),
continuation from an ``end_state`` (resumed traversals), every event kind and breakdown
rule, and all four distributions with and without congestion.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from reference_engine import reference_simulate

from tavc_sched.simulation.engine import simulate
from tavc_sched.simulation.log import TrialLog
from tavc_sched.simulation.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "models" / "scenarios"


def log_hash(log: TrialLog) -> str:
    """SHA-256 of every table (floats written in full precision), end state and meta."""
    h = hashlib.sha256()
    for name in ("robots", "visits", "traversals", "q_snapshots", "events"):
        df = getattr(log, name)
        h.update(name.encode())
        h.update(df.to_csv(index=False, float_format="%.17g").encode())
        h.update(repr(df.dtypes.tolist()).encode())
    for extra in (log.end_state, log.meta):
        h.update(json.dumps(extra, sort_keys=True, default=repr).encode())
    return h.hexdigest()


def _sc(name: str, overrides: dict | None = None):
    sc = load_scenario(SCENARIOS / f"{name}.toml")
    return sc.with_overrides(overrides) if overrides else sc


def _events(*events: dict) -> dict:
    return {"events": list(events)}


# name -> (scenario name, overrides, seed, hours, case whose end state it continues)
CASES: dict[str, tuple[str, dict | None, int, float, str | None]] = {
    "base": ("base", None, 7, 10.0, None),
    "vacancy": ("vacancy", None, 8, 4.0, "base"),
    "no_vacancy": ("no_vacancy", None, 9, 4.0, "base"),
    "heterogeneous": ("heterogeneous", {"scenario.hours": 6.0, "scenario.convergence_hours": 2.0}, 3, 6.0,
                      None),
    "hand_coded": ("hand_coded", None, 2, 4.0, None),
    "hand_coded_breakdown": ("hand_coded_breakdown", None, 5, 2.0, "hand_coded"),
    "random": ("base_random", None, 4, 4.0, None),
    "per_task": ("base", {"learner.exploration": "per-task", "learner.epsilon": 0.2}, 11, 4.0, None),
    "wolf": ("base", {"learner": {"kind": "wolf-phc", "epsilon": 0.05}}, 12, 3.0, None),
    "lognormal_congested": (
        "base",
        {"queueing.distribution": "lognormal", "queueing.cv": 0.3, "queueing.congestion": 0.2,
         **_events({"at_hours": 1.5, "kind": "remove_robot", "circuit": "high"},
                   {"at_hours": 2.0, "kind": "remove_robot", "circuit": "low"})},
        13, 4.0, None,
    ),
    "lognormal_congested_continued": (
        "vacancy",
        {"queueing.distribution": "lognormal", "queueing.cv": 0.3, "queueing.congestion": 0.2},
        14, 2.0, "lognormal_congested",
    ),
    "gamma_congested_events": (
        "base",
        {"queueing.distribution": "gamma", "queueing.cv": 0.5, "queueing.congestion": 0.3,
         "scenario.snapshot_minutes": 7.0,
         **_events({"at_hours": 0.5, "kind": "remove_robot", "robot": "r3"},
                   {"at_hours": 0.6, "kind": "remove_robot", "robot": "r3"},
                   {"at_hours": 0.75, "kind": "add_robot", "speed": 0.3, "circuit": "low",
                    "group": "new"},
                   {"at_hours": 0.8, "kind": "add_robot", "name": "extra", "speed": 0.2},
                   {"at_hours": 1.0, "kind": "set_value", "circuit": "high", "value": 1500.0},
                   {"at_hours": 1.25, "kind": "remove_robot", "circuit": "high"},
                   {"at_hours": 2.5, "kind": "set_value", "circuit": "low", "value": 2600.0})},
        15, 4.0, None,
    ),
    "deterministic_congested": (
        "base",
        {"queueing.distribution": "deterministic", "queueing.congestion": 0.1,
         "robots": [{"name": f"r{i}", "speed": 0.2 + 0.0173 * i} for i in range(6)]},
        16, 3.0, None,
    ),
    "pending_breakdown": (
        # Everybody starts on high: a breakdown on low finds nobody, so the next robot
        # to visit low breaks down on arrival.
        "base",
        {"robots": [{"name": f"r{i}", "speed": 0.25, "start": "high"} for i in range(6)],
         **_events({"at_hours": 0.0, "kind": "remove_robot", "circuit": "low"},
                   {"at_hours": 0.0, "kind": "remove_robot", "circuit": "low"})},
        17, 2.0, None,
    ),
    "random_breakdowns_added": (
        "base_random",
        {"queueing.congestion": 0.15,
         **_events({"at_hours": 0.2, "kind": "remove_robot", "circuit": "low"},
                   {"at_hours": 0.4, "kind": "add_robot", "speed": 0.25},
                   {"at_hours": 0.9, "kind": "remove_robot", "circuit": "high"})},
        18, 2.0, None,
    ),
    "fixed_events": (
        "hand_coded",
        {"queueing.distribution": "gamma", "queueing.cv": 0.4,
         **_events({"at_hours": 0.3, "kind": "remove_robot", "circuit": "high"},
                   {"at_hours": 0.5, "kind": "add_robot", "speed": 0.25, "circuit": "low"},
                   {"at_hours": 0.7, "kind": "remove_robot", "robot": "r2"})},
        19, 2.0, None,
    ),
}

# Computed at commit 137ea88 (before the kernel), with the __main__ block below.
EXPECTED: dict[str, str] = {
    'base': '8ac51521d3a88fa997f46a0443c4a297dbcd0a810b02e4c5da86bf92dae72af4',
    'vacancy': '1d4d5c63d81a92fdc80bbe773cd26f24a2e151dc56029d7052d8c6031157a733',
    'no_vacancy': 'f4af522f7493a55eb2052c118ff7c1044b95d3ef1e550362b340be7e4dc080c1',
    'heterogeneous': '8f41b428d2c835bcb9fad49a0bcd03ee42a3489b71037934deeeb03cd4345dc3',
    'hand_coded': 'aa53fdfb9ca5b0505d558a3c7046358616b242e7d530249e1a484fa3c4c4c185',
    'hand_coded_breakdown': '6bbea6eba11f145b85bdd074b765899116c003d89f5f5924bc608620bf71dbe5',
    'random': 'e076c09bda65fae3c344a4ccea323c20b37a61339d0e81e1473de28452773167',
    'per_task': '66a56b37e294ff72f871855112f3af716ee5834c094b7d25c1ba2017415c91c0',
    'wolf': '040cb12aba3c1875ce245587aee3110a15f606b2dd5ac14e079bf41d071e648b',
    'lognormal_congested': '2d47daa5bf5aa1b25ce5eeba72149f9faece3aa34197877b71fce23a766b977c',
    # Changed once, on purpose (issue 19, the shared end-state rule): its parent ends
    # with robots 2-5 only, and the log used to list ids 0 and 1 as nameless robots
    # present on circuit 0 from t = 0 (so its states read 2:3 for 0:3); ids with no
    # robot now have no row. Every table but `robots` and what is computed from it is
    # unchanged; all three paths give the new hash.
    'lognormal_congested_continued': '7c98875b4cfdaddb7703f3d821fa2a8713377d940c80d3203a43c91320d317e8',
    'gamma_congested_events': '19d0b5abd0b95acfc6f03b64fc4891d80c8372783f1f1fb36b8aafd018a2b6fd',
    'deterministic_congested': 'b7cac7d844e4c11ee0056b3d6dd60caddb5217cb060cfdcfa2f72529c32d54df',
    'pending_breakdown': '37ad8cfb3af718f01f387f3c5208b26c1bee8c002c5339a5725662f7614bc2b5',
    'random_breakdowns_added': 'a701051a04d3564d0d5be75908e367724e0df1d559c6b60be75191497b23bc39',
    'fixed_events': '0678d49b1212eddfb911ce54c5aef462f15e9ea2cf416a021416e1843d53ea74',
}


def run_case(name: str, *, fast: bool | None, cache: dict[str, TrialLog] | None = None
             ) -> TrialLog:
    """Run case ``name`` (and, first, the case it continues from) on one path
    (``fast=None``: the reference loop)."""
    scenario, overrides, seed, hours, parent = CASES[name]
    start = None
    if parent is not None:
        key = f"{parent}/{fast}"
        if cache is None or key not in cache:
            parent_log = run_case(parent, fast=fast, cache=cache)
            if cache is not None:
                cache[key] = parent_log
        start = (cache[key] if cache is not None else parent_log).end_state
    run = reference_simulate if fast is None else (
        lambda *a, **k: simulate(*a, **k, fast=fast))
    return run(_sc(scenario, overrides), np.random.SeedSequence(seed), hours=hours, start=start)


@pytest.fixture(scope="module")
def logs() -> dict[str, TrialLog]:
    return {}


@pytest.mark.parametrize("name", sorted(CASES))
def test_fast_path_is_bit_identical(name, logs):
    log = run_case(name, fast=True, cache=logs)
    assert log_hash(log) == EXPECTED[name]


@pytest.mark.parametrize("name", sorted(CASES))
def test_python_path_is_bit_identical(name, logs):
    log = run_case(name, fast=False, cache=logs)
    assert log_hash(log) == EXPECTED[name]


@pytest.mark.parametrize("name", sorted(CASES))
def test_reference_loop_is_bit_identical(name, logs):
    # The oracle itself still gives the pins: the three ways agree with each other and
    # with the results from before the kernel.
    log = run_case(name, fast=None, cache=logs)
    assert log_hash(log) == EXPECTED[name]


def _frames_equal(a: TrialLog, b: TrialLog) -> bool:
    return all(getattr(a, t).equals(getattr(b, t)) for t in
               ("robots", "visits", "traversals", "q_snapshots", "events")) and log_hash(a) == log_hash(b)


def test_paths_agree_on_a_long_trial():
    # 100 h: the kernel's buffers grow several times and its random streams are
    # re-synced mid-trial (more than _MAX_AHEAD blocks), which the pinned cases miss.
    sc = _sc("base", {"queueing.congestion": 0.1, "scenario.hours": 100.0})
    assert _frames_equal(simulate(sc, 21, fast=True), simulate(sc, 21, fast=False))


def test_paths_agree_on_more_seeds():
    for name, overrides in (("base", None), ("heterogeneous", {"scenario.hours": 3.0,
                                                                "scenario.convergence_hours": 1.0}),
                            ("vacancy", {"queueing.distribution": "gamma", "queueing.congestion": 0.25})):
        sc = _sc(name, overrides)
        for seed in (0, 1):
            assert _frames_equal(simulate(sc, seed, hours=2.0, fast=True),
                                 simulate(sc, seed, hours=2.0, fast=False)), (name, seed)


def test_the_kernel_decides_only_for_learners_that_opt_in():
    from tavc_sched.simulation import engine_kernel as ek
    from tavc_sched.simulation.learners import (
        QLearner,
        WolfPHCLearner,
        make_learner,
        register_learner,
    )

    class Same(QLearner):  # a subclass that keeps QLearner's rule: the kernel decides
        pass

    class Greedy(QLearner):  # changes choose: its decisions are made in Python
        def choose(self, robot, state):
            row = self._q[robot][self.n_actions if state < 0 else state]
            return row.index(max(row))

    register_learner("same-test", Same)
    register_learner("greedy-test", Greedy)
    kinds = {}
    for name in ("q", "random", "same-test", "greedy-test", "wolf-phc"):
        spec = _sc("base", {"learner": {"kind": name}}).learner
        kinds[name] = ek._kind(make_learner(spec, 2, [0], rng=1), python=False)
    assert kinds == {"q": ek.K_EPSILON, "random": ek.K_RANDOM, "same-test": ek.K_EPSILON,
                     "greedy-test": ek.K_PYTHON, "wolf-phc": ek.K_PYTHON}
    assert isinstance(make_learner(_sc("base", {"learner": {"kind": "wolf-phc"}}).learner,
                                   2, [0], rng=1), WolfPHCLearner)
    # The plug-in's own rule, in the kernel's loop, is the reference loop's trial.
    sc = _sc("vacancy", {"learner": {"kind": "greedy-test"}})
    base = simulate(_sc("base", {"learner": {"kind": "greedy-test"}}), 3, hours=1.0)
    assert _frames_equal(simulate(sc, 4, hours=1.0, start=base.end_state),
                         reference_simulate(sc, 4, hours=1.0, start=base.end_state))
    # A subclass that keeps the rule draws exactly as QLearner does.
    plug_in = simulate(_sc("base", {"learner": {"kind": "same-test"}}), 3, hours=0.5)
    built_in = simulate(_sc("base"), 3, hours=0.5)
    for table in ("visits", "traversals", "q_snapshots"):
        assert getattr(plug_in, table).equals(getattr(built_in, table))


def test_zero_length_traversal_is_an_error_on_both_paths():
    from tavc_sched._errors import ModelError
    from tavc_sched.simulation.scenario import Scenario

    sc = Scenario.from_mapping({
        "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [1, 1.5]}],
        "robots": {"count": 1, "speed": 0.25},
        "queueing": {"distribution": "deterministic", "service": {"a": {"source": 0.0, "sink": 0.0}}}})
    for fast in (True, False):
        with pytest.raises(ModelError, match="zero-length traversal"):
            simulate(sc, 1, hours=0.01, fast=fast)
    with pytest.raises(ModelError, match="zero-length traversal"):
        reference_simulate(sc, 1, hours=0.01)

"""Bit-identity of the queueing engine: every trial log pinned by a SHA-256 hash.

The expected hashes were computed with the pure-Python event loop *before* the compiled
kernel (``tavc_sched.simulation.backends.queueing.kernel``) existed, so they pin "today's" results
for the same seed: any change of a draw, of the order of events or of a float operation
changes a digest (``trial_digest.py``: one per table, from raw values, so a failure
names the tables that changed and a pandas release cannot break them). Every case runs
three ways and each must give the pinned digests: the
kernel deciding for the built-in learner (``fast=True``, the default), the kernel with
every decision made by the learner object in Python (``fast=False``, the path of
WoLF-PHC and plug-ins), and that pure-Python loop itself, kept as the oracle in
``reference_engine.py``. The cases cover every built-in learner (epsilon-greedy uniform
and per-task, softmax, random, fixed), WoLF-PHC (a learner the kernel does not know),
continuation from an ``end_state`` (resumed traversals), every event kind and breakdown
rule, and all four distributions with and without congestion.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from reference_engine import reference_simulate
from trial_digest import changed, log_digests

from tavc_sched.simulation.backends.queueing.engine import simulate
from tavc_sched.simulation.scenario import load_scenario
from tavc_sched.simulation.trial.log import TrialLog

SCENARIOS = Path(__file__).resolve().parents[4] / "models" / "scenarios"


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

# Per-part digests (trial_digest.py: raw values, not pandas' CSV text) of the reference
# loop's logs, taken when the earlier whole-log hashes still held: those were computed at
# commit 137ea88, before the kernel existed, from the CSV text of every table, and one of
# them changed once, on purpose: lognormal_congested_continued's parent ends with robots
# 2-5 only, and its log used to list ids 0 and 1 as nameless robots present on circuit 0
# from t = 0 (so its states read 2:3 for 0:3); ids with no robot now have no row (issue
# 19, the shared end-state rule). The digests were never fitted to the kernel.
EXPECTED: dict[str, dict[str, str]] = {
    'base': {
        'robots': 'f38285372ec689d6', 'visits': '606d769326062a7e', 'traversals': '4ff3d00822c9cc5e',
        'q_snapshots': '06c19bf3e079e5a9', 'events': 'ad876b39c2e0d81d', 'end_state': '41bda9437caed316',
        'meta': 'a9e76dab5e84d7e9',
    },
    'vacancy': {
        'robots': 'cbaf6593b0dca508', 'visits': '55f2fcf6f6b56872', 'traversals': 'c445cb03a2ffa26b',
        'q_snapshots': 'a326aa21ee16ccd2', 'events': '44c56dda158448d5', 'end_state': '92b53d627ca098e8',
        'meta': 'f69b9edf0b7f3b3e',
    },
    'no_vacancy': {
        'robots': '274afe38c4028c8c', 'visits': '721c1852d4f111dd', 'traversals': '69c81d7ba28bd539',
        'q_snapshots': 'de63c4b15e3643a8', 'events': '0414e619a5a6fd2b', 'end_state': '6e85fd57164a9e89',
        'meta': '3b2711fe4762342a',
    },
    'heterogeneous': {
        'robots': '46c41442e127e716', 'visits': 'efa3756cd10658c2', 'traversals': 'febfab3deda5d40a',
        'q_snapshots': '1b8ccf99409e9fbf', 'events': 'ad876b39c2e0d81d', 'end_state': '0edcd550e2fcc369',
        'meta': '218851bcb979a8a1',
    },
    'hand_coded': {
        'robots': 'f38285372ec689d6', 'visits': '0239852e61b5159a', 'traversals': 'b87b7f82a4ea4470',
        'q_snapshots': '0d9bb153570f2632', 'events': 'ad876b39c2e0d81d', 'end_state': '481ca780a8f2c195',
        'meta': '52c29aaed0392969',
    },
    'hand_coded_breakdown': {
        'robots': 'e5d0ec02d622ee88', 'visits': 'e70f8c1751f82aef', 'traversals': '8c6b8a606e5e5441',
        'q_snapshots': '0d9bb153570f2632', 'events': '44c56dda158448d5', 'end_state': '7cf75d4f6e870993',
        'meta': '87e0883527f9caa6',
    },
    'random': {
        'robots': 'f38285372ec689d6', 'visits': '557021d83a587d27', 'traversals': '2c85057bec8ec17d',
        'q_snapshots': '0d9bb153570f2632', 'events': 'ad876b39c2e0d81d', 'end_state': 'a5a96838f30ba3d8',
        'meta': '3ddaa6c68bee239e',
    },
    'per_task': {
        'robots': 'f38285372ec689d6', 'visits': 'c5c40cd38628eb13', 'traversals': '76201f774d7127d9',
        'q_snapshots': '08d55da32e8477b5', 'events': 'ad876b39c2e0d81d', 'end_state': '7fb6c4a346537e6a',
        'meta': 'd705d49f830288c6',
    },
    'wolf': {
        'robots': 'f38285372ec689d6', 'visits': '959cf319a11e64c9', 'traversals': 'f1cd6f81574b32de',
        'q_snapshots': '6d45b9bc4e302463', 'events': 'ad876b39c2e0d81d', 'end_state': '75faaca854bf569d',
        'meta': '407774d25f415638',
    },
    'lognormal_congested': {
        'robots': '56aeab38fb939c0f', 'visits': '82c25520a13ed94f', 'traversals': '5058eaeae0ba96ad',
        'q_snapshots': '810bcbba1d008571', 'events': '3753bae815f36ebc', 'end_state': '0037e4e3da1f2620',
        'meta': '662928a71ec20ffb',
    },
    'lognormal_congested_continued': {
        'robots': '57c6206dadeb0e61', 'visits': 'bec92ed06af0be3e', 'traversals': '97ae040e4fff48e0',
        'q_snapshots': 'b2052e4dd4d148ae', 'events': '9e232a2c3a7f1995', 'end_state': '10188130b11a2cc3',
        'meta': '033e31a9b5ee289a',
    },
    'gamma_congested_events': {
        'robots': 'ff25939d831df1f7', 'visits': '63bc27ed0323a28e', 'traversals': '06ba2c4dab98f343',
        'q_snapshots': '788d442d41d1ef6c', 'events': 'f4248f43e71be5e3', 'end_state': '0cf780a8e3f8168f',
        'meta': 'a1f13835aff936ff',
    },
    'deterministic_congested': {
        'robots': '310b6a8434009861', 'visits': '40fcfa9e3ec9c865', 'traversals': '39a429161c7ad0f9',
        'q_snapshots': '83cc81bb54d2d679', 'events': 'ad876b39c2e0d81d', 'end_state': '622725234a5014f6',
        'meta': '3e07e534a0c69db1',
    },
    'pending_breakdown': {
        'robots': '06c910f097b0432b', 'visits': '33291748f880db0b', 'traversals': 'e1c8f18017f22585',
        'q_snapshots': '9ed6a81f4c4ab1d9', 'events': 'a618340f3aafb2bd', 'end_state': 'b53c80a3846269d2',
        'meta': '3750bdde12bff66a',
    },
    'random_breakdowns_added': {
        'robots': '4edc505c8f9edc88', 'visits': '6a250caa60164aa7', 'traversals': '0178d07a54beaaff',
        'q_snapshots': '0d9bb153570f2632', 'events': '38f8ef356adb335b', 'end_state': '745d6e1b2f80a3bd',
        'meta': '3a6be8a0ee696ead',
    },
    'fixed_events': {
        'robots': '328ec50228233971', 'visits': '2bccfd8ccf346ed7', 'traversals': '068656fd0f15d997',
        'q_snapshots': '0d9bb153570f2632', 'events': '614925535436b45e', 'end_state': '272f26a381c4ea68',
        'meta': '6321961da199dd66',
    },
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


def _pinned(name: str, log: TrialLog) -> None:
    got = log_digests(log)
    assert got == EXPECTED[name], f"{name}: these parts changed: {changed(got, EXPECTED[name])}"


@pytest.mark.parametrize("name", sorted(CASES))
def test_fast_path_is_bit_identical(name, logs):
    _pinned(name, run_case(name, fast=True, cache=logs))


@pytest.mark.parametrize("name", sorted(CASES))
def test_python_path_is_bit_identical(name, logs):
    _pinned(name, run_case(name, fast=False, cache=logs))


@pytest.mark.parametrize("name", sorted(CASES))
def test_reference_loop_is_bit_identical(name, logs):
    # The oracle itself still gives the pins: the three ways agree with each other and
    # with the results from before the kernel.
    _pinned(name, run_case(name, fast=None, cache=logs))


def _frames_equal(a: TrialLog, b: TrialLog) -> bool:
    return all(getattr(a, t).equals(getattr(b, t)) for t in
               ("robots", "visits", "traversals", "q_snapshots", "events")) and (
        log_digests(a) == log_digests(b))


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
    from tavc_sched.simulation.backends.queueing import kernel as ek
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

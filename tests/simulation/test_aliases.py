"""The module paths from before simulation's split still import, as the same modules."""

from __future__ import annotations

import importlib
import sys

import pytest

from tavc_sched.simulation._aliases import MOVED, new_name


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_path_is_the_new_module(old):
    assert importlib.import_module(f"tavc_sched.simulation.{old}") is importlib.import_module(
        f"tavc_sched.simulation.{MOVED[old]}")


def test_submodules_of_a_moved_package_follow_it():
    old = importlib.import_module("tavc_sched.simulation.spatial.kernel")
    assert old.__name__ == "tavc_sched.simulation.backends.spatial.kernel"


def test_names_and_patches_reach_through_an_old_path(monkeypatch):
    from tavc_sched.simulation.engine import simulate  # the old spelling
    from tavc_sched.simulation.runner import _jobs  # private names too

    from tavc_sched.simulation.batch import runner

    assert simulate.__module__ == "tavc_sched.simulation.backends.queueing.engine"
    assert _jobs is runner._jobs
    monkeypatch.setattr("tavc_sched.simulation.runner.IN_PROCESS_TRIAL_HOURS", 1.0)
    assert runner.IN_PROCESS_TRIAL_HOURS == 1.0


def test_the_old_modules_that_became_packages_serve_their_names():
    from tavc_sched.simulation.experiments import _load, run_experiment
    from tavc_sched.simulation.trial import EndState, _build_log

    assert run_experiment.__module__ == _load.__module__ == "tavc_sched.simulation.experiments.running"
    assert EndState.__module__ == _build_log.__module__ == "tavc_sched.simulation.trial.rules"


def test_paths_that_did_not_move_are_left_alone():
    assert new_name("tavc_sched.simulation.scenario") is None
    assert new_name("tavc_sched.simulation.engines") is None  # a prefix is not a match
    assert new_name("numpy.engine") is None
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("tavc_sched.simulation.engine.nothing")


def test_a_backend_s_old_run_trials_name_still_runs_with_a_warning(monkeypatch):
    from types import ModuleType

    from tavc_sched.simulation import backends
    from tavc_sched.simulation.backends.queueing import engine
    from tavc_sched.simulation.scenario import Scenario

    sc = Scenario.from_mapping({
        "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [6, 1]}],
        "robots": {"count": 1, "speed": 0.25}})
    with pytest.warns(DeprecationWarning, match="run_seeds"):
        old = engine.run_trials(sc, [1], hours=0.1)
    assert old[0].traversals.equals(engine.run_seeds(sc, [1], hours=0.1)[0].traversals)
    legacy = ModuleType("legacy_backend")
    legacy.run_trials = engine.run_seeds  # a plug-in written to the old protocol
    monkeypatch.setitem(backends.BACKENDS, "legacy", "legacy_backend")
    monkeypatch.setitem(sys.modules, "legacy_backend", legacy)
    with pytest.warns(DeprecationWarning, match="run_seeds"):
        assert backends.get_backend("legacy").run_seeds is engine.run_seeds

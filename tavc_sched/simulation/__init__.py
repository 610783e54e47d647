"""Simulation: scenarios, the queueing and spatial backends, learners, experiments.

The names most scripts need are importable from here (loaded on first use, so that
importing a submodule, as the command line does, pays for nothing else):

* :func:`run_trials` (:mod:`.batch.runner`): trials of a scenario in parallel processes,
  resumable with ``out``;
* :func:`load_scenario`, :class:`Scenario` (:mod:`.scenario`);
* :func:`get_backend` (:mod:`.backends`): a backend's own ``run_seeds(scenario, seeds)``;
* :func:`run_experiment` (:mod:`.experiments.running`): one of the paper's experiments.

Examples
--------
>>> from tavc_sched.simulation import Scenario, run_trials
>>> sc = Scenario.from_mapping({
...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [6, 1]}],
...     "robots": {"count": 2, "speed": 0.25}})
>>> len(run_trials(sc, 2, seed=1, hours=0.2, jobs=1, progress=False))
2
"""

from __future__ import annotations

import importlib
from typing import Any

from tavc_sched.simulation import _aliases

_aliases.install()  # the module paths from before the split into subpackages

#: Public name -> the submodule that defines it.
_EXPORTS = {
    "run_trials": "batch.runner",
    "load_scenario": "scenario",
    "Scenario": "scenario",
    "get_backend": "backends",
    "run_experiment": "experiments.running",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
